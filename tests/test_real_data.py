"""The estimator on real EuRoC measurements (issue 11) and the bridging of feature gaps.

Real: the shared 36 s of EuRoC's imu_april (AprilGrid corner detections of both cameras, the real ADIS16448 IMU,
hand-held at up to 3.5 rad/s) through `vins-tools april2features` and `vins_offline --features`, against the
PnP pseudo ground truth with SE3 alignment. Gaps: frames cut out of the real recording, and a rendered sequence
(the embedded default) whose cameras see black for 1.5 s while the IMU goes on.
"""
from __future__ import annotations

import json
import os
import re
import shutil
from pathlib import Path

import cv2
import numpy as np
import pytest

from conftest import require
from vins_py_tools.bench.accuracy import run_offline
from vins_py_tools.bench.real import APRIL, RealResult, run_real
from vins_py_tools.dataset.april import april_to_features
from vins_py_tools.eval.metrics import evaluate
from vins_py_tools.paths import REPO_ROOT, default_config, offline_runner

CONFIG = default_config()


@pytest.fixture(scope="module")
def runner() -> Path:
    exe = offline_runner()
    require(exe.is_file(), f"{exe} (colcon build of vins_offline)")
    return exe


@pytest.fixture(scope="module")
def april_features(shared_data, tmp_path_factory) -> Path:
    src = shared_data / APRIL
    require((src / "cam0").is_dir() and (src / "imu0.csv").is_file(), f"{src}/cam0 and imu0.csv")
    out = tmp_path_factory.mktemp("april") / "features"
    april_to_features(src, out, CONFIG)
    return out


def config_with(tmp_path: Path, **estimator_keys: float) -> Path:
    text = CONFIG.read_text()
    for key, value in estimator_keys.items():
        text, n = re.subn(rf"(?m)^(\s+{key}:)\s*\S+", rf"\g<1> {value}", text)
        assert n == 1, key
    out = tmp_path / "config.yaml"
    out.write_text(text)
    return out


def events(run_dir: Path) -> list[dict]:
    return [json.loads(line) for line in (run_dir / "events.jsonl").read_text().splitlines() if line.strip()]


def cut_frames(features: Path, out: Path, start_s: float, length_s: float) -> int:
    """Copy of a features folder without the frames in [start, start + length) s after the first one."""
    (out / "imu0").mkdir(parents=True)
    shutil.copy(features / "imu0" / "data.csv", out / "imu0" / "data.csv")
    lines = (features / "features.csv").read_text().splitlines()
    t0 = int(lines[1].split(",", 1)[0])
    kept = [lines[0]] + [ln for ln in lines[1:]
                         if not start_s <= (int(ln.split(",", 1)[0]) - t0) * 1e-9 < start_s + length_s]
    (out / "features.csv").write_text("\n".join(kept) + "\n")
    shutil.copy(features / "groundtruth.tum", out / "groundtruth.tum")
    return len(lines) - len(kept)


# --- real data -----------------------------------------------------------------------------------------------

def test_real_imu_april_within_limits(runner, april_features, tmp_path):
    """Issue 11: initialized within 1 s, no reset, position ATE (SE3) <= 1.5 cm, rotation RMSE <= 0.7 deg
    (VINS-Fusion on the same features: 1.6 cm / 1.0 deg)."""
    r: RealResult = run_real(april_features, april_features / "groundtruth.tum", CONFIG, tmp_path / "run", runner)
    print(f"imu_april 36 s: ATE SE3 {100 * r.ate_se3_m:.2f} cm (cam0 {100 * r.ate_cam0_se3_m:.2f} cm), rotation RMSE "
          f"{r.rot_rmse_deg:.2f} deg, final {r.rot_final_deg:.2f} deg, init {r.init_time_s:.2f} s, resets {r.resets}")
    assert r.frames == 720
    assert 0 <= r.init_time_s <= 1.0
    assert r.resets == 0
    assert r.ate_se3_m <= 0.015
    assert r.ate_cam0_se3_m <= 0.015
    assert r.rot_rmse_deg <= 0.7


def test_camera_trajectories_map_each_pose_through_the_extrinsic_of_its_time(tmp_path):
    """bench real's cam0 evaluation: a pose before the first extrinsics.csv row takes the configured T_b_c0, later
    ones the latest row at or before their stamp; the ground truth is mapped through the configured one."""
    from scipy.spatial.transform import Rotation

    from vins_py_tools.bench.real import camera_trajectories

    T_b_c0 = np.eye(4)
    T_b_c0[:3, :3] = Rotation.from_euler("z", 90, degrees=True).as_matrix()
    T_b_c0[:3, 3] = [0.1, 0.0, 0.0]
    t = np.array([1.0, 2.0, 3.0])
    body = np.column_stack([t, np.zeros((3, 3)), np.tile([0.0, 0.0, 0.0, 1.0], (3, 1))])   # identity poses
    np.savetxt(tmp_path / "gt.tum", body)
    run = tmp_path / "run"
    run.mkdir()
    np.savetxt(run / "trajectory.tum", body)
    q = Rotation.from_matrix(T_b_c0[:3, :3]).as_quat()
    (run / "extrinsics.csv").write_text(
        "stamp_ns,camera,px,py,pz,qx,qy,qz,qw\n"
        f"1500000000,0,0.1,0.02,0,{q[0]},{q[1]},{q[2]},{q[3]}\n"        # from 1.5 s: 2 cm off in y
        f"1500000000,1,9,9,9,0,0,0,1\n"                                  # camera 1: ignored
        f"2500000000,0,0.1,0.05,0,{q[0]},{q[1]},{q[2]},{q[3]}\n")
    gt_c, est_c = camera_trajectories(run, tmp_path / "gt.tum", T_b_c0, tmp_path / "cam0")
    g, e = np.loadtxt(gt_c), np.loadtxt(est_c)
    assert np.allclose(g[:, 1:4], [0.1, 0.0, 0.0]) and np.allclose(np.abs(g[:, 4:8]), np.abs(q))
    assert np.allclose(e[:, 1:4], [[0.1, 0.0, 0.0], [0.1, 0.02, 0.0], [0.1, 0.05, 0.0]])


def max_rotation_from_first_deg(traj: Path) -> tuple[float, float]:
    """Largest attitude [deg] and position [m] deviation from the first pose of a TUM trajectory."""
    from scipy.spatial.transform import Rotation
    d = np.loadtxt(traj)
    rot = Rotation.from_quat(d[:, 4:8])
    dev = np.degrees((rot[0].inv() * rot).magnitude())
    return float(dev.max()), float(np.linalg.norm(d[:, 1:4] - d[0, 1:4], axis=1).max())


def test_real_static_start_holds_attitude(runner, euroc_micro, tmp_path):
    """The real static EuRoC excerpt (real images and IMU, the rig at rest for 4.2 s, through the front end):
    the attitude stays within 1 deg of the first pose and the position within 1 cm, across the forced keyframes
    of keyframe_max_interval. Without the initializer's bias prior (sigma 1000 m/s^2) the first prior made at rest
    trades tilt for accelerometer bias: measured 10.4 deg, so the test also asserts that this still fails."""
    asl = euroc_micro
    figures = {}
    for sigma in (None, 1000.0):
        cfg = CONFIG if sigma is None else config_with(tmp_path, init_bias_acc_sigma=sigma)
        res = run_offline(runner, cfg, asl, tmp_path / f"run_{sigma}")
        assert res.exit_code == 0, res.log.read_text()[-2000:]
        figures[sigma] = max_rotation_from_first_deg(tmp_path / f"run_{sigma}" / "trajectory.tum")
    print(f"real static start: default max attitude deviation {figures[None][0]:.2f} deg, position "
          f"{100 * figures[None][1]:.2f} cm; without the bias prior {figures[1000.0][0]:.2f} deg")
    assert figures[None][0] <= 1.0 and figures[None][1] <= 0.01
    assert figures[1000.0][0] >= 3.0


def test_real_frame_gap_is_bridged(runner, april_features, tmp_path):
    """1.5 s without any frame in the middle of the real recording: bridged by the IMU, no reset, same accuracy
    class; with max_feature_gap below the gap the estimator resets instead (and initializes again)."""
    cut = cut_frames(april_features, tmp_path / "hole", 15.0, 1.5)
    assert cut > 5000
    r = run_real(tmp_path / "hole", april_features / "groundtruth.tum", CONFIG, tmp_path / "run", runner)
    ev = events(tmp_path / "run")
    gap = [e for e in ev if e["event"] == "feature_gap_end"]
    print(f"real, 1.5 s cut: ATE SE3 {100 * r.ate_se3_m:.2f} cm, rot {r.rot_rmse_deg:.2f} deg; {gap}")
    assert r.resets == 0 and len(gap) == 1 and "1.55 s" in gap[0]["reason"]
    assert r.ate_se3_m <= 0.02 and r.rot_rmse_deg <= 1.0

    short = config_with(tmp_path, max_feature_gap=1.0)
    r = run_real(tmp_path / "hole", april_features / "groundtruth.tum", short, tmp_path / "run_short", runner)
    resets = [e for e in events(tmp_path / "run_short") if e["event"] == "reset"]
    assert r.resets == 1 and len(resets) == 1 and "1.55 s" in resets[0]["reason"]


# --- rendered data: the cameras go blind -------------------------------------------------------------------------

def blind_copy(asl: Path, out: Path, start_s: float, length_s: float) -> tuple[int, int]:
    """ASL copy (symlinks) of `asl` whose images in [start, start + length) s are black; returns the stamps."""
    src = asl / "mav0" if (asl / "mav0").is_dir() else asl
    dst = out / "mav0"
    dst.mkdir(parents=True)
    for d in src.iterdir():
        if not d.name.startswith("cam"):
            os.symlink(d, dst / d.name)
    black = np.zeros((480, 752), np.uint8)
    window = None
    for cam in ("cam0", "cam1"):
        (dst / cam / "data").mkdir(parents=True)
        for f in (src / cam).iterdir():
            if f.name != "data":
                os.symlink(f, dst / cam / f.name)
        rows = [ln.split(",") for ln in (src / cam / "data.csv").read_text().splitlines() if not ln.startswith("#")]
        t0 = int(rows[0][0])
        for stamp, name in rows:
            name = name.strip()
            if start_s <= (int(stamp) - t0) * 1e-9 < start_s + length_s:
                cv2.imwrite(str(dst / cam / "data" / name), black)
            else:
                os.symlink(src / cam / "data" / name, dst / cam / "data" / name)
        window = (t0 + int(start_s * 1e9), t0 + int((start_s + length_s) * 1e9))
    return window


def test_rendered_blind_cameras_are_bridged(runner, tmp_path):
    """Issue 11: a 1.5 s hole in the features of a rendered sequence (the embedded default, black images in
    flight, IMU kept): no reset, a feature_gap event and its end, position error after the hole below 5 cm."""
    from vins_py_tools import demo

    inputs = demo.simulate_default(REPO_ROOT / "results" / "sim_cache", demo.DEFAULT_SEED, None, need_bag=False)
    lo, hi = blind_copy(inputs.asl, tmp_path / "blind", 30.0, 1.5)
    res = run_offline(runner, CONFIG, tmp_path / "blind", tmp_path / "run")
    assert res.exit_code == 0, res.log.read_text()[-2000:]
    ev = events(tmp_path / "run")
    kinds = [e["event"] for e in ev if e["event"] in ("feature_gap", "feature_gap_end", "reset")]
    print("events:", [e for e in ev if e["event"] != "dropped_frame"])
    assert kinds == ["feature_gap", "feature_gap_end"]
    start, end = (e["stamp_ns"] for e in ev if e["event"] in ("feature_gap", "feature_gap_end"))
    # Event stamps are on the IMU clock (camera stamp + td): taken back to the camera clock with the run's own td
    # estimate (time_offset.csv; on this render, td = 0, it sits at -1.1..-1.4 ms through the hover of 10-37 s).
    to = np.loadtxt(tmp_path / "run" / "time_offset.csv", delimiter=",", skiprows=1, ndmin=2)
    td_ns = {k: 1e9 * np.interp(v, to[:, 0], to[:, 1]) for k, v in (("start", start), ("end", end))}
    print(f"td at the hole: {td_ns['start'] / 1e6:+.2f} ms, at its end {td_ns['end'] / 1e6:+.2f} ms")
    assert lo - 100_000 <= start - td_ns["start"] <= lo + 100_000_000
    assert hi - 100_000 <= end - td_ns["end"] <= hi + 100_000_000

    e = evaluate(inputs.gt, tmp_path / "run" / "trajectory.tum", align="posyaw", keep_arrays=True)
    t, err = e["_arrays"]["t"], e["_arrays"]["trans_err"]
    after = (t * 1e9 >= end) & (t * 1e9 <= end + 2e9)
    before = (t * 1e9 >= lo - 2e9) & (t * 1e9 < lo)
    print(f"position error: before the hole {100 * err[before].max():.2f} cm, after it {100 * err[after].max():.2f} "
          f"cm (max over 2 s); ATE {100 * e['ate_trans_rmse_m']:.2f} cm")
    assert after.sum() >= 30
    assert err[after].max() < 0.05
    assert e["ate_trans_rmse_m"] < 0.05
