"""`vins-tools bench frontend`: front-end time per stereo frame (ft_bench, no ROS), with and without IMU prediction.

Runs install/feature_tracker/lib/feature_tracker/ft_bench on the real excerpt ($VINS_SHARED_DATA/euroc_micro) and on
a synthetic sequence (`vins-tools simulate --builtin fast`), each with and without the eq. 1-5 prediction, at
--max-cnt features (200) with detection at the config's detection_rate, pinned to one core when `taskset` exists,
one OpenCV thread. Prints median and p95 per-frame wall and thread-CPU time, their ratio to the --target-ms budget
(5 ms, issue 4), the per-module CPU medians, the KLT failure rate and initial-guess error, and the with/without
ratios. On a shared machine the wall time includes waiting for the core; the CPU time is what a frame costs.
A benchmark: nothing here is asserted.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

from ..errors import ToolError
from ..paths import REPO_ROOT, default_config, shared_data_dir

FT_BENCH = REPO_ROOT / "install" / "feature_tracker" / "lib" / "feature_tracker" / "ft_bench"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--ft-bench", default=str(FT_BENCH), help="ft_bench binary [%(default)s]")
    p.add_argument("--config", default=str(default_config()), help="front-end config [%(default)s]")
    p.add_argument("--real", default=None, help="real ASL folder [$VINS_SHARED_DATA/euroc_micro]")
    p.add_argument("--synthetic", default=None,
                   help="synthetic ASL folder; simulated into --work if absent (--builtin fast, 5 s, seed 1)")
    p.add_argument("--work", default="/tmp/vins_bench_frontend", help="scratch folder [%(default)s]")
    p.add_argument("--max-cnt", type=int, default=200, help="features per frame [%(default)s]")
    p.add_argument("--repeat", type=int, default=1, help="runs per case; the one with the lowest median is kept")
    p.add_argument("--no-pin", action="store_true", help="do not pin ft_bench to one core with taskset")
    p.add_argument("--target-ms", type=float, default=5.0, help="per-frame budget for the ratios [%(default)s]")
    p.add_argument("--json", default=None, help="also write the results to this JSON file")


def ground_truth_gyro_bias(asl: Path) -> str | None:
    """b_w of the first ground-truth row, standing in for the estimator's bias output (None if absent)."""
    gt = asl / "mav0" / "state_groundtruth_estimate0" / "data.csv"
    if not gt.is_file():
        return None
    for line in gt.read_text().splitlines():
        if line.startswith("#") or not line.strip():
            continue
        f = line.split(",")
        if len(f) < 14:
            raise ToolError(f"{gt}: expected at least 14 columns (b_w in 11-13), got {len(f)}")
        return ",".join(x.strip() for x in f[11:14])
    return None


def simulate(out: Path) -> Path:
    if (out / "mav0" / "cam0" / "data.csv").is_file():
        return out
    cmd = [sys.executable, "-m", "vins_py_tools.cli", "simulate", str(out), "--builtin", "fast", "--duration", "5",
           "--seed", "1", "--no-bag", "--overwrite", "--quiet"]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        raise ToolError(f"simulate failed ({' '.join(cmd)}):\n{res.stderr[-2000:]}")
    return out


def run_case(args, asl: Path, prediction: bool) -> dict:
    cmd = [args.ft_bench, "--asl", str(asl), "--config", args.config, "--max-cnt", str(args.max_cnt), "--threads",
           "1", "--quiet"]
    if not prediction:
        cmd.append("--no-imu-prediction")
    bias = ground_truth_gyro_bias(asl)
    if bias:
        cmd += ["--gyro-bias", bias]
    if not args.no_pin and shutil.which("taskset"):
        cmd = ["taskset", "-c", "0"] + cmd
    best = None
    for _ in range(max(1, args.repeat)):
        res = subprocess.run(cmd, capture_output=True, text=True)  # ft_bench finds its library via RUNPATH
        if res.returncode != 0:
            raise ToolError(f"ft_bench failed on {asl} (exit {res.returncode}): {res.stderr.strip()[-2000:]}")
        lines = [ln for ln in res.stdout.splitlines() if ln.startswith("SUMMARY ")]
        if not lines:
            raise ToolError(f"ft_bench printed no SUMMARY line for {asl}")
        s = json.loads(lines[-1][len("SUMMARY "):])
        if best is None or s["median_total_ms"] < best["median_total_ms"]:
            best = s
    best["command"] = " ".join(cmd)
    return best


def run(args) -> int:
    if not Path(args.ft_bench).is_file():
        raise ToolError(f"{args.ft_bench}: ft_bench not built (colcon build --packages-select feature_tracker)")
    real = Path(args.real) if args.real else shared_data_dir() / "euroc_micro"
    if not (real / "mav0" / "cam0" / "data.csv").is_file():
        raise ToolError(f"{real}: no mav0/cam0/data.csv (set VINS_SHARED_DATA or --real)")
    synth = Path(args.synthetic) if args.synthetic else simulate(Path(args.work) / "sim_fast")
    results = {}
    print(f"ft_bench, {args.max_cnt} features, one OpenCV thread"
          f"{'' if args.no_pin or not shutil.which('taskset') else ', pinned to core 0'}")
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"load average {load:.2f} on {os.cpu_count()} cores (wall times grow with it; cpu_ms is the thread's CPU "
          f"time per frame)")
    header = (f"{'sequence':<12} {'prediction':<10} {'frames':>6} {'wall_med':>8} {'wall_p95':>8} {'cpu_med':>8} "
              f"{'cpu_p95':>8} {'proc_med':>8} {'cpu/tgt':>7} {'feat':>6} {'stereo':>6} {'klt_fail':>8} "
              f"{'guess_px':>8}")
    print(header)
    for name, asl in (("euroc_micro", real), ("sim_fast", synth)):
        for pred in (True, False):
            s = run_case(args, asl, pred)
            s["target_ms"] = args.target_ms
            results[f"{name}/{'on' if pred else 'off'}"] = s
            print(f"{name:<12} {'on' if pred else 'off':<10} {s['frames']:>6} {s['median_total_ms']:>8.2f} "
                  f"{s['p95_total_ms']:>8.2f} {s['median_cpu_ms']:>8.2f} {s['p95_cpu_ms']:>8.2f} "
                  f"{s['median_process_cpu_ms']:>8.2f} {s['median_cpu_ms'] / args.target_ms:>7.3f} "
                  f"{s['features_per_frame']:>6.1f} {s['stereo_ratio']:>6.3f} {s['klt_failure_rate']:>8.4f} "
                  f"{s['guess_error_px']:>8.3f}")
    print(f"\nratio to the {args.target_ms:g} ms target (median; <= 1 meets it):")
    for k, s in results.items():
        t = args.target_ms
        print(f"  {k:<16} wall {s['median_total_ms'] / t:.3f} (p95 {s['p95_total_ms'] / t:.3f}), "
              f"thread cpu {s['median_cpu_ms'] / t:.3f} (p95 {s['p95_cpu_ms'] / t:.3f})")
    print("\nper-module thread CPU, median ms (det_p95: p95 over all frames, i.e. what a detection frame costs):")
    print(f"  {'case':<16} {'predict':>8} {'track':>8} {'stereo':>8} {'detect':>8} {'det_p95':>8} {'ransac':>8}")
    for k, s in results.items():
        print(f"  {k:<16} {s['median_prediction_cpu_ms']:>8.3f} {s['median_tracking_cpu_ms']:>8.3f} "
              f"{s['median_stereo_cpu_ms']:>8.3f} {s['median_detection_cpu_ms']:>8.3f} "
              f"{s['p95_detection_cpu_ms']:>8.3f} {s['median_ransac_cpu_ms']:>8.3f}")
    print("\nratios (with / without prediction):")
    for name in ("euroc_micro", "sim_fast"):
        on, off = results[f"{name}/on"], results[f"{name}/off"]
        ratio = lambda k: on[k] / off[k] if off[k] else float("nan")  # noqa: E731
        print(f"  {name:<12} median time {ratio('median_total_ms'):.3f}, p95 time {ratio('p95_total_ms'):.3f}, "
              f"median cpu {ratio('median_cpu_ms'):.3f}, "
              f"KLT failure rate {ratio('klt_failure_rate'):.3f}, initial-guess error {ratio('guess_error_px'):.3f}")
    print("\ncommands:")
    for k, s in results.items():
        print(f"  {k}: {s['command']}")
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2))
    return 0
