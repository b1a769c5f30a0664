"""`simulate()`: trajectory -> spline -> scene -> stereo frames + IMU + ground truth -> ASL folder, bag, manifest.

Output is written into a hidden temporary folder beside the target and renamed at the end, so a failure leaves
nothing behind. Randomness comes only from numpy generators seeded with (seed, purpose, index): one seed and one
set of options give byte-identical files.
"""
from __future__ import annotations

import json
import os
import shutil
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path

import numba
import numpy as np
from scipy.spatial.transform import Rotation

from .. import __version__
from ..errors import ToolError
from ..paths import default_config, shared_data_dir
from . import writer
from .builtins import BUILTINS, builtin_samples
from .calibration import calibration_summary, perturb_rig, stereo_summary
from .imu import ImuErrors, ImuNoise, add_errors, load_real_imu, synthesize
from .photometry import Photometry
from .render import StereoRenderer, load_cameras
from .presets import PRESETS, ROTOR_HZ
from .scene import build_scene
from .scene_euroc import build_euroc_scene
from .trajectory import SplineTrajectory, load_groundtruth, select_segment

CAM_PERIOD_NS = 50_000_000    # 20 Hz
IMU_PERIOD_NS = 5_000_000     # 200 Hz
BAG_NAME = "sim.bag"
BLUR_SUBFRAMES = 5
MAX_TIME_OFFSET_S = 0.1       # the estimator's td limit (estimator.td)


@dataclass
class SimOptions:
    out_dir: str
    builtin: str | None = None
    trajectory: str | None = None
    start: float = 0.0
    duration: float | None = None
    seed: int = 0
    imu: str = "synthetic"             # synthetic | real
    real_imu: str | None = None
    noise_free_imu: bool = False
    pixel_noise: float = 1.0           # sigma [gray levels]
    right_gain: float = 1.0
    right_offset: float = 0.0
    motion_blur: bool = False
    exposure_ms: float = 8.0           # blur window, centred on the stamp
    time_offset: float = 0.0           # td [s]: camera stamp + td = IMU time (stamps written = render time - td)
    bag: bool = True
    overwrite: bool = False
    config: str | None = None
    knot_dt: float = 0.1               # spline knot spacing [s]
    quiet: bool = False
    # effects (presets.py: meaning and units of each; these defaults = ideal). `preset` only names where the values
    # came from: commands.effect_values fills them from --preset, Python callers pass presets.preset_values(name)
    preset: str = "ideal"
    scene: str = "procedural"          # procedural | euroc
    shot_noise: float = 0.0
    auto_exposure: float = 0.0
    ae_tau_s: float = 0.6
    vignetting: float = 0.0
    dark_stretches: float = 0.0
    dark_level: float = 0.3
    stamp_jitter_ms: float = 0.0
    drop_rate: float = 0.0
    imu_noise_scale: float = 1.0
    imu_walk_scale: float = 1.0
    gyr_bias_instability: float = 0.0
    acc_bias_instability: float = 0.0
    bias_tau_s: float = 100.0
    imu_scale_ppm: float = 0.0
    imu_misalign_mrad: float = 0.0
    vibration_acc: float = 0.0
    vibration_gyr: float = 0.0
    calib_rot_deg: float = 0.0
    calib_trans_mm: float = 0.0
    calib_stereo_rot_deg: float = 0.0
    calib_stereo_trans_mm: float = 0.0
    calib_focal_pct: float = 0.0
    calib_center_px: float = 0.0


def _check_options(o: SimOptions) -> None:
    if (o.builtin is None) == (o.trajectory is None):
        raise ToolError("give exactly one of --builtin NAME or --trajectory FILE")
    if o.imu not in ("synthetic", "real"):
        raise ToolError(f"--imu must be synthetic or real, got {o.imu}")
    if o.imu == "real" and o.builtin is not None:
        raise ToolError("--imu real needs a recorded trajectory (--trajectory), not a built-in")
    if o.pixel_noise < 0 or o.exposure_ms <= 0 or o.right_gain <= 0:
        raise ToolError("--pixel-noise must be >= 0, --exposure-ms and --right-gain > 0")
    if not abs(o.time_offset) <= MAX_TIME_OFFSET_S:
        raise ToolError(f"--time-offset must be within +-{MAX_TIME_OFFSET_S} s, got {o.time_offset}")
    _check_effects(o)


def _check_effects(o: SimOptions) -> None:
    if o.preset not in PRESETS:
        raise ToolError(f"unknown preset '{o.preset}' (choose from {', '.join(PRESETS)})")
    if o.scene not in ("procedural", "euroc"):
        raise ToolError(f"--scene must be procedural or euroc, got {o.scene}")
    bounded = {"vignetting": (0.0, 0.9), "dark_stretches": (0.0, 0.8), "dark_level": (0.02, 1.0),
               "drop_rate": (0.0, 0.5), "auto_exposure": (0.0, 250.0)}
    for key, (lo, hi) in bounded.items():
        if not lo <= getattr(o, key) <= hi:
            raise ToolError(f"--{key.replace('_', '-')} must be within [{lo:g}, {hi:g}], got {getattr(o, key)}")
    positive = ("ae_tau_s", "bias_tau_s", "imu_noise_scale", "imu_walk_scale")
    non_negative = ("shot_noise", "stamp_jitter_ms", "gyr_bias_instability", "acc_bias_instability",
                    "imu_scale_ppm", "imu_misalign_mrad", "vibration_acc", "vibration_gyr", "calib_rot_deg",
                    "calib_trans_mm", "calib_stereo_rot_deg", "calib_stereo_trans_mm", "calib_focal_pct",
                    "calib_center_px")
    for key in positive:
        if not getattr(o, key) > 0:
            raise ToolError(f"--{key.replace('_', '-')} must be > 0, got {getattr(o, key)}")
    for key in non_negative:
        if not getattr(o, key) >= 0:
            raise ToolError(f"--{key.replace('_', '-')} must be >= 0, got {getattr(o, key)}")
    if o.stamp_jitter_ms > 5.0:
        raise ToolError(f"--stamp-jitter-ms must be <= 5 (stamps stay ordered), got {o.stamp_jitter_ms}")


def _default_real_imu(trajectory: str) -> Path:
    name = Path(trajectory).name
    if name.startswith("V1_01"):      # the full V1_01 imu0 stream (145.6 s)
        return shared_data_dir() / "euroc_micro" / "mav0" / "imu0" / "data.csv"
    if name.startswith("V1_02"):      # 40 s of V1_02 imu0 (1403715523.91 .. 563.90 s)
        return shared_data_dir() / "euroc_online_alignment_V1_02" / "mav0" / "imu0" / "data.csv"
    raise ToolError(f"--imu real: no recorded IMU known for {trajectory}; pass --real-imu CSV "
                    "(an EuRoC imu0/data.csv on the ground truth's time base)")


@numba.njit(cache=True, nogil=True)
def _to_uint8_kernel(img, vmap, gain, offset, sigma, shot2, seed, out):
    """Noise: xorshift64* per pixel, its four 16-bit parts summed (Irwin-Hall n = 4, unit variance after
    scaling): near-Gaussian at ~2 ns a pixel, where numba's normal generator cost 26 ms a frame.
    shot2 > 0 adds photon noise, variance shot2 * gray (photometry.py); vmap is the vignetting (ones: none)."""
    state = np.uint64(seed) * np.uint64(0x9E3779B97F4A7C15) + np.uint64(1)
    m16 = np.uint64(0xFFFF)
    norm = 1.0 / 65536.0
    H, W = img.shape
    for v in range(H):
        for u in range(W):
            x = (img[v, u] * vmap[v, u]) * gain + offset
            sd = sigma if shot2 == 0.0 else np.sqrt(sigma * sigma + shot2 * max(x, 0.0))
            if sd > 0.0:
                state ^= state >> np.uint64(12)
                state ^= state << np.uint64(25)
                state ^= state >> np.uint64(27)
                r = state * np.uint64(0x2545F4914F6CDD1D)
                s4 = (np.float64(r & m16) + np.float64((r >> np.uint64(16)) & m16)
                      + np.float64((r >> np.uint64(32)) & m16) + np.float64(r >> np.uint64(48))) * norm
                x += sd * 1.7320508075688772 * (s4 - 2.0)   # sum of 4 U(0,1) has variance 1/3
            x = np.floor(x + 0.5)
            out[v, u] = 0 if x < 0.0 else (255 if x > 255.0 else np.uint8(x))


def _to_uint8(img: np.ndarray, gain: float, offset: float, sigma: float, seed: int, vmap: np.ndarray | None = None,
              shot: float = 0.0) -> np.ndarray:
    """Radiance [0, 1] -> gray = round(255 gain V I + offset + N(0, sigma^2 + shot^2 gray)), clipped."""
    out = np.empty(img.shape, np.uint8)
    if vmap is None:
        vmap = np.ones(img.shape, np.float32)
    _to_uint8_kernel(img, vmap, 255.0 * gain, offset, sigma, shot * shot, seed, out)
    return out


class FrameSource:
    """Renders the stereo pair at a stamp (with optional motion blur and photometry) from the trajectory and scene."""

    def __init__(self, traj: SplineTrajectory, renderer: StereoRenderer, opts: SimOptions):
        self.traj = traj
        self.renderer = renderer
        self.opts = opts
        self.T_b_c = [c.cam.T_b_c for c in renderer.cams]
        self.pool = ThreadPoolExecutor(2)
        self.photometry = Photometry(opts, [c.cam for c in renderer.cams], traj.t_max - traj.t_min)

    def camera_pose(self, t: float, cam: int) -> tuple[np.ndarray, np.ndarray]:
        """T_w_c = T_w_b(t) * T_b_c."""
        R_wb = self.traj.rotation(t).as_matrix()
        p_wb = self.traj.position(t)
        T = self.T_b_c[cam]
        return R_wb @ T[:3, :3], p_wb + R_wb @ T[:3, 3]

    def _radiance(self, t: float, cam: int, exposure_ms: float) -> np.ndarray:
        if not self.opts.motion_blur:
            return self.renderer.render(cam, *self.camera_pose(t, cam))
        e = exposure_ms * 1e-3
        ts = t + e * (np.arange(BLUR_SUBFRAMES) / (BLUR_SUBFRAMES - 1) - 0.5)
        ts = np.clip(ts, self.traj.t_min, self.traj.t_max)
        acc = np.zeros((self.renderer.cams[cam].cam.height, self.renderer.cams[cam].cam.width), np.float32)
        for tk in ts:
            acc += self.renderer.render(cam, *self.camera_pose(float(tk), cam))
        return acc / np.float32(len(ts))

    def pair(self, index: int, t: float) -> tuple[np.ndarray, np.ndarray]:
        o = self.opts
        ph = self.photometry
        exposure = ph.exposure_ms() if ph.active else o.exposure_ms
        futs = [self.pool.submit(self._radiance, t, c, exposure) for c in (0, 1)]
        rad = [f.result() for f in futs]
        if ph.active:
            e, light, analog = ph.frame_factors(t, float(np.mean(rad[0] * ph.vmaps[0])))
            ph.log.append((t, e, light))
        out = []
        for c in (0, 1):
            # one 31-bit seed per image from (seed, frame, camera)
            seed = int(np.random.default_rng([o.seed, 3, index, c]).integers(0, 2**31 - 1))
            gain, offset = (o.right_gain, o.right_offset) if c == 1 else (1.0, 0.0)
            if ph.active:
                out.append(_to_uint8(rad[c], gain * e * light, offset, o.pixel_noise * analog, seed,
                                     ph.vmaps[c], o.shot_noise * analog))
            else:
                out.append(_to_uint8(rad[c], gain, offset, o.pixel_noise, seed))
        return out[0], out[1]

    def close(self) -> None:
        self.pool.shutdown()


def _camera_stamps(opts: SimOptions, t_begin: int, t_end: int, td_ns: int) -> tuple[np.ndarray, np.ndarray]:
    """(render stamps, written stamps) [ns]. --time-offset: the pair stamped s (camera clock) is rendered at IMU
    time s + td; stamps whose render time leaves the trajectory's span are dropped. --drop-rate removes pairs at
    random; --stamp-jitter-ms moves the written stamp (not the render time) by N(0, sigma^2), clipped to 3 sigma."""
    cam_ns = t_begin + np.arange((t_end - t_begin) // CAM_PERIOD_NS + 1, dtype=np.int64) * CAM_PERIOD_NS
    cam_ns = cam_ns[(cam_ns + td_ns >= t_begin) & (cam_ns + td_ns <= t_end)]
    if opts.drop_rate > 0:
        keep = np.random.default_rng([opts.seed, 31]).uniform(size=len(cam_ns)) >= opts.drop_rate
        keep[:2] = True   # the first pairs stay: the sequence starts with an image
        cam_ns = cam_ns[keep]
    stamp_ns = cam_ns.copy()
    if opts.stamp_jitter_ms > 0:
        sigma = opts.stamp_jitter_ms * 1e6
        jitter = np.clip(np.random.default_rng([opts.seed, 32]).normal(0.0, sigma, len(cam_ns)), -3 * sigma, 3 * sigma)
        stamp_ns = cam_ns + np.round(jitter).astype(np.int64)
    return cam_ns + td_ns, stamp_ns


def _imu_stream(opts: SimOptions, imu_cfg: dict, seg, traj, t_begin: int, t_end: int):
    noise = ImuNoise(imu_cfg["acc_n"] * opts.imu_noise_scale, imu_cfg["gyr_n"] * opts.imu_noise_scale,
                     imu_cfg["acc_w"] * opts.imu_walk_scale, imu_cfg["gyr_w"] * opts.imu_walk_scale,
                     imu_cfg["rate_hz"])
    if opts.imu == "real":
        path = Path(opts.real_imu) if opts.real_imu else _default_real_imu(opts.trajectory)
        imu = load_real_imu(path, t_begin, t_end)
        if seg.bias is not None:   # the recorded sequence's own bias estimates, if the file has them
            ts = (seg.t_ns - t_begin) * 1e-9
            ti = (imu.t_ns - t_begin) * 1e-9
            b = np.stack([np.interp(ti, ts, seg.bias[:, j]) for j in range(6)], axis=1)
            imu.b_g, imu.b_a = b[:, 0:3], b[:, 3:6]
        return imu, None
    imu_ns = t_begin + np.arange((t_end - t_begin) // IMU_PERIOD_NS + 1, dtype=np.int64) * IMU_PERIOD_NS
    rng = None if opts.noise_free_imu else np.random.default_rng([opts.seed, 1])
    imu = synthesize(traj, imu_ns, noise, rng, opts.noise_free_imu)
    err = ImuErrors(opts.gyr_bias_instability, opts.acc_bias_instability, opts.bias_tau_s, opts.imu_scale_ppm,
                    opts.imu_misalign_mrad, opts.vibration_acc, opts.vibration_gyr, ROTOR_HZ)
    if opts.noise_free_imu or not err.active:
        return imu, None
    return imu, add_errors(imu, traj, err, noise.rate_hz, np.random.default_rng([opts.seed, 21]))


def _true_cameras(opts: SimOptions, cam0, cam1):
    if not any(v > 0 for v in (opts.calib_rot_deg, opts.calib_trans_mm, opts.calib_stereo_rot_deg,
                               opts.calib_stereo_trans_mm, opts.calib_focal_pct, opts.calib_center_px)):
        return cam0, cam1
    rng = np.random.default_rng([opts.seed, 41])
    return perturb_rig(cam0, cam1, opts.calib_rot_deg, opts.calib_trans_mm, opts.calib_stereo_rot_deg,
                       opts.calib_stereo_trans_mm, opts.calib_focal_pct, opts.calib_center_px, rng)


def prepare(opts: SimOptions, with_renderer: bool = True):
    """Everything before rendering: calibration, trajectory, spline, IMU, scene (with_renderer=False: stamps and IMU
    only, no scene or renderer). Raises ToolError on bad input."""
    _check_options(opts)
    cfg = Path(opts.config) if opts.config else default_config()
    cam0, cam1, imu_cfg = load_cameras(cfg)
    if opts.builtin is not None:
        samples = builtin_samples(opts.builtin)
        duration = opts.duration
        if duration is None:
            duration = BUILTINS[opts.builtin][1] - opts.start
    else:
        samples = load_groundtruth(opts.trajectory)
        duration = opts.duration
    seg, t_begin, t_end = select_segment(samples, opts.start, duration)
    traj = SplineTrajectory.fit(seg, t_begin, opts.knot_dt)
    td_ns = int(round(opts.time_offset * 1e9))
    render_ns, stamp_ns = _camera_stamps(opts, t_begin, t_end, td_ns)
    imu, imu_errors = _imu_stream(opts, imu_cfg, seg, traj, t_begin, t_end)
    out = dict(traj=traj, cam_ns=stamp_ns, render_ns=render_ns, td_ns=td_ns, imu=imu, noise=imu_cfg,
               nominal_cams=[cam0, cam1], imu_errors=imu_errors, samples=samples, t_begin=t_begin, t_end=t_end,
               config=cfg)
    if not with_renderer:
        return out
    # the scene encloses the whole source trajectory (not just this segment), so one seed gives one room
    # for every --start/--duration; camera centres included
    step = max(1, len(samples.t_ns) // 5000)
    p_all = samples.p[::step]
    R_all = Rotation.from_quat(samples.q_xyzw[::step] / np.linalg.norm(samples.q_xyzw[::step], axis=1)[:, None])
    pts = [p_all] + [p_all + R_all.apply(c.T_b_c[:3, 3]) for c in (cam0, cam1)]
    floor = 0.0 if opts.builtin is not None else None
    build = build_euroc_scene if opts.scene == "euroc" else build_scene
    scene = build(np.concatenate(pts), opts.seed, floor_z=floor)
    true0, true1 = _true_cameras(opts, cam0, cam1)
    renderer = StereoRenderer(scene, true0, true1)
    return dict(out, scene=scene, renderer=renderer)


def _manifest(opts: SimOptions, p: dict) -> dict:
    traj: SplineTrajectory = p["traj"]
    tt = (p["imu"].t_ns - p["t_begin"]) * 1e-9
    speed = np.linalg.norm(traj.velocity(tt), axis=1)
    rate = np.degrees(np.linalg.norm(traj.gyro(tt), axis=1))
    o = asdict(opts)
    o.pop("out_dir")
    o.pop("quiet")
    if o["trajectory"]:
        o["trajectory"] = str(Path(o["trajectory"]).name)  # the name, not a machine-specific path
    if o["real_imu"]:
        o["real_imu"] = str(Path(o["real_imu"]).name)
    if o["config"]:
        o["config"] = str(Path(o["config"]).name)
    return {
        "generator": "vins-tools simulate",
        "software_version": __version__,
        "seed": opts.seed,
        "options": o,
        "source": p["samples"].source if opts.builtin else Path(p["samples"].source).name,
        "t_begin_ns": int(p["t_begin"]), "t_end_ns": int(p["t_end"]),
        "frames": int(len(p["cam_ns"])), "imu_samples": int(len(p["imu"].t_ns)),
        "time_offset_s": p["td_ns"] * 1e-9,   # camera stamp + td = IMU time
        "camera_rate_hz": 1e9 / CAM_PERIOD_NS, "imu_rate_hz": 1e9 / IMU_PERIOD_NS,
        "gravity_m_s2": 9.81,
        "spline": {"position": "least-squares quintic B-spline", "rotation": "scipy RotationSpline (SO(3), C2)",
                   "knot_dt_s": opts.knot_dt, "fit_rms_position_m": round(traj.fit_rms_pos_m, 6),
                   "fit_rms_rotation_deg": round(traj.fit_rms_rot_deg, 6)},
        "motion": {"max_speed_m_s": round(float(speed.max()), 4), "max_rate_deg_s": round(float(rate.max()), 3)},
        "scene": p["scene"].summary(),
        "ground_truth_biases": "true simulated biases" if opts.imu == "synthetic" else
                               ("interpolated from the source file" if p["samples"].bias is not None else "nan"),
        "bag": BAG_NAME if opts.bag else None,
        "effects": _effects_manifest(opts, p),
    }


def _effects_manifest(opts: SimOptions, p: dict) -> dict:
    """The preset, every effect's value, and what the random draws came out as (dark stretches, calibration...)."""
    nominal_ns = p["render_ns"] - p["td_ns"]
    out = {"preset": opts.preset, "values": {k: getattr(opts, k) for k in PRESETS["ideal"]},
           "dropped_pairs": int(round((nominal_ns[-1] - nominal_ns[0]) / CAM_PERIOD_NS)) + 1 - len(nominal_ns),
           "stamp_jitter_rms_ms": round(float(np.sqrt(np.mean((p["cam_ns"] - nominal_ns) ** 2.0))) * 1e-6, 5),
           "imu_errors": p["imu_errors"],
           "calibration": {f"cam{i}": calibration_summary(n, r.cam)
                           for i, (n, r) in enumerate(zip(p["nominal_cams"], p["renderer"].cams))}}
    out["calibration"]["stereo"] = stereo_summary(tuple(p["nominal_cams"][:2]),
                                                  tuple(r.cam for r in p["renderer"].cams[:2]))
    if p.get("photometry") is not None and p["photometry"].active:
        out["photometry"] = p["photometry"].summary()
    return out


def simulate(opts: SimOptions, progress=None) -> dict:
    """Write the sequence into opts.out_dir; returns the manifest (plus wall-clock timing, not written)."""
    out = Path(opts.out_dir).expanduser().absolute()
    if out.exists() and any(out.iterdir()) and not opts.overwrite:
        raise ToolError(f"{out}: exists and is not empty (use --overwrite)")
    p = prepare(opts)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.parent / f".{out.name}.tmp-{os.getpid()}"
    if tmp.exists():
        shutil.rmtree(tmp)
    t_start = time.perf_counter()
    cpu_start = time.process_time()
    source = FrameSource(p["traj"], p["renderer"], opts)
    writers = ThreadPoolExecutor(2)
    try:
        mav0 = tmp / "mav0"
        writer.prepare_layout(mav0, p["nominal_cams"], p["noise"], 1e9 / CAM_PERIOD_NS)
        writer.write_camera_csv(mav0, p["cam_ns"])
        imu = p["imu"]
        writer.write_imu_csv(mav0, imu.t_ns, imu.gyr, imu.acc)
        traj: SplineTrajectory = p["traj"]
        tt = (imu.t_ns - p["t_begin"]) * 1e-9
        writer.write_groundtruth_csv(mav0, imu.t_ns, traj.position(tt), traj.rotation(tt).as_quat(),
                                     traj.velocity(tt), imu.b_g, imu.b_a)
        pending = []
        render_s = []
        for k, (stamp, render_ns) in enumerate(zip(p["cam_ns"], p["render_ns"])):
            t0 = time.perf_counter()
            left, right = source.pair(k, (int(render_ns) - p["t_begin"]) * 1e-9)
            render_s.append(time.perf_counter() - t0)
            pending.append(writers.submit(writer.write_png, mav0, 0, stamp, left))
            pending.append(writers.submit(writer.write_png, mav0, 1, stamp, right))
            while len(pending) > 8:          # bounded queue: at most a few frames in memory
                pending.pop(0).result()
            if progress:
                progress(k + 1, len(p["cam_ns"]))
        for f in pending:
            f.result()
        render_wall = time.perf_counter() - t_start
        render_cpu = time.process_time() - cpu_start
        p["photometry"] = source.photometry
        manifest = _manifest(opts, p)
        if opts.bag:
            _write_bag(tmp)
        (tmp / "manifest.json").write_text(json.dumps(manifest, indent=1, sort_keys=True) + "\n")
        if out.exists():
            shutil.rmtree(out)
        os.replace(tmp, out)
    except BaseException:
        writers.shutdown(wait=True, cancel_futures=True)   # no PNG write may race the removal
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    finally:
        writers.shutdown()
        source.close()
    manifest["timing"] = {"frames_wall_s": render_wall, "frames_cpu_s": render_cpu,
                          "total_wall_s": time.perf_counter() - t_start,
                          "median_pair_render_s": float(np.median(render_s)) if render_s else 0.0}
    return manifest


def _write_bag(root: Path) -> None:
    try:
        from ..dataset.bag import asl_to_bag, sidecar_paths
    except ModuleNotFoundError as exc:
        raise ToolError(f"ROS bag writer unavailable ({exc}); use --no-bag") from None
    bag = root / BAG_NAME
    asl_to_bag(root, bag, clip=False, progress=False)
    # the bag's report names the (temporary) folder it was written in: make its paths relative to the output
    _, report_path = sidecar_paths(bag)
    if report_path.is_file():
        report = json.loads(report_path.read_text())
        for key in ("asl", "bag", "gt_tum"):
            if report.get(key):
                report[key] = os.path.relpath(report[key], root)
        report_path.write_text(json.dumps(report, indent=1))
