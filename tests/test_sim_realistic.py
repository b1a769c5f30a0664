"""`vins-tools simulate --preset realistic`: each effect measured on the simulator's output.

- blank walls: share of 8 x 8 cells with gradient energy below BLANK_ENERGY in rendered V1_01 frames, within 20 %
  of the same figure measured here on the real EuRoC V1_01 frames of the shared data;
- exposure: the gain applied to each frame, measured from output gray vs. the renderer's radiance, changes over time,
  agrees with the auto-exposure's log and drops inside the dark stretches;
- calibration: stereo matches (KLT left -> right) lie as far off the config's epipolar lines in rendered V1_01 pairs
  as in the real EuRoC pairs of the shared data (median within 2x, no more matches beyond the front end's 1.5 px
  check than 2x the real share), and the CLI records the rig's error;
- timing: the image content lags its stamp by td (best-matching render time), stamps jitter, pairs are dropped;
- IMU: Allan deviation at 1 s of a static rendered IMU matches the noise options; rotor lines in the spectrum;
- the CLI writes the preset's values, the calibration error and the nominal sensor.yaml.
"""
from __future__ import annotations

import json
from pathlib import Path
import subprocess
import sys

import cv2
import numpy as np
import pytest

from vins_py_tools.paths import default_config
from vins_py_tools.sim.euroc_textures import frame_files
from vins_py_tools.sim.photometry import illumination
from vins_py_tools.sim.pipeline import CAM_PERIOD_NS, FrameSource, SimOptions, prepare
from vins_py_tools.sim.presets import IDEAL, REALISTIC, ROTOR_HZ
from vins_py_tools.sim.render import load_cameras

from conftest import require
from stereo_epipolar import epipolar_distances_px

BLANK_ENERGY = 2.0     # mean squared gradient [gray^2 / px^2] of a cell after a sigma = 1 px Gaussian blur
CELL = 8


def blank_fraction(images) -> float:
    """Share of 8 x 8 cells whose mean squared gradient (Sobel / 8, after a 1 px Gaussian blur) is below
    BLANK_ENERGY: blur first, so sensor noise does not count as texture."""
    blank, total = 0, 0
    for img in images:
        f = cv2.GaussianBlur(img.astype(np.float32), (0, 0), 1.0)
        gx = cv2.Sobel(f, cv2.CV_32F, 1, 0, ksize=3) / 8.0
        gy = cv2.Sobel(f, cv2.CV_32F, 0, 1, ksize=3) / 8.0
        e = gx * gx + gy * gy
        h, w = (e.shape[0] // CELL) * CELL, (e.shape[1] // CELL) * CELL
        cells = e[:h, :w].reshape(h // CELL, CELL, w // CELL, CELL).mean(axis=(1, 3))
        blank += int((cells < BLANK_ENERGY).sum())
        total += cells.size
    return blank / total


def _options(**kw) -> SimOptions:
    values = dict(REALISTIC)
    values.update({k: v for k, v in kw.items() if k in values})
    rest = {k: v for k, v in kw.items() if k not in values}
    return SimOptions(out_dir="/nonexistent", preset="realistic", **values, **rest)


@pytest.fixture(scope="module")
def v101_flight(groundtruth_dir):
    """60 s of V1_01 (vicon2gt, starts at the first image) with the realistic preset; every 20th pair rendered."""
    gt = groundtruth_dir / "V1_01_easy.csv"
    require(gt.is_file(), str(gt))
    opts = _options(trajectory=str(gt), duration=60.0, seed=1)
    p = prepare(opts)
    src = FrameSource(p["traj"], p["renderer"], opts)
    frames = []
    for k in range(0, len(p["render_ns"]), 20):
        t = (int(p["render_ns"][k]) - p["t_begin"]) * 1e-9
        left, right = src.pair(k, t)
        sharp = src.renderer.render(0, *src.camera_pose(t, 0))   # radiance, no blur: the exposure reference
        frames.append((t, left, sharp, right))
    yield p, src, frames
    src.close()


def test_blank_wall_fraction_is_within_20_percent_of_the_real_euroc_frames(shared_data, v101_flight):
    files = frame_files(shared_data)
    require(len(files) >= 50, f"EuRoC frames in {shared_data}/euroc_micro and euroc_v101_moving10")
    real = blank_fraction(cv2.imread(str(f), cv2.IMREAD_GRAYSCALE) for f in files)
    p, _, frames = v101_flight
    assert p["scene"].texture_source.startswith("EuRoC frames"), p["scene"].texture_source
    rendered = blank_fraction(img for _, img, _, _ in frames)
    ideal = _ideal_blank_fraction(p)
    print(f"blank-cell fraction: real EuRoC {real:.3f} ({len(files)} frames), realistic render {rendered:.3f} "
          f"({len(frames)} frames), ideal render {ideal:.3f}")
    assert abs(rendered - real) <= 0.2 * real
    assert ideal < 0.8 * real      # the procedural room is the one that is too textured


def epipolar_px(pairs) -> np.ndarray:
    """Epipolar distances [px] of the stereo matches of all pairs under the config's calibration; beyond 5 px a
    match is wrong, not off by calibration, and left out."""
    cam0, cam1, _ = load_cameras(default_config())
    d = np.concatenate([epipolar_distances_px(left, right, cam0, cam1) for left, right in pairs])
    return d[d < 5.0]


def test_stereo_epipolar_error_matches_the_real_euroc_pairs(shared_data, v101_flight):
    real_pairs = []
    for d in (shared_data / "euroc_v101_moving10", shared_data / "euroc_micro" / "mav0"):
        left = sorted((d / "cam0").rglob("*.jpg")) + sorted((d / "cam0").rglob("*.png"))
        for f in left[::5] if "micro" in str(d) else left:
            r = Path(str(f).replace("cam0", "cam1"))
            if r.is_file():
                real_pairs.append((cv2.imread(str(f), cv2.IMREAD_GRAYSCALE), cv2.imread(str(r), cv2.IMREAD_GRAYSCALE)))
    require(len(real_pairs) >= 20, f"EuRoC stereo pairs in {shared_data}/euroc_v101_moving10 and euroc_micro")
    real = epipolar_px(real_pairs)
    p, _, frames = v101_flight
    rendered = epipolar_px((left, right) for _, left, _, right in frames)
    print(f"stereo epipolar distance, median: real EuRoC {np.median(real):.3f} px ({len(real)} matches in "
          f"{len(real_pairs)} pairs, {np.mean(real > 1.5):.3f} beyond 1.5 px), realistic render "
          f"{np.median(rendered):.3f} px ({len(rendered)} matches, {np.mean(rendered > 1.5):.3f} beyond 1.5 px)")
    assert len(real) > 1000 and len(rendered) > 1000
    # Measured: real 0.132 px / 3.1 %, render 0.217 px / 1.4 % (the render's KLT floor under blur and noise is the
    # rest); independent 0.2 deg per camera (the preset before the rig model) gave 1.17 px / 39 %.
    assert 0.5 * np.median(real) <= np.median(rendered) <= 2.0 * np.median(real)
    assert np.mean(rendered > 1.5) <= 2.0 * np.mean(real > 1.5)


def _ideal_blank_fraction(p) -> float:
    opts = SimOptions(out_dir="/nonexistent", trajectory=p["samples"].source, duration=60.0, seed=1)
    q = prepare(opts)
    src = FrameSource(q["traj"], q["renderer"], opts)
    try:
        return blank_fraction(src.pair(k, (int(q["render_ns"][k]) - q["t_begin"]) * 1e-9)[0]
                              for k in range(0, len(q["render_ns"]), 80))
    finally:
        src.close()


def test_exposure_changes_over_time_and_matches_the_auto_exposure(v101_flight):
    p, src, frames = v101_flight
    vmap = src.photometry.vmaps[0]
    gains = []
    for _, img, sharp, _ in frames:
        ref = 255.0 * vmap * sharp
        ok = (img > 15) & (img < 240) & (ref > 20)        # neither clipped nor lost in noise
        gains.append(float(np.median(img[ok] / ref[ok])))
    gains = np.array(gains)
    logged = np.array([e * light for t, e, light in src.photometry.log])
    rel = np.abs(gains / logged - 1.0)
    stretches = src.photometry.stretches
    dark = np.array([illumination(t, stretches, REALISTIC["dark_level"]) < 0.5 for t, _, _, _ in frames])
    mean_gray = np.array([img.mean() for _, img, _, _ in frames])
    print(f"measured gain {gains.min():.3f} .. {gains.max():.3f} (x{gains.max() / gains.min():.2f}); vs the AE log: "
          f"median {np.median(rel) * 100:.1f} %, 90th pct {np.percentile(rel, 90) * 100:.1f} %; dark stretches "
          f"{stretches}, mean gray inside {mean_gray[dark].mean() if dark.any() else float('nan'):.1f} "
          f"vs outside {mean_gray[~dark].mean():.1f}")
    assert gains.max() / gains.min() > 1.5
    assert np.median(rel) < 0.05 and np.percentile(rel, 90) < 0.12
    assert dark.sum() >= 2, "the 60 s render must contain a dark stretch"
    assert mean_gray[dark].mean() < 0.75 * mean_gray[~dark].mean()


def test_time_offset_jitter_and_dropped_pairs_are_in_the_stamps():
    td = 0.02
    opts = _options(builtin="fast", seed=4, time_offset=td, motion_blur=False)
    p = prepare(opts)
    stamps, render = p["cam_ns"], p["render_ns"]
    nominal = render - p["td_ns"]
    dropped = 1.0 - len(nominal) / ((nominal[-1] - nominal[0]) // CAM_PERIOD_NS + 1)
    jitter_ms = (stamps - nominal) * 1e-6
    src = FrameSource(p["traj"], p["renderer"], opts)
    shifts = []
    try:
        for k in (200, 330):      # mid-flight: up to 200 deg/s, 1 ms moves the image by ~1.5 px
            img = src.pair(k, (int(render[k]) - p["t_begin"]) * 1e-9)[0].astype(np.float64)
            t_stamp = (int(stamps[k]) - p["t_begin"]) * 1e-9
            grid = np.arange(-0.005, td + 0.005 + 1e-9, 0.001)
            score = [_ncc(img, src.renderer.render(0, *src.camera_pose(t_stamp + s, 0))) for s in grid]
            i = int(np.argmax(score))
            a, b, c = score[max(i - 1, 0)], score[i], score[min(i + 1, len(grid) - 1)]
            shifts.append(grid[i] + 0.001 * 0.5 * (a - c) / (a - 2 * b + c) + jitter_ms[k] * 1e-3)
    finally:
        src.close()
    print(f"image content lags its stamp by {np.round(np.array(shifts) * 1e3, 2)} ms (td {td * 1e3:g} ms); "
          f"jitter rms {np.sqrt(np.mean(jitter_ms ** 2)):.3f} ms (option {REALISTIC['stamp_jitter_ms']} ms); "
          f"dropped {dropped * 100:.2f} % (option {REALISTIC['drop_rate'] * 100:g} %)")
    assert np.all(np.abs(np.array(shifts) - td) < 0.001)
    assert abs(np.sqrt(np.mean(jitter_ms ** 2)) / REALISTIC["stamp_jitter_ms"] - 1.0) < 0.15
    assert 0.002 < dropped < 0.03
    assert np.all(np.diff(stamps) > 0)


def _ncc(a: np.ndarray, b: np.ndarray) -> float:
    a = a - a.mean()
    b = b - b.mean()
    return float((a * b).sum() / np.sqrt((a * a).sum() * (b * b).sum()))


def allan_deviation(x: np.ndarray, rate_hz: float, tau_s: float) -> np.ndarray:
    """Overlapping Allan deviation per column at averaging time tau_s."""
    m = int(round(tau_s * rate_hz))
    c = np.concatenate([np.zeros((1, x.shape[1])), np.cumsum(x, axis=0)]) / rate_hz
    d = c[2 * m:] - 2 * c[m:-m] + c[:-2 * m]
    return np.sqrt(0.5 * np.mean(d * d, axis=0)) / tau_s


def _expected_adev(white: float, walk: float, gm_sigma: float, gm_tau: float, tau: float = 1.0) -> float:
    """sigma^2(tau) = N^2 / tau + K^2 tau / 3 + first-order Gauss-Markov (stationary sigma, time constant T):
    (2 sigma^2 T / tau) [1 - T / (2 tau) (3 - 4 e^(-tau/T) + e^(-2 tau/T))]."""
    r = tau / gm_tau
    gm = 2 * gm_sigma ** 2 * gm_tau / tau * (1 - (3 - 4 * np.exp(-r) + np.exp(-2 * r)) / (2 * r))
    return float(np.sqrt(white ** 2 / tau + walk ** 2 * tau / 3 + gm))


@pytest.mark.parametrize("preset", ["ideal", "realistic"])
def test_static_imu_allan_deviation_at_1s_matches_the_noise_options(preset):
    values = dict(IDEAL if preset == "ideal" else REALISTIC)
    opts = SimOptions(out_dir="/nonexistent", builtin="static", seed=5, preset=preset, **values)
    p = prepare(opts, with_renderer=False)
    cfg = load_cameras(default_config())[2]
    imu = p["imu"]
    rate = 1e9 / float(np.median(np.diff(imu.t_ns)))
    for name, meas, n, w, gm in (("gyro", imu.gyr, cfg["gyr_n"], cfg["gyr_w"], values["gyr_bias_instability"]),
                                 ("acc", imu.acc, cfg["acc_n"], cfg["acc_w"], values["acc_bias_instability"])):
        measured = allan_deviation(meas, rate, 1.0)
        expected = _expected_adev(n * values["imu_noise_scale"], w * values["imu_walk_scale"], gm,
                                  values["bias_tau_s"])
        print(f"{preset} {name}: Allan deviation at 1 s {' '.join(f'{x:.4g}' for x in measured)} "
              f"(mean {measured.mean():.4g}), expected {expected:.4g} from the options")
        assert np.all(np.abs(measured / expected - 1.0) < 0.15)
        assert abs(measured.mean() / expected - 1.0) < 0.08


def test_rotor_vibration_shows_at_the_aliased_rotor_frequencies():
    opts = _options(builtin="hover", seed=6, duration=40.0)
    p = prepare(opts, with_renderer=False)
    imu, traj = p["imu"], p["traj"]
    t = (imu.t_ns - traj.t0_ns) * 1e-9
    airborne = t > 8.0
    resid = (imu.acc - traj.specific_force(t))[airborne]
    spec = np.abs(np.fft.rfft(resid - resid.mean(axis=0), axis=0)).sum(axis=1)
    f = np.fft.rfftfreq(len(resid), 1.0 / 200.0)
    floor = np.median(spec[(f > 5) & (f < 99)])
    peaks = []
    for hz in ROTOR_HZ:
        alias = hz if hz < 100 else 200 - hz
        band = (f > alias - 3) & (f < alias + 3)
        peaks.append(spec[band].max() / floor)
    print(f"rotor lines at {[h if h < 100 else 200 - h for h in ROTOR_HZ]} Hz: {np.round(peaks, 1)} x the median "
          f"spectrum; manifest {p['imu_errors']['airborne_share']:.2f} of the time airborne")
    assert min(peaks) > 5.0


def test_cli_writes_the_preset_the_calibration_error_and_the_nominal_sensor_yaml(tmp_path):
    out = tmp_path / "sim"
    h = subprocess.run([sys.executable, "-m", "vins_py_tools.cli", "simulate", "--help"], capture_output=True, text=True)
    assert h.returncode == 0 and "--calib-focal-pct" in h.stdout, h.stderr[-300:]
    r = subprocess.run([sys.executable, "-m", "vins_py_tools.cli", "simulate", "--preset", "realistic", "--builtin",
                        "hover_then_fly", "--duration", "1", "--seed", "2", "--drop-rate", "0", "--out", str(out),
                        "--no-bag", "--quiet"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    m = json.loads((out / "manifest.json").read_text())
    eff = m["effects"]
    expected = dict(REALISTIC, drop_rate=0.0)
    assert eff["preset"] == "realistic" and eff["values"] == expected
    assert eff["dropped_pairs"] == 0
    cam0, _, _ = load_cameras(default_config())
    cal = eff["calibration"]["cam0"]
    print(f"cam0 calibration error: {cal['rotation_error_deg']} deg, {cal['translation_error_mm']} mm, focal "
          f"{cal['focal_error_pct']} %, centre {cal['center_error_px']} px")
    # the rig's error on the IMU, plus the rotation that absorbs the principal point error (at most ~0.1 deg)
    assert cal["rotation_error_deg"] == pytest.approx(REALISTIC["calib_rot_deg"], abs=0.15)
    assert cal["translation_error_mm"] == pytest.approx(REALISTIC["calib_trans_mm"], abs=0.3)
    stereo = eff["calibration"]["stereo"]
    print(f"stereo (cam1 in cam0) calibration error: {stereo}")
    assert 0.0 < stereo["rotation_error_deg"] < 0.2 and 0.0 < stereo["translation_error_mm"] < 1.0
    yaml_text = (out / "mav0" / "cam0" / "sensor.yaml").read_text()
    assert f"intrinsics: [{cam0.fx!r}, {cam0.fy!r}, {cam0.cx!r}, {cam0.cy!r}]" in yaml_text   # nominal, not true
    assert len(list((out / "mav0" / "cam0" / "data").glob("*.png"))) == m["frames"] > 0


def test_euroc_scene_falls_back_to_procedural_textures_without_the_shared_frames(tmp_path, monkeypatch):
    from vins_py_tools.sim.scene_euroc import build_euroc_scene

    monkeypatch.setenv("VINS_SHARED_DATA", str(tmp_path))      # an empty folder: no EuRoC frames
    path = np.stack([np.linspace(-2, 2, 50), np.zeros(50), np.full(50, 1.2)], axis=1)
    scene = build_euroc_scene(path, seed=3, floor_z=0.0)
    counts = scene.summary()["objects"]
    print(f"fallback scene: {scene.texture_source}; objects {counts}")
    assert scene.texture_source.startswith("procedural")
    assert counts["mat"] >= 5 and counts["poster"] >= 5 and counts["clutter"] >= 5
