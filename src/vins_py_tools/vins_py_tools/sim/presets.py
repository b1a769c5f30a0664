"""Scene and sensor presets of the simulator (`--preset ideal | realistic`).

`ideal` is the simulator as it was before the presets: procedural high-texture room, exact calibration, the
estimator's own IMU noise model, one exposure, synchronized clocks. `realistic` sets every effect that breaks VIO
on real EuRoC data to an amount seen in (or documented for) the EuRoC VI-Sensor; each value below can be
overridden by its own command-line option, and the values used go into the manifest.
"""
from __future__ import annotations

# Keys are SimOptions fields. Every effect option must appear in `ideal` (its "off" value).
IDEAL: dict = {
    "scene": "procedural",
    # photometry
    "pixel_noise": 1.0,          # read noise sigma [gray levels]
    "shot_noise": 0.0,           # photon noise: sigma^2 += shot_noise^2 * gray [gray levels]
    "right_gain": 1.0,
    "right_offset": 0.0,
    "motion_blur": False,
    "exposure_ms": 8.0,
    "auto_exposure": 0.0,        # target mean gray of the auto-exposure (0: fixed exposure)
    "ae_tau_s": 0.6,             # auto-exposure time constant [s]
    "vignetting": 0.0,           # brightness lost at the image corners [fraction]
    "dark_stretches": 0.0,       # share of the time in dark stretches [fraction]
    "dark_level": 0.3,           # scene illumination inside a dark stretch [fraction]
    # timing
    "time_offset": 0.0,          # td [s]
    "stamp_jitter_ms": 0.0,      # camera stamp jitter sigma [ms]
    "drop_rate": 0.0,            # probability that a stereo pair is dropped
    # IMU
    "imu_noise_scale": 1.0,      # white noise = scale * the config's acc_n, gyr_n
    "imu_walk_scale": 1.0,       # bias random walk = scale * the config's acc_w, gyr_w
    "gyr_bias_instability": 0.0,  # first-order Gauss-Markov bias, stationary sigma [rad/s]
    "acc_bias_instability": 0.0,  # [m/s^2]
    "bias_tau_s": 100.0,         # its correlation time [s]
    "imu_scale_ppm": 0.0,        # per-axis scale factor error sigma [ppm]
    "imu_misalign_mrad": 0.0,    # axis misalignment (non-orthogonality) sigma [mrad]
    "vibration_acc": 0.0,        # rotor vibration amplitude per axis while airborne [m/s^2]
    "vibration_gyr": 0.0,        # [rad/s]
    # calibration: rendered cameras differ from the config's
    "calib_rot_deg": 0.0,        # camera-IMU rotation error, the rig as a whole [deg]
    "calib_trans_mm": 0.0,       # camera-IMU translation error, the rig as a whole [mm]
    "calib_stereo_rot_deg": 0.0,  # cam1-in-cam0 rotation error [deg]
    "calib_stereo_trans_mm": 0.0,  # cam1-in-cam0 translation error [mm]
    "calib_focal_pct": 0.0,      # focal length error sigma [%]
    "calib_center_px": 0.0,      # principal point error sigma [px]
}

REALISTIC: dict = dict(
    IDEAL,
    scene="euroc",               # blank walls, textured mats and posters cut from real EuRoC frames, clutter
    pixel_noise=1.5,
    shot_noise=0.15,             # about 2 gray levels total at mid-gray, as in EuRoC's static frames
    right_gain=0.92,             # V2_03's right camera is visibly darker
    right_offset=-2.0,
    motion_blur=True,
    exposure_ms=5.0,             # base exposure; the auto-exposure lengthens it up to 2x
    auto_exposure=100.0,
    vignetting=0.3,
    dark_stretches=0.12,         # MH_04/05-like stretches
    dark_level=0.3,
    time_offset=0.003,
    stamp_jitter_ms=0.3,
    drop_rate=0.01,
    imu_noise_scale=2.0,         # the flying ADIS16448 is noisier than its datasheet
    imu_walk_scale=2.0,
    gyr_bias_instability=1.0e-4,  # ~20 deg/h, ADIS16448 in-run stability 14.5 deg/h
    acc_bias_instability=2.5e-3,  # 0.25 mg
    bias_tau_s=100.0,
    imu_scale_ppm=3000.0,
    imu_misalign_mrad=2.0,
    vibration_acc=0.25,
    vibration_gyr=0.01,
    calib_rot_deg=0.2,
    calib_trans_mm=2.0,
    calib_stereo_rot_deg=0.01,   # with the rest, stereo matches as far off the epipolar lines as on real EuRoC
    calib_stereo_trans_mm=0.2,
    calib_focal_pct=0.03,
    calib_center_px=0.3,
)

PRESETS: dict[str, dict] = {"ideal": IDEAL, "realistic": REALISTIC}

# rotor frequencies of a hexacopter like the AscTec Firefly at hover [Hz] (sampled at 200 Hz they alias)
ROTOR_HZ = (87.0, 103.0, 121.0)


def preset_values(name: str) -> dict:
    from ..errors import ToolError

    if name not in PRESETS:
        raise ToolError(f"unknown preset '{name}' (choose from {', '.join(PRESETS)})")
    return dict(PRESETS[name])
