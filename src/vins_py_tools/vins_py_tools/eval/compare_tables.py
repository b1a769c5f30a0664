"""Tables of a `Comparison`: CSV at full precision (repr of the float: reads back bit-exact) and Markdown.

Files: runs.csv (one row per run), rpe.csv (one row per run and sub-trajectory length), summary.csv (one row per
system and sequence, plus a row per system for the mean over sequences, sequence `mean`), comparison.md.
"""
from __future__ import annotations

import csv
import math
from pathlib import Path

from .compare import METRICS, STATS, Comparison

RPE_FIELDS = (("num_samples", None), ("trans_mean_m", ("trans_m", "mean")), ("trans_perc_mean", ("trans_perc", "mean")),
              ("rot_mean_deg", ("rot_deg", "mean")), ("rot_deg_per_m_mean", ("rot_deg_per_m", "mean")))


def _num(value) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return ""
    return repr(float(value)) if isinstance(value, float) else str(value)


def _write_csv(path: Path, header: list[str], rows: list[list]) -> Path:
    with path.open("w", newline="") as out:
        writer = csv.writer(out)
        writer.writerow(header)
        writer.writerows([[_num(v) if not isinstance(v, str) else v for v in row] for row in rows])
    return path


def write_csvs(comp: Comparison, out_dir: Path) -> list[Path]:
    keys = [key for key, _ in METRICS]
    runs = [[r.system, r.sequence, str(r.path), "ok" if r.failure is None else "failed", r.failure or ""]
            + [r.figures.get(k, float("nan")) for k in keys] for r in comp.runs]
    rpe = []
    for r in comp.runs:
        for e in r.rpe:
            values = [e[name] if sub is None else (e[sub[0]][sub[1]] if e["num_samples"] else None)
                      for name, sub in RPE_FIELDS]
            rpe.append([r.system, r.sequence, str(r.path), e["length_m"]] + values)
    summary = []
    for system in comp.systems:
        for seq in comp.sequences:
            stats = comp.cell_stats(system, seq)
            summary.append([system, seq, len(comp.cell_runs(system, seq)),
                            len(comp.cell_runs(system, seq, ok_only=False)) - len(comp.cell_runs(system, seq))]
                           + [stats[k][s] for k in keys for s in STATS])
        means = comp.system_mean(system)
        summary.append([system, "mean", "", ""] + [means[k] if s == "mean" else None for k in keys for s in STATS])
    return [_write_csv(out_dir / "runs.csv", ["system", "sequence", "file", "status", "reason"] + keys, runs),
            _write_csv(out_dir / "rpe.csv", ["system", "sequence", "file", "length_m"]
                       + [name for name, _ in RPE_FIELDS], rpe),
            _write_csv(out_dir / "summary.csv", ["system", "sequence", "runs", "failed_runs"]
                       + [f"{k}_{s}" for k in keys for s in STATS], summary)]


def _fmt(value: float) -> str:
    return "-" if not math.isfinite(value) else f"{value:.4f}"


def markdown(comp: Comparison, plots: list[Path] = ()) -> str:
    """Per system and sequence mean / std / median over runs, the mean over sequences, failed runs, plots."""
    head = ["sequence", "system", "runs"] + [f"{title} {s}" for _, title in METRICS for s in STATS]
    lines = [f"# Trajectory comparison (alignment {comp.align})", "",
             "ATE: RMSE over the associated poses of a run. RPE: rpg relative error, mean over the pairs, averaged "
             "over the sub-trajectory lengths. mean / std / median over the runs of each system and sequence.", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for seq in comp.sequences:
        for system in comp.systems:
            stats = comp.cell_stats(system, seq)
            total = len(comp.cell_runs(system, seq, ok_only=False))
            ok = len(comp.cell_runs(system, seq))
            cells = [seq, system, f"{ok}" if ok == total else f"{ok} of {total}"]
            lines.append("| " + " | ".join(cells + [_fmt(stats[k][s]) for k, _ in METRICS for s in STATS]) + " |")
    head = ["system"] + [title for _, title in METRICS]
    lines += ["", "## Mean over sequences", "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for system in comp.systems:
        means = comp.system_mean(system)
        lines.append("| " + " | ".join([system] + [_fmt(means[k]) for k, _ in METRICS]) + " |")
    failed = [r for r in comp.runs if r.failure is not None]
    if failed:
        lines += ["", "## Runs not evaluated", "", "| system | sequence | file | reason |", "|---|---|---|---|"]
        lines += [f"| {r.system} | {r.sequence} | {r.path} | {r.failure} |" for r in failed]
    if plots:
        lines += ["", "## Plots", ""] + [f"![{p.stem}]({p.parent.name}/{p.name})" for p in plots]
    return "\n".join(lines) + "\n"
