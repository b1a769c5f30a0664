"""`vins-tools bench real`: the estimator on real EuRoC measurements.

The shared excerpt of EuRoC's imu_april recording ($VINS_SHARED_DATA/euroc_imu_april_first36s: AprilGrid corner
detections of both cameras and the real ADIS16448 IMU, hand-held, up to 3.5 rad/s) is converted by
`vins-tools april2features` and run through `vins_offline --features` (estimator only, deterministic). Evaluated
against the PnP pseudo ground truth with SE3 alignment (the grid frame is not gravity-aligned): position ATE,
rotation RMSE, attitude error at the end, initialization time, resets, back-end time per frame (wall, one
thread) and CPU seconds per second of data.

The body ground truth is the PnP camera pose mapped through the configuration's T_b_c0, so with
`estimate_extrinsic: true` it favours the configured extrinsics. The left camera's trajectory is what PnP measured:
`ATE cam0` compares it with the estimated body poses mapped through the extrinsics the estimator had at each
pose (extrinsics.csv), which judges a configuration with and without online extrinsics on the same footing.
"""
from __future__ import annotations

import argparse
import csv
import json
import statistics
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from ..dataset.april import april_to_features, load_cameras_config
from ..errors import ToolError
from ..eval.metrics import evaluate
from ..eval.trajectory import load_trajectory, write_tum
from ..paths import REPO_ROOT, default_config, offline_runner, shared_data_dir
from .accuracy import run_offline

APRIL = "euroc_imu_april_first36s"


@dataclass
class RealResult:
    frames: int
    init_time_s: float
    resets: int
    feature_gaps: int
    ate_se3_m: float
    ate_cam0_se3_m: float
    rot_rmse_deg: float
    rot_final_deg: float
    backend_ms_median: float
    cpu_s: float
    data_s: float


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--april", type=Path, help=f"AprilGrid detection folder [$VINS_SHARED_DATA/{APRIL}]")
    p.add_argument("--config", type=Path, default=None, help="estimator configuration [config/euroc/...]")
    p.add_argument("--out", type=Path, default=REPO_ROOT / "results" / "bench_real", help="work folder")
    p.add_argument("--json", action="store_true", help="print the result as JSON")


def median_backend_ms(run_dir: Path) -> float:
    with open(run_dir / "timing_backend.csv") as fh:
        vals = [float(r["total_ms"]) for r in csv.DictReader(fh) if r.get("total_ms")]
    return statistics.median(vals) if vals else float("nan")


def _se3(p: np.ndarray, q_xyzw: np.ndarray) -> np.ndarray:
    """(n, 4, 4) poses from positions (n, 3) and quaternions x, y, z, w (n, 4)."""
    T = np.tile(np.eye(4), (len(p), 1, 1))
    T[:, :3, :3] = Rotation.from_quat(q_xyzw).as_matrix()
    T[:, :3, 3] = p
    return T


def _write_poses(path: Path, stamps_s: np.ndarray, T: np.ndarray) -> Path:
    write_tum(path, stamps_s, T[:, :3, 3], Rotation.from_matrix(T[:, :3, :3]).as_quat())
    return path


def camera_trajectories(run_dir: Path, gt_body: Path, T_b_c0: np.ndarray, out: Path) -> tuple[Path, Path]:
    """TUM files of cam0: the ground truth (the PnP poses: body ground truth times T_b_c0) and the estimate (each
    body pose times the latest body_T_cam0 of extrinsics.csv at its stamp, the configured one before the first)."""
    t_gt, p_gt, q_gt = load_trajectory(gt_body)
    t_est, p_est, q_est = load_trajectory(run_dir / "trajectory.tum")
    ext = np.loadtxt(run_dir / "extrinsics.csv", delimiter=",", skiprows=1, ndmin=2)  # stamp_ns,camera,p xyz,q xyzw
    ext = ext[ext[:, 1] == 0]
    if not len(ext):
        raise ToolError(f"{run_dir}/extrinsics.csv: no rows of camera 0")
    T_ext = _se3(ext[:, 2:5], ext[:, 5:9])
    k = np.searchsorted(ext[:, 0] * 1e-9, t_est, side="right") - 1
    T_bc = np.where((k >= 0)[:, None, None], T_ext[np.clip(k, 0, None)], T_b_c0)
    return (_write_poses(out / "groundtruth_cam0.tum", t_gt, _se3(p_gt, q_gt) @ T_b_c0),
            _write_poses(out / "trajectory_cam0.tum", t_est, _se3(p_est, q_est) @ T_bc))


def run_real(features: Path, gt: Path, config: Path, run_dir: Path, runner: Path | None = None) -> RealResult:
    """One deterministic run on a features folder and its evaluation (shared with tests/test_real_data.py)."""
    res = run_offline(runner or offline_runner(), config, features, run_dir, source_flag="--features")
    if res.exit_code != 0:
        raise ToolError(f"vins_offline --features failed (exit {res.exit_code}); see {res.log}")
    summary = json.loads((run_dir / "summary.json").read_text())
    ev = evaluate(gt, run_dir / "trajectory.tum", align="se3")
    cam0, _ = load_cameras_config(config)
    gt_c, est_c = camera_trajectories(run_dir, gt, cam0.T_b_c, run_dir / "cam0")
    ev_c = evaluate(gt_c, est_c, align="se3")
    gaps = sum(1 for line in (run_dir / "events.jsonl").read_text().splitlines()
               if json.loads(line).get("event") == "feature_gap_end")
    return RealResult(frames=summary["frames"], init_time_s=summary["init_time_s"], resets=summary["resets"],
                      feature_gaps=gaps, ate_se3_m=ev["ate_trans_rmse_m"],
                      ate_cam0_se3_m=ev_c["ate_trans_rmse_m"], rot_rmse_deg=ev["ate_rot_rmse_deg"],
                      rot_final_deg=ev["ate_rot_final_deg"], backend_ms_median=median_backend_ms(run_dir),
                      cpu_s=res.cpu_s, data_s=summary["data_s"])


def run(args: argparse.Namespace) -> int:
    april = args.april or shared_data_dir() / APRIL
    if not (april / "cam0").is_dir():
        raise ToolError(f"{april}/cam0: no AprilGrid detections (set VINS_SHARED_DATA or pass --april)")
    config = args.config or default_config()
    features = args.out / "features"
    conv = april_to_features(april, features, config)
    r = run_real(features, features / "groundtruth.tum", config, args.out / "run")
    if args.json:
        print(json.dumps(asdict(r), indent=1))
        return 0
    print(f"real data: {april.name} ({conv['feature_rows']} observations, {r.frames} frames, {r.data_s:.1f} s)")
    print("| ATE SE3 [cm] | ATE SE3 cam0 [cm] | rot RMSE [deg] | attitude error at the end [deg] | init [s] | resets "
          "| gaps bridged | back end median [ms/frame] | CPU [s per s of data] |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    print(f"| {100 * r.ate_se3_m:.2f} | {100 * r.ate_cam0_se3_m:.2f} | {r.rot_rmse_deg:.2f} | {r.rot_final_deg:.2f} "
          f"| {r.init_time_s:.2f} | {r.resets} | {r.feature_gaps} | {r.backend_ms_median:.2f} "
          f"| {r.cpu_s / max(r.data_s, 1e-9):.3f} |")
    return 0
