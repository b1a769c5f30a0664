"""`vins-tools soak`: a long run of the ROS pipeline at rate 1, with resident memory and latency every 10 s.

The built-in `soak_loop` (2 s on the floor, take-off, then a figure-eight that repeats exactly every 20 s) is
rendered once; launch/vins_stereo_soak.launch plays it through nodes/soak_player.py, which replays its periodic
part with stamps moved on by one period per pass for --minutes (30 by default), in real time, and measures the
latency of each odometry message (frame published -> odometry received). This process samples the resident
memory of VINS-Stereo's processes (cpu_monitor, 2 Hz), and afterwards evaluates the trajectory against the ground
truth tiled the same way: posyaw ATE over the whole run and over each minute (no loop closure: the whole-run
figure holds the drift of the whole flight, the per-minute one what a controller sees).

Pass criteria (issue 15): memory growth after the first minute under 5 MB, latency p99 under 100 ms, no reset,
every minute's ATE within the accuracy suite's goal of 0.05 m. `--write-docs` puts the figures into
docs/benchmarks.md between `<!-- soak:begin -->` and `<!-- soak:end -->`.
"""
from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

import numpy as np

from .. import run_io
from ..cpu_monitor import ROS_INFRASTRUCTURE
from ..errors import ToolError
from ..eval.align import align_posyaw
from ..eval.metrics import evaluate
from ..eval.trajectory import load_trajectory, write_tum
from ..paths import REPO_ROOT, default_config
from ..sim.builtins import SOAK_LOOP_START_S, SOAK_PERIOD_S
from . import accuracy

LAUNCH = REPO_ROOT / "launch" / "vins_stereo_soak.launch"
SAMPLE_S = 10.0
MAX_GROWTH_MB, MAX_P99_MS, MAX_MINUTE_ATE_M = 5.0, 100.0, 0.05


def tile_groundtruth(gt_csv: Path, out: Path, minutes: float) -> Path:
    """The render's ground truth as the player plays it: once to the loop's end, then the loop, shifted."""
    t, p, q = load_trajectory(gt_csv)
    start, end = t[0] + SOAK_LOOP_START_S, t[0] + SOAK_LOOP_START_S + SOAK_PERIOD_S
    first, loop = t < end, (t >= start) & (t < end)
    ts, ps, qs = [t[first]], [p[first]], [q[first]]
    k = 1
    while start + k * SOAK_PERIOD_S <= t[0] + minutes * 60.0:
        ts.append(t[loop] + k * SOAK_PERIOD_S)
        ps.append(p[loop])
        qs.append(q[loop])
        k += 1
    write_tum(out, np.concatenate(ts), np.concatenate(ps), np.concatenate(qs))
    return out


def minute_ates(gt_tum: Path, est_tum: Path) -> list[float]:
    """posyaw ATE RMSE [m] of each full minute of the estimate, each minute aligned on its own."""
    tg, pg, _ = load_trajectory(gt_tum)
    te, pe, _ = load_trajectory(est_tum)
    idx = np.clip(np.searchsorted(tg, te), 1, len(tg) - 1)
    idx = np.where(np.abs(tg[idx - 1] - te) < np.abs(tg[idx] - te), idx - 1, idx)
    ok = np.abs(tg[idx] - te) < 0.02
    te, pe, pg = te[ok], pe[ok], pg[idx[ok]]
    out = []
    for m in range(int((te[-1] - te[0]) // 60.0)):
        sel = (te >= te[0] + 60.0 * m) & (te < te[0] + 60.0 * (m + 1))
        if sel.sum() < 100:
            out.append(float("nan"))  # a minute without tracking counts as failed
            continue
        a = align_posyaw(pe[sel], pg[sel])
        err = a.apply(pe[sel], np.tile(np.eye(3), (int(sel.sum()), 1, 1)))[0] - pg[sel]
        out.append(float(np.sqrt(np.mean(np.sum(err ** 2, axis=1)))))
    return out


def memory_series(cpu_csv: Path) -> list[tuple[float, float]]:
    """(t [s] from the first sample of a VINS-Stereo process, summed RSS [MB]) every SAMPLE_S."""
    by_t: dict[float, float] = {}
    with cpu_csv.open() as fh:
        for row in csv.DictReader(fh):
            if row["label"] in ROS_INFRASTRUCTURE or row["label"] in ("player", "python3"):
                continue
            t = float(row["t_s"])
            by_t[t] = by_t.get(t, 0.0) + float(row["rss_mb"])
    if not by_t:
        raise ToolError(f"{cpu_csv}: no sample of a VINS-Stereo process")
    ts = sorted(by_t)
    out, next_t = [], ts[0]
    for t in ts:
        if t >= next_t:
            out.append((round(t - ts[0], 1), round(by_t[t], 1)))
            next_t += SAMPLE_S
    return out


def latency_series(lat_csv: Path) -> tuple[np.ndarray, list[tuple[float, float, float]]]:
    """All latencies [ms], and (t [s], p50, p99) of each SAMPLE_S."""
    with lat_csv.open() as fh:
        rows = [(float(r["wall_s"]), float(r["latency_ms"])) for r in csv.DictReader(fh)]
    if not rows:
        raise ToolError(f"{lat_csv}: no odometry was received for any frame")
    t, lat = np.array(rows).T
    series = []
    for k in range(int(t[-1] // SAMPLE_S) + 1):
        sel = (t >= k * SAMPLE_S) & (t < (k + 1) * SAMPLE_S)
        if sel.any():
            series.append((k * SAMPLE_S, float(np.percentile(lat[sel], 50)), float(np.percentile(lat[sel], 99))))
    return lat, series


def analyse(run_dir: Path, gt_csv: Path, minutes: float) -> dict:
    mem = memory_series(run_dir / run_io.CPU_USAGE)
    lat, lat_series = latency_series(run_dir / "soak" / "latency.csv")
    after = [m for t, m in mem if t >= 60.0]
    events = run_io.read_jsonl(run_dir / run_io.EVENTS, ("stamp_ns", "event")) if (run_dir / run_io.EVENTS).is_file() else []
    resets = [e for e in events if e["event"] in ("reset", "clock_jump")]
    gt_tum = tile_groundtruth(gt_csv, run_dir / "groundtruth_tiled.tum", minutes)
    whole = evaluate(gt_tum, run_dir / "trajectory.tum", "posyaw")
    per_min = minute_ates(gt_tum, run_dir / "trajectory.tum")
    player = json.loads((run_dir / "soak" / "player.json").read_text())
    _, backend = run_io.read_timing(run_dir / run_io.TIMING_BACKEND)
    own = backend["stamp_latency_ms"] if "stamp_latency_ms" in backend.columns else np.array([np.nan])
    r = {
        "minutes": minutes, "player": player,
        "rss_mb_at_60s": after[0] if after else float("nan"),
        "rss_mb_end": mem[-1][1],
        "rss_growth_mb": (max(after) - after[0]) if after else float("nan"),
        "latency_ms": {"p50": float(np.percentile(lat, 50)), "p95": float(np.percentile(lat, 95)),
                       "p99": float(np.percentile(lat, 99)), "max": float(lat.max()), "n": int(lat.size)},
        # The estimator's own stamp_latency_ms (timing_backend.csv), to compare with the player's measurement.
        "estimator_stamp_latency_ms": {"p50": float(np.percentile(own, 50)), "p99": float(np.percentile(own, 99)),
                                       "n": int(own.size)},
        "frames_answered": int(lat.size), "resets": len(resets), "reset_events": resets[:5],
        "ate_posyaw_m": whole["ate_trans_rmse_m"], "minute_ate_m": per_min,
        "memory_series": mem, "latency_series": lat_series,
    }
    worst_min = max(per_min) if per_min and not any(np.isnan(per_min)) else float("nan")
    r["checks"] = {
        f"memory growth after the first minute < {MAX_GROWTH_MB:g} MB": r["rss_growth_mb"] < MAX_GROWTH_MB,
        f"latency p99 < {MAX_P99_MS:g} ms": r["latency_ms"]["p99"] < MAX_P99_MS,
        "no reset": not resets,
        f"every minute's posyaw ATE <= {MAX_MINUTE_ATE_M:g} m": bool(worst_min <= MAX_MINUTE_ATE_M),
    }
    return r


def report_lines(r: dict) -> list[str]:
    lat = r["latency_ms"]
    pm = [m for m in r["minute_ate_m"] if not np.isnan(m)]
    lines = [
        f"{r['minutes']:g} min at rate 1 ({r['player']['frames']} stereo frames, {r['player']['passes']} passes of the "
        f"loop, {r['player']['late_frames']} frames the player sent late)",
        f"resident memory of VINS-Stereo's processes: {r['rss_mb_at_60s']:.1f} MB at 1 min, {r['rss_mb_end']:.1f} MB "
        f"at the end, growth after the first minute {r['rss_growth_mb']:.1f} MB (max - value at 1 min)",
        f"latency frame -> odometry over {lat['n']} frames: p50 {lat['p50']:.1f} ms, p95 {lat['p95']:.1f} ms, "
        f"p99 {lat['p99']:.1f} ms, max {lat['max']:.1f} ms (the estimator's own stamp_latency_ms: p50 "
        f"{r['estimator_stamp_latency_ms']['p50']:.1f} ms, p99 {r['estimator_stamp_latency_ms']['p99']:.1f} ms)",
        f"resets: {r['resets']}",
        f"posyaw ATE: whole run {r['ate_posyaw_m']:.3f} m (drift of the whole flight, no loop closure); each minute "
        f"aligned on its own: median {np.median(pm) if pm else float('nan'):.3f} m, worst "
        f"{max(r['minute_ate_m']) if r['minute_ate_m'] else float('nan'):.3f} m",
    ]
    lines += [f"{'ok  ' if ok else 'FAIL'} {name}" for name, ok in r["checks"].items()]
    return lines


def series_table(r: dict) -> str:
    lat = {t: (p50, p99) for t, p50, p99 in r["latency_series"]}
    rows = ["| t [min] | RSS [MB] | latency p50 [ms] | latency p99 [ms] |", "|---:|---:|---:|---:|"]
    for t, mb in r["memory_series"]:
        if int(t) % 60 >= SAMPLE_S:  # one row a minute in the docs
            continue
        key = min(lat, key=lambda k: abs(k - t)) if lat else None
        p50, p99 = lat[key] if key is not None else (float("nan"), float("nan"))
        rows.append(f"| {t / 60.0:.0f} | {mb:.1f} | {p50:.1f} | {p99:.1f} |")
    return "\n".join(rows)


def run_soak(args: argparse.Namespace, asl: Path, run_dir: Path) -> float:
    from .. import demo

    demo.check_ros(LAUNCH)
    if run_dir.exists():
        import shutil
        shutil.rmtree(run_dir)
    setup = REPO_ROOT / "install" / "setup.bash"
    port = demo.free_port()
    launch_args = [f"asl:={asl.resolve()}", f"minutes:={args.minutes:g}", f"loop_start:={SOAK_LOOP_START_S:g}",
                   f"period:={SOAK_PERIOD_S:g}", f"config:={Path(args.config).resolve()}",
                   f"output_dir:={run_dir.resolve()}"]
    cmd = ["bash", "-c", f'source "{setup}" && exec roslaunch -p {port} "{LAUNCH}" ' +
           " ".join(f'"{a}"' for a in launch_args)]
    sup = demo.Supervisor()
    saved = demo.install_signal_handlers()
    try:
        return demo.run_pipeline(sup, cmd, run_dir, demo.ros_env(run_dir.parent / "ros_home", port),
                                 args.minutes * 60.0 + 300.0, f"soak of {args.minutes:g} min")
    finally:
        left = sup.shutdown()
        demo.restore_signal_handlers(saved)
        if left:
            print(f"warning: processes {left} did not exit", file=sys.stderr)


def run(args: argparse.Namespace) -> int:
    if args.minutes < 1.5:
        raise ToolError(f"--minutes {args.minutes:g}: at least 1.5 (memory growth is measured after the first minute)")
    out = Path(args.out)
    seq = accuracy.Sequence("soak_loop", "soak_loop", "builtin")
    asl = accuracy.asl_root(accuracy.ensure_sequence(seq, args.seed, None, Path(args.cache), bag=False))
    run_dir = out / "ros"
    wall = run_soak(args, asl, run_dir)
    r = analyse(run_dir, accuracy.groundtruth_of(asl), args.minutes)
    r["wall_s"] = wall
    print("\n=== soak, ROS pipeline")
    print("\n".join(report_lines(r)))
    (out / "soak.json").write_text(json.dumps(r, indent=2, default=float) + "\n")
    if args.write_docs:
        cmd = "vins-tools soak " + " ".join(sys.argv[2:])
        text = "\n".join([f"Command: `{cmd.strip()}` (seed {args.seed}; {accuracy.machine_line()}).", ""] +
                         [f"- {line}" for line in report_lines(r)] + ["", series_table(r)])
        accuracy.write_docs_block("soak", text, Path(args.docs))
        print(f"wrote the figures into {args.docs}")
    return 0 if all(r["checks"].values()) else 1


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--minutes", type=float, default=30.0, help="minutes of data to play at rate 1 [30]")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--config", default=str(default_config()))
    p.add_argument("--cache", default=str(accuracy.SIM_CACHE))
    p.add_argument("--out", default=str(REPO_ROOT / "results" / "soak"))
    p.add_argument("--write-docs", action="store_true")
    p.add_argument("--docs", default=str(REPO_ROOT / "docs" / "benchmarks.md"))


def register(sub) -> None:
    p = sub.add_parser("soak", help="long ROS run at rate 1: memory and latency every 10 s (issue 15)")
    add_arguments(p)
    p.set_defaults(func=run)
