"""`vins-tools bench real`: the estimator on real EuRoC measurements.

The shared excerpt of EuRoC's imu_april recording ($VINS_SHARED_DATA/euroc_imu_april_first36s: AprilGrid corner
detections of both cameras and the real ADIS16448 IMU, hand-held, up to 3.5 rad/s) is converted by
`vins-tools april2features` and run through `vins_offline --features` (estimator only, deterministic). Evaluated
against the PnP pseudo ground truth with SE3 alignment (the grid frame is not gravity-aligned): position ATE,
rotation RMSE, attitude error at the end, initialization time, resets, back-end time per frame (wall, one
thread) and CPU seconds per second of data.
"""
from __future__ import annotations

import argparse
import csv
import json
import statistics
from dataclasses import asdict, dataclass
from pathlib import Path

from ..dataset.april import april_to_features
from ..errors import ToolError
from ..eval.metrics import evaluate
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


def run_real(features: Path, gt: Path, config: Path, run_dir: Path, runner: Path | None = None) -> RealResult:
    """One deterministic run on a features folder and its evaluation (shared with tests/test_real_data.py)."""
    res = run_offline(runner or offline_runner(), config, features, run_dir, source_flag="--features")
    if res.exit_code != 0:
        raise ToolError(f"vins_offline --features failed (exit {res.exit_code}); see {res.log}")
    summary = json.loads((run_dir / "summary.json").read_text())
    ev = evaluate(gt, run_dir / "trajectory.tum", align="se3")
    gaps = sum(1 for line in (run_dir / "events.jsonl").read_text().splitlines()
               if json.loads(line).get("event") == "feature_gap_end")
    return RealResult(frames=summary["frames"], init_time_s=summary["init_time_s"], resets=summary["resets"],
                      feature_gaps=gaps, ate_se3_m=ev["ate_trans_rmse_m"], rot_rmse_deg=ev["ate_rot_rmse_deg"],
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
    print("| ATE SE3 [cm] | rot RMSE [deg] | attitude error at the end [deg] | init [s] | resets | gaps bridged "
          "| back end median [ms/frame] | CPU [s per s of data] |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|")
    print(f"| {100 * r.ate_se3_m:.2f} | {r.rot_rmse_deg:.2f} | {r.rot_final_deg:.2f} | {r.init_time_s:.2f} "
          f"| {r.resets} | {r.feature_gaps} | {r.backend_ms_median:.2f} | {r.cpu_s / max(r.data_s, 1e-9):.3f} |")
    return 0
