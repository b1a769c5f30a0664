"""PNG plots of a `Comparison` (matplotlib, Agg): per sequence, box plots of ATE over runs and of RPE over
sub-trajectory lengths (one box per system, pooled over runs, as rpg and OpenVINS draw them); a summary plot of the
per-sequence mean ATE with its std over runs.
"""
from __future__ import annotations

import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .compare import Comparison  # noqa: E402
from .plots import _save  # noqa: E402  (tight layout, PNG, figure closed)

COLORS = plt.rcParams["axes.prop_cycle"].by_key()["color"]


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name)


def _boxes(ax, groups: list[list[np.ndarray]], labels: list[str], systems: list[str], ylabel: str) -> None:
    """groups[g][s] = values of system s in group g; boxes of one group side by side."""
    width = 0.8 / max(len(systems), 1)
    for s, system in enumerate(systems):
        pos = [g + (s - (len(systems) - 1) / 2) * width for g in range(len(groups))]
        data = [grp[s] if len(grp[s]) else np.full(1, np.nan) for grp in groups]
        bp = ax.boxplot(data, positions=pos, widths=0.9 * width, showfliers=False, patch_artist=True,
                        manage_ticks=False)
        for box in bp["boxes"]:
            box.set_facecolor(COLORS[s % len(COLORS)]), box.set_alpha(0.6)
        ax.plot([], [], "s", color=COLORS[s % len(COLORS)], label=system)
    ax.set_xticks(range(len(groups)), labels)
    ax.set_ylabel(ylabel), ax.grid(axis="y", alpha=0.3)


def sequence_plot(comp: Comparison, seq: str, out_dir: Path) -> Path:
    fig, axes = plt.subplots(1, 3, figsize=(14, 4), gridspec_kw={"width_ratios": [1, 1, 3]})
    runs = {s: comp.cell_runs(s, seq) for s in comp.systems}
    for ax, key, label in ((axes[0], "ate_trans_rmse_m", "ATE trans RMSE [m]"),
                           (axes[1], "ate_rot_rmse_deg", "ATE rot RMSE [deg]")):
        _boxes(ax, [[np.array([r.figures[key] for r in runs[s]]) for s in comp.systems]], ["runs"],
               comp.systems, label)
    lengths = sorted({length for rs in runs.values() for r in rs for length, _ in r.rpe_trans_values})
    groups = [[np.concatenate([v for r in runs[s] for length, v in r.rpe_trans_values if length == L] or
                              [np.empty(0)]) for s in comp.systems] for L in lengths]
    _boxes(axes[2], groups, [f"{L:g}" for L in lengths], comp.systems, "RPE translation [m]")
    axes[2].set_xlabel("sub-trajectory length [m]"), axes[2].legend(loc="upper left")
    fig.suptitle(f"{seq} (alignment {comp.align})")
    return _save(fig, out_dir / f"boxplot_{_safe(seq)}.png")


def summary_plot(comp: Comparison, out_dir: Path) -> Path:
    fig, axes = plt.subplots(2, 1, figsize=(max(6, 1.5 * len(comp.sequences) + 3), 7), sharex=True)
    width = 0.8 / max(len(comp.systems), 1)
    for ax, key, label in ((axes[0], "ate_trans_rmse_m", "ATE trans [m]"), (axes[1], "ate_rot_rmse_deg",
                                                                             "ATE rot [deg]")):
        for s, system in enumerate(comp.systems):
            stats = [comp.cell_stats(system, seq)[key] for seq in comp.sequences]
            x = np.arange(len(comp.sequences)) + (s - (len(comp.systems) - 1) / 2) * width
            ax.bar(x, [st["mean"] for st in stats], width * 0.9, yerr=[st["std"] for st in stats], capsize=3,
                   color=COLORS[s % len(COLORS)], label=system)
        ax.set_ylabel(f"{label}, mean and std over runs"), ax.grid(axis="y", alpha=0.3)
    axes[0].legend()
    axes[1].set_xticks(range(len(comp.sequences)), comp.sequences, rotation=20)
    fig.suptitle(f"ATE per sequence (alignment {comp.align})")
    return _save(fig, out_dir / "summary.png")


def write_plots(comp: Comparison, out_dir: Path) -> list[Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    return [sequence_plot(comp, seq, out_dir) for seq in comp.sequences] + [summary_plot(comp, out_dir)]

