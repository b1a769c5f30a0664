"""`vins-tools report RUN_DIR --gt FILE --out DIR`: one run's report folder (report.md, report.json, PNG plots).

Contents: ATE after posyaw and SE3 alignment and RPE (vins_py_tools.eval), initialization time and attempts
(init_report), resets and dropped inputs (events.jsonl), the per-module timing table of the paper's Table 2
(timing), CPU use per process over time like the paper's Figure 2 (cpu_usage.csv from cpu_monitor, when present),
and the IMU-rate output rate.
"""
from __future__ import annotations

import argparse
import json
import math
from collections import Counter
from pathlib import Path

import numpy as np

from . import cpu_monitor, init_report, run_io, timing
from .errors import ToolError

PLOT_TRAJECTORY = "trajectory_top.png"
PLOT_ERROR = "error_over_time.png"
PLOT_CPU = "cpu_usage.png"


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_trajectory(ev: dict, png: Path, title: str) -> None:
    plt = _plt()
    a = ev["_arrays"]
    fig, ax = plt.subplots(figsize=(6.5, 6))
    ax.plot(a["p_gt"][:, 0], a["p_gt"][:, 1], "-", color="0.3", lw=1.2, label="ground truth")
    ax.plot(a["p_est_aligned"][:, 0], a["p_est_aligned"][:, 1], "-", color="tab:blue", lw=1.0,
            label=f"VINS-Stereo ({ev['align']} aligned)")
    ax.plot(a["p_gt"][0, 0], a["p_gt"][0, 1], "o", color="tab:green", label="start")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(png, dpi=90)
    plt.close(fig)


def plot_errors(evs: dict[str, dict], png: Path) -> None:
    plt = _plt()
    fig, (ax_t, ax_r) = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for name, ev in evs.items():
        a = ev["_arrays"]
        t = a["t"] - a["t"][0]
        ax_t.plot(t, a["trans_err"] * 100.0, lw=0.9, label=f"{name} (RMSE {ev['ate_trans_rmse_m'] * 100:.1f} cm)")
        ax_r.plot(t, a["rot_err"], lw=0.9, label=f"{name} (RMSE {ev['ate_rot_rmse_deg']:.2f} deg)")
    ax_t.set_ylabel("position error [cm]")
    ax_r.set_ylabel("rotation error [deg]")
    ax_r.set_xlabel("time since first estimate [s]")
    for ax in (ax_t, ax_r):
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8, framealpha=0.6)
    ax_t.set_title("absolute error over time")
    fig.tight_layout()
    fig.savefig(png, dpi=90)
    plt.close(fig)


def plot_cpu(series: cpu_monitor.CpuSeries, png: Path) -> None:
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 3.5))
    labels = sorted(series.cpu, key=lambda k: -series.mean_percent(k))
    for label in labels:
        ax.plot(series.t[label], series.cpu[label], lw=1.0, label=f"{label} (mean {series.mean_percent(label):.0f} %)")
    ax.set_xlabel("wall time [s]")
    ax.set_ylabel("CPU [% of one core]")
    ax.set_ylim(bottom=0)
    ax.set_title("CPU use per process (2 Hz samples)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=7)
    fig.tight_layout()
    fig.savefig(png, dpi=90)
    plt.close(fig)


def rate_of_tum(path: Path) -> float | None:
    """Output rate [Hz] of a TUM file: lines / stamp span."""
    if not path.is_file():
        return None
    stamps = []
    for line in path.read_text().splitlines():
        f = line.split()
        if f and not f[0].startswith("#"):
            try:
                stamps.append(float(f[0]))
            except ValueError:
                raise ToolError(f"{path}: not a number in {line!r}") from None
    if len(stamps) < 2 or stamps[-1] <= stamps[0]:
        return None
    return (len(stamps) - 1) / (stamps[-1] - stamps[0])


def _m(x) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{x:.3f}"


def rpe_means(ev: dict) -> tuple[float, float]:
    """Mean over the sub-trajectory lengths of the RPE translation [%] and rotation [deg/m]."""
    tr = [r["trans_perc"]["mean"] for r in ev.get("rpe", []) if r["trans_perc"]["mean"] is not None]
    rot = [r["rot_deg_per_m"]["mean"] for r in ev.get("rpe", []) if r["rot_deg_per_m"]["mean"] is not None]
    return (float(np.mean(tr)) if tr else math.nan, float(np.mean(rot)) if rot else math.nan)


STATIC_PATH_M = 0.5  # below this ground-truth path length a run counts as static


def drift_since_first(traj: Path, p_gt) -> dict:
    """Alignment-free figures for a static run (the rostest's criterion): how far the estimate moves from its first
    pose (max position change, max rotation angle of R_0^T R_k) and how far the ground truth moves."""
    import numpy as np
    from scipy.spatial.transform import Rotation

    est = np.loadtxt(traj, ndmin=2)
    p, q = est[:, 1:4], est[:, 4:8]                       # TUM: x y z qx qy qz qw
    r = Rotation.from_quat(q)
    rot = np.degrees((r[0].inv() * r).magnitude())
    gt_path = float(np.sum(np.linalg.norm(np.diff(p_gt, axis=0), axis=1))) if len(p_gt) > 1 else 0.0
    return {"drift_pos_m": float(np.max(np.linalg.norm(p - p[0], axis=1))), "drift_rot_deg": float(np.max(rot)),
            "gt_motion_m": float(np.max(np.linalg.norm(p_gt - p_gt[0], axis=1))),
            "static": gt_path < STATIC_PATH_M}


def make_report(run_dir: str | Path, gt: str | Path, out_dir: str | Path, cpu_csv: str | Path | None = None,
                title: str = "VINS-Stereo run", context: dict | None = None) -> dict:
    """Write report.md, report.json and plots into out_dir; return the summary dict (also in report.json)."""
    from .eval.metrics import evaluate  # heavy (evo); only here

    run_dir, out = Path(run_dir), Path(out_dir)
    traj = run_dir / run_io.TRAJECTORY
    if not traj.is_file():
        raise ToolError(f"{traj}: no such file (the run wrote no trajectory)")
    out.mkdir(parents=True, exist_ok=True)
    summary: dict = {"run_dir": str(run_dir), "gt": str(gt), "title": title, **(context or {})}
    md = [f"# {title}", ""]
    if context:
        md += [f"- {k}: `{v}`" for k, v in context.items()] + [""]
    md += [f"- run folder: `{run_dir}`", f"- ground truth: `{gt}`", ""]

    # --- accuracy
    evs: dict[str, dict] = {}
    not_aligned: dict[str, str] = {}
    for name in ("posyaw", "se3"):
        try:
            evs[name] = evaluate(gt, traj, align=name, keep_arrays=True)
        except ToolError as exc:
            if name == "posyaw":
                raise  # no overlap, bad file: nothing to report on
            not_aligned[name] = str(exc)  # e.g. se3 (Umeyama) on a static trajectory
    plot_trajectory(evs["posyaw"], out / PLOT_TRAJECTORY, f"top view, {evs['posyaw']['num_matched']} poses")
    plot_errors(evs, out / PLOT_ERROR)
    md += ["## Accuracy", "", "| alignment | ATE RMSE [m] | mean [m] | median [m] | max [m] | rot RMSE [deg] | "
           "RPE trans [%] | RPE rot [deg/m] |", "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for name, ev in evs.items():
        rt, rr = rpe_means(ev)
        md.append(f"| {name} | {_m(ev['ate_trans_rmse_m'])} | {_m(ev['ate_trans_mean_m'])} | "
                  f"{_m(ev['ate_trans_median_m'])} | {_m(ev['ate_trans_max_m'])} | {_m(ev['ate_rot_rmse_deg'])} | "
                  f"{_m(rt)} | {_m(rr)} |")
        summary[f"ate_{name}_m"] = ev["ate_trans_rmse_m"]
        summary[f"ate_rot_{name}_deg"] = ev["ate_rot_rmse_deg"]
        summary[f"rpe_trans_perc_{name}"] = rt
        summary[f"rpe_rot_deg_per_m_{name}"] = rr
    for name, why in not_aligned.items():
        md.append(f"| {name} | not computable: {why.split(': ', 1)[-1]} | | | | | | |")
        summary[f"ate_{name}_m"] = None
    ev = evs["posyaw"]
    summary["num_matched"] = ev["num_matched"]
    summary["gt_length_m"] = ev["matched_gt_length_m"]
    md += ["", f"{ev['num_matched']} of {ev['num_est']} estimated poses matched to ground truth; matched path "
           f"length {ev['matched_gt_length_m']:.1f} m.", "",
           f"![trajectory]({PLOT_TRAJECTORY})", "", f"![error]({PLOT_ERROR})", ""]
    drift = drift_since_first(traj, ev["_arrays"]["p_gt"])
    summary.update(drift)
    if drift["static"]:
        md += [f"Static run (ground truth moves {drift['gt_motion_m'] * 1000:.1f} mm at most): the alignment's yaw is "
               f"undefined, so the rotation errors above say nothing. Drift of the estimate from its first pose: "
               f"position {drift['drift_pos_m'] * 1000:.1f} mm, orientation {drift['drift_rot_deg']:.2f} deg "
               f"(max over the run).", ""]
    md += ["RPE per sub-trajectory length (posyaw):", "", "| length [m] | samples | trans mean [m] | trans [%] | "
           "rot mean [deg] | yaw mean [deg] |", "|---:|---:|---:|---:|---:|---:|"]
    for r in ev.get("rpe", []):
        md.append(f"| {r['length_m']:.2f} | {r['num_samples']} | {_m(r['trans_m']['mean'])} | "
                  f"{_m(r['trans_perc']['mean'])} | {_m(r['rot_deg']['mean'])} | {_m(r['yaw_deg']['mean'])} |")
    md.append("")

    # --- initialization, resets, run summary
    md += ["## Initialization and failures", ""]
    init_log = run_dir / run_io.INIT_LOG
    summary["init_time_s"] = None
    if init_log.is_file():
        log, init_md = init_report.write_report(init_log, out / "init")
        summary["init_time_s"] = log.time_to_init()
        summary["init_attempts"] = len(log.attempts)
        md.append(f"- initialization: " + ("**not initialized**" if log.time_to_init() is None else
                  f"{log.time_to_init():.2f} s after the first frame") + f", {len(log.attempts)} attempts "
                  f"([details](init/{init_md.name}))")
    else:
        md.append(f"- no {run_io.INIT_LOG} in the run folder")
    events_path = run_dir / run_io.EVENTS
    summary["events"] = {}
    if events_path.is_file():
        events = run_io.read_jsonl(events_path, ("stamp_ns", "event"))
        counts = Counter(e["event"] for e in events)
        summary["events"] = dict(counts)
        md.append("- events: " + (", ".join(f"{n} {k}" for k, n in counts.most_common()) or "none"))
        t_first = float(ev["_arrays"]["t"][0])
        for e in [e for e in events if "reset" in str(e["event"])][:10]:
            md.append(f"  - {e['event']} at t = {int(e['stamp_ns']) * 1e-9 - t_first:.2f} s: {e.get('reason', '')}")
    run_summary_path = run_dir / run_io.SUMMARY
    if run_summary_path.is_file():
        rs = run_io.read_summary(run_summary_path)
        summary["run_summary"] = rs
        md.append("- summary.json: " + ", ".join(f"{k} {v}" for k, v in rs.items() if not isinstance(v, (dict, list))))
        if summary["init_time_s"] is None:
            summary["init_time_s"] = run_io.summary_value(rs, "init_time_s", "init_time")
    imu_rate = rate_of_tum(run_dir / run_io.IMU_PROPAGATE)
    summary["imu_propagate_hz"] = imu_rate
    summary["trajectory_hz"] = rate_of_tum(traj)
    md.append(f"- output rates: window {_m(summary['trajectory_hz'])} Hz, IMU-propagated {_m(imu_rate)} Hz")
    md.append("")

    # --- timing (Table 2)
    csvs = [run_dir / run_io.TIMING_FRONTEND, run_dir / run_io.TIMING_BACKEND]
    present = [p for p in csvs if p.is_file()]
    md += ["## Timing per module (layout of the paper's Table 2)", ""]
    summary["timing"] = {}
    data_seconds = None
    if present:
        groups = timing.stats_for_files(present)
        md += [timing.format_table(groups, markdown=True), ""]
        for kind, path, stats in groups:
            summary["timing"][kind] = [s.__dict__ for s in stats]
            _, table = run_io.read_timing(path)
            if kind == "frontend":
                data_seconds = timing.observed_seconds(table["stamp_ns"])
            else:
                summary["backend_seconds"] = timing.observed_seconds(table["stamp_ns"])
    else:
        md += ["no timing CSV in the run folder", ""]
    summary["data_seconds"] = data_seconds
    be_s = summary.get("backend_seconds")
    if data_seconds and be_s and be_s < 0.9 * data_seconds:
        summary["warning"] = (f"the back end processed only {be_s:.1f} s of the {data_seconds:.1f} s of tracked "
                              f"frames: it fell behind real time and the input ended first")
        md += [f"**Warning:** {summary['warning']}.", ""]

    # --- CPU (Figure 2)
    cpu_path = Path(cpu_csv) if cpu_csv else run_dir / run_io.CPU_USAGE
    summary["cpu"] = {}
    if cpu_path.is_file():
        series = cpu_monitor.read_csv(cpu_path)
        if series.cpu:
            plot_cpu(series, out / PLOT_CPU)
            md += ["## CPU use (like the paper's Figure 2)", "", "| process | mean [% core] | max [% core] | "
                   "CPU seconds |", "|---|---:|---:|---:|"]
            for label in sorted(series.cpu, key=lambda k: -series.mean_percent(k)):
                mean, peak = series.mean_percent(label), max(series.cpu[label])
                md.append(f"| {label} | {mean:.1f} | {peak:.1f} | {series.cpu_seconds.get(label, 0.0):.2f} |")
                summary["cpu"][label] = {"mean_percent": mean, "max_percent": peak,
                                         "cpu_seconds": series.cpu_seconds.get(label, 0.0)}
            total = sum(series.cpu_seconds.values())
            summary["cpu_seconds_total"] = total
            if data_seconds:
                summary["cpu_seconds_per_data_second"] = total / data_seconds
                md.append(f"\nAll processes: {total:.1f} CPU s for {data_seconds:.1f} s of data = "
                          f"{total / data_seconds:.2f} CPU s per second of data.")
            md += ["", f"![cpu]({PLOT_CPU})", ""]
    (out / "report.md").write_text("\n".join(md) + "\n")
    (out / "report.json").write_text(json.dumps(summary, indent=2, default=float) + "\n")
    return summary


def run(args: argparse.Namespace) -> int:
    summary = make_report(args.run_dir, args.gt, args.out, cpu_csv=args.cpu)
    se3 = summary["ate_se3_m"]
    print(f"ATE posyaw {summary['ate_posyaw_m']:.3f} m, se3 " + ("n/a" if se3 is None else f"{se3:.3f} m"))
    print(f"wrote {Path(args.out) / 'report.md'}")
    return 0


def register(sub) -> None:
    p = sub.add_parser("report", help="report folder (Markdown + PNG) of one run against ground truth")
    p.add_argument("run_dir", help="output folder of a run (trajectory.tum, timing_*.csv, init_log.jsonl, ...)")
    p.add_argument("--gt", required=True, help="ground truth (EuRoC csv or TUM)")
    p.add_argument("--out", required=True, help="report folder to write")
    p.add_argument("--cpu", help="cpu_usage.csv (default: RUN_DIR/cpu_usage.csv)")
    p.set_defaults(func=run)
