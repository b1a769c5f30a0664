"""`vins-tools timing CSV... [--out FILE]`: per-module timing in the layout of the paper's Table 2.

Input: timing_frontend.csv and/or timing_backend.csv of a run (docs/architecture.md). Per module: mean, median and
95th percentile of its wall time [ms] over the updates in which it ran, and its update rate [Hz] from the stamps.

The back end's two latency rows (issue 15) end at a frame's odometry publish. latency_ms starts at its arrival at
the back end: queue wait plus solve, what grows when the back end falls behind (bounded by
estimator.max_queued_frames). stamp_latency_ms starts at the frame's stamp, as the IMU stream delivered that
instant (the arrival of the first IMU sample at or past it; vins_estimator/stream_clock.h): transport, front end,
queue and solve, on any clock of the data (live, a bag at any rate, the offline runner). Which rows count for a module: feature detection the rows with `detected` = 1 (it runs at ~10 Hz, paper 3.1); every
other module, totals included, the rows where its time is > 0 (marginalization is skipped on some updates, tracking
on the first frame, the back end's modules before initialization). Rate = runs / observed time, observed time = stamp span + one median frame interval,
so that N frames at 20 Hz give exactly 20 Hz and detection on every other frame exactly 10 Hz.
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import ToolError
from .run_io import Table, read_timing

# (label, column, kind, row rule) in the order of Table 2
FRONTEND_MODULES = [
    ("IMU prediction", "prediction_ms", "positive"),
    ("Feature tracking", "tracking_ms", "positive"),
    ("Stereo matching", "stereo_ms", "positive"),
    ("Feature detection", "detection_ms", "detected"),
    ("F-RANSAC", "ransac_ms", "positive"),
    ("Front-end total", "total_ms", "positive"),
]
BACKEND_MODULES = [
    ("Triangulation", "triangulation_ms", "positive"),
    ("Local BA", "local_ba_ms", "positive"),
    ("Marginalization", "marginalization_ms", "positive"),
    ("Back-end total", "total_ms", "positive"),
    # Not modules: to the odometry publish from the arrival at the back end and from the frame stamp (issue 15).
    ("Latency (arrival to publish)", "latency_ms", "positive"),
    ("Latency (stamp to publish)", "stamp_latency_ms", "positive"),
]


@dataclass
class ModuleStats:
    module: str
    runs: int
    mean_ms: float
    median_ms: float
    p95_ms: float
    rate_hz: float


def observed_seconds(stamps_ns: np.ndarray) -> float:
    """Span of the stamps plus one median interval (the time the N updates stand for)."""
    if len(stamps_ns) < 2:
        return float("nan")
    d = np.diff(stamps_ns.astype(np.int64))
    return float((stamps_ns[-1] - stamps_ns[0]) + np.median(d)) * 1e-9


def module_stats(table: Table, kind: str) -> list[ModuleStats]:
    modules = FRONTEND_MODULES if kind == "frontend" else BACKEND_MODULES
    seconds = observed_seconds(table["stamp_ns"])
    out = []
    for label, column, rule in modules:
        if column not in table.columns:  # latency columns: absent in older runs
            continue
        values = table[column]
        if rule == "all":
            mask = np.ones(len(values), dtype=bool)
        elif rule == "detected":
            mask = table["detected"] > 0.5
        else:
            mask = values > 0.0
        v = values[mask]
        runs = int(mask.sum())
        rate = runs / seconds if np.isfinite(seconds) and seconds > 0 else float("nan")
        if runs == 0:
            out.append(ModuleStats(label, 0, float("nan"), float("nan"), float("nan"), rate))
            continue
        out.append(ModuleStats(label, runs, float(np.mean(v)), float(np.median(v)),
                               float(np.percentile(v, 95)), rate))
    return out


def stats_for_files(paths: list[str | Path]) -> list[tuple[str, Path, list[ModuleStats]]]:
    """(kind, path, rows) per file; front end listed before back end as in Table 2."""
    result = []
    for p in paths:
        kind, table = read_timing(p)
        if len(table) == 0:
            raise ToolError(f"{p}: no timing rows after the header")
        result.append((kind, Path(p), module_stats(table, kind)))
    result.sort(key=lambda r: 0 if r[0] == "frontend" else 1)
    return result


def _fmt(x: float, digits: int = 2) -> str:
    return "-" if not np.isfinite(x) else f"{x:.{digits}f}"


def format_table(groups: list[tuple[str, Path, list[ModuleStats]]], markdown: bool = False) -> str:
    head = ["Module", "Mean [ms]", "Median [ms]", "p95 [ms]", "Rate [Hz]", "Runs"]
    rows = []
    for _, _, stats in groups:
        for s in stats:
            rows.append([s.module, _fmt(s.mean_ms), _fmt(s.median_ms), _fmt(s.p95_ms), _fmt(s.rate_hz, 1),
                         str(s.runs)])
    if markdown:
        lines = ["| " + " | ".join(head) + " |", "|" + "|".join(["---"] + ["---:"] * (len(head) - 1)) + "|"]
        lines += ["| " + " | ".join(r) + " |" for r in rows]
        return "\n".join(lines)
    widths = [max(len(r[i]) for r in rows + [head]) for i in range(len(head))]
    fmt_row = lambda r: "  ".join(c.ljust(widths[0]) if i == 0 else c.rjust(widths[i]) for i, c in enumerate(r))
    return "\n".join([fmt_row(head), "-" * (sum(widths) + 2 * (len(head) - 1))] + [fmt_row(r) for r in rows])


def run(args: argparse.Namespace) -> int:
    groups = stats_for_files(args.csv)
    for kind, path, _ in groups:
        print(f"{kind}: {path}")
    print(format_table(groups))
    if args.out:
        out = Path(args.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        if out.suffix == ".json":
            import json
            out.write_text(json.dumps({k: [s.__dict__ for s in st] for k, _, st in groups}, indent=2) + "\n")
        else:
            out.write_text(format_table(groups, markdown=True) + "\n")
        print(f"wrote {out}")
    return 0


def register(sub) -> None:
    p = sub.add_parser("timing", help="per-module timing table (paper Table 2) from timing_*.csv")
    p.add_argument("csv", nargs="+", help="timing_frontend.csv and/or timing_backend.csv")
    p.add_argument("--out", help="also write the table: Markdown, or JSON when the name ends in .json")
    p.set_defaults(func=run)
