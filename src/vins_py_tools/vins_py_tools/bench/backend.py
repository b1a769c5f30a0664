"""`vins-tools bench backend`: back-end time per update and per module (vins_backend_bench, no ROS).

Runs install/vins_estimator/lib/vins_estimator/vins_backend_bench: the estimator on synthetic feature-level data
(window 10, 200 features, 0.5 px noise, noisy IMU) and prints median and p95 wall time of triangulation, local BA,
marginalization and the whole update, and the thread CPU time of each, against the issue's target (median
total <= 12 ms on one core), then where the local BA's time goes (Problem build, ceres::Solve, Ceres' Summary
split). On a shared machine the CPU column is the one to compare; the load average is printed.
Pinned to one core with `taskset` when it exists. A benchmark: nothing is asserted.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
from pathlib import Path

from ..errors import ToolError
from ..paths import REPO_ROOT, default_config

BACKEND_BENCH = REPO_ROOT / "install" / "vins_estimator" / "lib" / "vins_estimator" / "vins_backend_bench"
TARGET_MEDIAN_MS = 12.0
WALL = ("triangulation", "local_ba", "marginalization", "total")
MODULES = WALL + tuple(m + "_cpu" for m in WALL)
# Split of the local BA (optional rows): Problem build and ceres::Solve in thread CPU, Ceres' Summary times (wall),
# and the newest state's covariance after the solve (thread CPU, estimator.pose_covariance).
BA_SPLIT = ("ba_build_cpu", "ba_solve_cpu", "ceres_preprocessor", "ceres_minimizer", "ceres_linear_solver",
            "ceres_residual_eval", "ceres_jacobian_eval", "ceres_postprocessor", "covariance_cpu")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--binary", default=str(BACKEND_BENCH), help="vins_backend_bench binary [%(default)s]")
    p.add_argument("--config", default=str(default_config()), help="estimator config [%(default)s]")
    p.add_argument("--seconds", type=float, default=30.0, help="simulated flight length [%(default)s]")
    p.add_argument("--features", type=int, default=200, help="features per frame [%(default)s]")
    p.add_argument("--window", type=int, default=10, help="window size N [%(default)s]")
    p.add_argument("--cam-rate", type=float, default=20.0, help="frame rate [Hz] [%(default)s]")
    p.add_argument("--seed", type=int, default=7, help="noise and landmark seed of the synthetic data [%(default)s]")
    p.add_argument("--repeat", type=int, default=1,
                   help="run the benchmark this many times and also report the median over the runs' medians "
                        "(this VM's speed drifts by up to 1.5x between minutes) [%(default)s]")
    p.add_argument("--no-pin", action="store_true", help="do not pin the benchmark to one core with taskset")
    p.add_argument("--json", default=None, help="also write the results to this JSON file")


def parse_output(text: str) -> dict:
    """Module rows `name median p95 mean` plus the header line, the landmark count and the ATE."""
    out: dict = {"modules": {}, "ba_split": {}}
    for line in text.splitlines():
        f = line.split()
        if not f:
            continue
        if (f[0] in MODULES or f[0] in BA_SPLIT) and len(f) == 4:
            try:
                row = {"median_ms": float(f[1]), "p95_ms": float(f[2]), "mean_ms": float(f[3])}
            except ValueError as exc:
                raise ToolError(f"vins_backend_bench: cannot parse row {line!r}") from exc
            out["modules" if f[0] in MODULES else "ba_split"][f[0]] = row
        elif line.startswith("backend bench:"):
            out["header"] = line
        elif f[0] == "landmarks_in_ba":
            out["landmarks_in_ba"] = float(f[-1])
        elif f[0] == "residual_blocks_in_ba":
            out["residual_blocks_in_ba"] = float(f[-1])
        elif f[0] == "ate_posyaw_m":
            out["ate_posyaw_m"] = float(f[1])
        elif f[0] == "ba_iterations":
            out["ba_iterations"] = line
        elif f[0] == "update_split":
            out["update_split"] = line
    missing = [m for m in MODULES if m not in out["modules"]]
    if missing:
        raise ToolError(f"vins_backend_bench: output lacks rows {missing}:\n{text}")
    return out


def run(args: argparse.Namespace) -> int:
    binary = Path(args.binary)
    if not binary.is_file():
        raise ToolError(f"{binary}: vins_backend_bench not built (colcon build --packages-select vins_estimator)")
    if not Path(args.config).is_file():
        raise ToolError(f"{args.config}: config file not found")
    cmd = [str(binary), "--config", str(args.config), "--seconds", str(args.seconds), "--features",
           str(args.features), "--window", str(args.window), "--cam-rate", str(args.cam_rate), "--seed",
           str(args.seed)]
    if not args.no_pin and shutil.which("taskset"):
        cmd = ["taskset", "-c", "0"] + cmd
    if args.repeat < 1:
        raise ToolError(f"--repeat must be at least 1, got {args.repeat}")
    runs = []
    for _ in range(args.repeat):
        proc = subprocess.run(cmd, capture_output=True, text=True)  # the binary finds its libraries by RPATH
        if proc.returncode != 0:
            raise ToolError(f"{binary} failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}")
        runs.append(parse_output(proc.stdout))
    res = runs[-1]
    print(res.get("header", "backend bench"))
    print(f"{'module':<16} {'wall_median':>11} {'wall_p95':>9} {'cpu_median':>11} {'cpu_p95':>9}")
    for m in WALL:
        w, c = res["modules"][m], res["modules"][m + "_cpu"]
        print(f"{m:<16} {w['median_ms']:>11.2f} {w['p95_ms']:>9.2f} {c['median_ms']:>11.2f} {c['p95_ms']:>9.2f}")
    if res["ba_split"]:
        print("local BA split (build/solve: thread CPU; ceres_*: Ceres Summary, wall):")
        for m, v in res["ba_split"].items():
            print(f"  {m:<22} median {v['median_ms']:>7.2f}  p95 {v['p95_ms']:>7.2f}  mean {v['mean_ms']:>7.2f}")
        print(f"  residual blocks in BA (median): {res.get('residual_blocks_in_ba', float('nan')):.0f}")
    total = res["modules"]["total"]["median_ms"]
    cpu = res["modules"]["total_cpu"]["median_ms"]
    print(f"landmarks in BA (median): {res.get('landmarks_in_ba', float('nan')):.0f}; "
          f"ATE posyaw {res.get('ate_posyaw_m', float('nan')):.4f} m; {res.get('ba_iterations', '')}")
    print(f"target median <= {TARGET_MEDIAN_MS:.0f} ms: wall {total:.2f} ms ({total / TARGET_MEDIAN_MS:.2f}x), "
          f"CPU {cpu:.2f} ms ({cpu / TARGET_MEDIAN_MS:.2f}x); load average {os.getloadavg()[0]:.2f} on "
          f"{os.cpu_count()} cores")
    if res.get("update_split"):
        print(res["update_split"])
    if args.repeat > 1:
        cpus = [r["modules"]["total_cpu"]["median_ms"] for r in runs]
        walls = [r["modules"]["total"]["median_ms"] for r in runs]
        med = statistics.median(cpus)
        print(f"{args.repeat} runs (table above: the last): total CPU medians "
              f"{', '.join(f'{c:.2f}' for c in cpus)} ms; median over runs CPU {med:.2f} ms "
              f"({med / TARGET_MEDIAN_MS:.2f}x the target), wall {statistics.median(walls):.2f} ms")
        res["runs_total_cpu_median_ms"] = cpus
        res["runs_total_wall_median_ms"] = walls
    if args.json:
        res["command"] = cmd
        res["target_median_ms"] = TARGET_MEDIAN_MS
        Path(args.json).write_text(json.dumps(res, indent=2))
    return 0
