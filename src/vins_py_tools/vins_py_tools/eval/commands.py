"""`vins-tools eval GT EST`: ATE and RPE of an estimate against ground truth, JSON + table + plots.

The ATE rotation row is the attitude error after the alignment (angle of R_gt^T R_est_aligned); with --out its
series over time goes to attitude_error.csv. For a target-frame ground truth (not gravity-aligned, e.g. the
AprilGrid poses of `april2features`) use --align se3.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

from .align import Alignment
from .metrics import DEFAULT_MAX_DIFF_S, DEFAULT_RPE_FRACTIONS, evaluate, write_attitude_series


def register(sub) -> None:
    p = sub.add_parser("eval", help="ATE/RPE of a TUM estimate against EuRoC csv or TUM ground truth")
    p.add_argument("gt", type=Path, help="ground truth: EuRoC csv (ns, q w first) or TUM (s, q w last)")
    p.add_argument("est", type=Path, help="estimate: TUM (or EuRoC csv)")
    add_evaluation_options(p)
    p.add_argument("--out", type=Path, default=None,
                   help="folder for eval.json, attitude_error.csv (error over time) and the PNG plots")
    p.set_defaults(func=run)


def add_evaluation_options(p: argparse.ArgumentParser) -> None:
    """The options of evaluate() (shared with `vins-tools compare`, so that both give the same figures)."""
    p.add_argument("--align", choices=[a.value for a in Alignment], default=Alignment.POSYAW.value,
                   help="alignment of the estimate to the ground truth (default posyaw, for VIO)")
    p.add_argument("--max-diff", type=float, default=DEFAULT_MAX_DIFF_S,
                   help=f"time association tolerance in s (default {DEFAULT_MAX_DIFF_S})")
    p.add_argument("--offset", type=float, default=0.0, help="time offset added to the estimate stamps [s]")
    p.add_argument("--rpe-fractions", type=float, nargs="*", default=list(DEFAULT_RPE_FRACTIONS),
                   help="RPE sub-trajectory lengths as fractions of the ground-truth length")
    p.add_argument("--rpe-lengths", type=float, nargs="*", default=[], help="extra RPE lengths in metres")


def evaluation_options(args: argparse.Namespace) -> dict:
    """Keyword arguments of evaluate() from the options add_evaluation_options() added."""
    return {"align": args.align, "max_diff": args.max_diff, "offset_s": args.offset,
            "rpe_fractions": args.rpe_fractions, "rpe_lengths_m": args.rpe_lengths}


def run(args: argparse.Namespace) -> int:
    result = evaluate(args.gt, args.est, keep_arrays=args.out is not None, **evaluation_options(args))
    print(format_table(result))
    if args.out is not None:
        from .plots import write_plots  # matplotlib only when asked

        args.out.mkdir(parents=True, exist_ok=True)
        pngs = write_plots(result, args.out)
        arrays = result.pop("_arrays")
        series = write_attitude_series(args.out / "attitude_error.csv", arrays["t"], arrays["rot_err"],
                                       arrays["trans_err"])
        result["attitude_error_csv"] = series.name
        (args.out / "eval.json").write_text(json.dumps(result, indent=2))
        print(f"wrote {args.out / 'eval.json'}, {series.name} and {', '.join(p.name for p in pngs)}")
    return 0


def format_table(r: dict) -> str:
    lines = [f"ground truth {r['gt_file']} ({r['num_gt']} poses), estimate {r['est_file']} ({r['num_est']} poses)",
             f"matched {r['num_matched']} poses within {r['max_diff_s']} s; alignment {r['align']} "
             f"(yaw {r['alignment']['yaw_deg']:.3f} deg, scale {r['alignment']['scale']:.5f})",
             "ATE        rmse       mean     median        max",
             f"trans [m] {r['ate_trans_rmse_m']:8.4f} {r['ate_trans_mean_m']:10.4f} "
             f"{r['ate_trans_median_m']:10.4f} {r['ate_trans_max_m']:10.4f}",
             f"rot [deg] {r['ate_rot_rmse_deg']:8.4f} {r['ate_rot_mean_deg']:10.4f} "
             f"{r['ate_rot_median_deg']:10.4f} {r['ate_rot_max_deg']:10.4f}   "
             f"(attitude error after alignment; final pose {r['ate_rot_final_deg']:.4f} deg)",
             "RPE  length [m]  samples  trans mean [m]  trans [%]  rot mean [deg]  yaw mean [deg]"]
    for e in r["rpe"]:
        if e["num_samples"] == 0:
            lines.append(f"     {e['length_m']:10.2f}  {0:7d}  (too few samples)")
            continue
        lines.append(f"     {e['length_m']:10.2f}  {e['num_samples']:7d}  {e['trans_m']['mean']:14.4f}  "
                     f"{e['trans_perc']['mean']:9.3f}  {e['rot_deg']['mean']:14.4f}  {e['yaw_deg']['mean']:14.4f}")
    return "\n".join(lines)
