"""Several systems side by side: every run goes through `evaluate()` (the figures of `vins-tools eval`), then
mean / std / median over the runs of each system and sequence, as OpenVINS' error_comparison and
rpg_trajectory_evaluation's multi-algorithm analysis tabulate them.

Per run: ATE trans [m] and ATE rot [deg] are the RMSE over the associated poses; RPE trans [%] and RPE rot [deg/m]
are rpg's relative errors (mean over the pairs) averaged over the sub-trajectory lengths that have samples. The std
over runs is the population std (numpy's, as eval/relative.py uses). A run without time overlap with its ground
truth is kept as a failed run (its reason in the tables) and left out of the statistics.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from .metrics import DEFAULT_MAX_DIFF_S, DEFAULT_RPE_FRACTIONS, NoOverlapError, evaluate

# (key of a run's figures, table heading)
METRICS = (("ate_trans_rmse_m", "ATE trans [m]"), ("ate_rot_rmse_deg", "ATE rot [deg]"),
           ("rpe_trans_perc", "RPE trans [%]"), ("rpe_rot_deg_per_m", "RPE rot [deg/m]"))
STATS = ("mean", "std", "median")


@dataclass
class RunResult:
    system: str
    sequence: str
    path: Path
    figures: dict = field(default_factory=dict)   # METRICS keys -> value (NaN when undefined)
    rpe: list = field(default_factory=list)       # evaluate()'s per-length RPE entries
    rpe_trans_values: list = field(default_factory=list)  # (length_m, per-pair translation errors) for box plots
    failure: str | None = None                     # reason when the run could not be evaluated


@dataclass
class Comparison:
    align: str
    sequences: list[str]
    systems: list[str]
    runs: list[RunResult]

    def cell_runs(self, system: str, sequence: str, ok_only: bool = True) -> list[RunResult]:
        return [r for r in self.runs if r.system == system and r.sequence == sequence
                and (r.failure is None or not ok_only)]

    def cell_stats(self, system: str, sequence: str) -> dict:
        """{metric: {mean, std, median}} over the evaluated runs of one system on one sequence (NaN if none)."""
        runs = self.cell_runs(system, sequence)
        return {key: summarize([r.figures[key] for r in runs]) for key, _ in METRICS}

    def system_mean(self, system: str) -> dict:
        """{metric: mean over the sequences of the per-sequence means} (sequences with evaluated runs only)."""
        means = {key: [] for key, _ in METRICS}
        for seq in self.sequences:
            for key, stats in self.cell_stats(system, seq).items():
                if np.isfinite(stats["mean"]):
                    means[key].append(stats["mean"])
        return {key: float(np.mean(v)) if v else float("nan") for key, v in means.items()}


def summarize(values: Sequence[float]) -> dict:
    v = np.asarray([x for x in values if np.isfinite(x)], float)
    if v.size == 0:
        return {s: float("nan") for s in STATS}
    return {"mean": float(np.mean(v)), "std": float(np.std(v)), "median": float(np.median(v))}


def run_figures(result: dict) -> dict:
    """The table figures of one evaluate() result."""
    rpe = [e for e in result["rpe"] if e["num_samples"] > 0]
    return {"ate_trans_rmse_m": result["ate_trans_rmse_m"], "ate_rot_rmse_deg": result["ate_rot_rmse_deg"],
            "rpe_trans_perc": float(np.mean([e["trans_perc"]["mean"] for e in rpe])) if rpe else float("nan"),
            "rpe_rot_deg_per_m": float(np.mean([e["rot_deg_per_m"]["mean"] for e in rpe])) if rpe else float("nan")}


def compare(gt: Mapping[str, Path], runs: Mapping[str, Mapping[str, Sequence[Path]]], align: str = "posyaw",
            max_diff: float = DEFAULT_MAX_DIFF_S, offset_s: float = 0.0,
            rpe_fractions: Sequence[float] = DEFAULT_RPE_FRACTIONS, rpe_lengths_m: Sequence[float] = (),
            log=print) -> Comparison:
    """Evaluate every run of every system (`runs[system][sequence]` = files) against `gt[sequence]`.

    A malformed file raises the loader's ToolError (file and line named); a run without time overlap is recorded.
    """
    sequences = sorted(gt)
    results = []
    for system in runs:
        for seq in sequences:
            for path in runs[system].get(seq, []):
                run = RunResult(system, seq, Path(path))
                try:
                    res = evaluate(gt[seq], path, align=align, max_diff=max_diff, offset_s=offset_s,
                                   rpe_fractions=rpe_fractions, rpe_lengths_m=rpe_lengths_m, keep_arrays=True)
                except NoOverlapError as exc:
                    run.failure = str(exc)
                    log(f"compare: {system} / {seq}: run not evaluated: {exc}")
                else:
                    run.figures, run.rpe = run_figures(res), res["rpe"]
                    run.rpe_trans_values = res["_arrays"]["rpe_trans"]
                results.append(run)
    return Comparison(align, sequences, list(runs), results)
