"""Several seeds per sequence for `vins-tools bench accuracy`: mean and spread per sequence and over the suite.

Spread per sequence is the standard deviation over its seeds (and the min-max range); the suite's spread is the
standard deviation, over seeds, of the suite mean computed within one seed, so it says how much the headline
figure moves with the noise and scene draws alone.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .accuracy import Row, render_table


@dataclass
class SeqStats:
    name: str
    kind: str
    runs: dict = field(default_factory=dict)     # seed -> Row

    def values(self, attr: str) -> np.ndarray:
        v = np.array([getattr(r, attr) for r in self.runs.values()], float)
        return v[np.isfinite(v)]

    def ok(self) -> int:
        return sum(r.status == "ok" for r in self.runs.values())


def group(rows: list[tuple[int, Row]]) -> list[SeqStats]:
    out: dict[str, SeqStats] = {}
    for seed, row in rows:
        out.setdefault(row.name, SeqStats(row.name, row.kind)).runs[seed] = row
    return list(out.values())


def _mean(v: np.ndarray) -> float:
    return float(v.mean()) if v.size else math.nan


def _std(v: np.ndarray) -> float:
    return float(v.std(ddof=1)) if v.size > 1 else math.nan


def stats_row(s: SeqStats) -> dict:
    ate = s.values("ate_posyaw_m")
    return {"sequence": s.name, "kind": s.kind, "ok": f"{s.ok()}/{len(s.runs)}",
            "ate_posyaw_mean_m": _mean(ate), "ate_posyaw_std_m": _std(ate),
            "ate_posyaw_min_m": float(ate.min()) if ate.size else math.nan,
            "ate_posyaw_max_m": float(ate.max()) if ate.size else math.nan,
            "ate_se3_mean_m": _mean(s.values("ate_se3_m")), "rpe_trans_perc": _mean(s.values("rpe_trans_perc")),
            "init_s": _mean(s.values("init_s")),
            "resets": sum(r.resets or 0 for r in s.runs.values()),
            "statuses": sorted({r.status for r in s.runs.values() if r.status != "ok"})}


def suite_row(name: str, stats: list[SeqStats]) -> dict:
    """Mean over sequences of the per-sequence means; spread over seeds of the within-seed suite mean."""
    seeds = sorted({k for s in stats for k in s.runs})
    per_seed = []
    for k in seeds:
        v = np.array([s.runs[k].ate_posyaw_m for s in stats if k in s.runs], float)
        if v.size and np.all(np.isfinite(v)):
            per_seed.append(float(v.mean()))
    means = np.array([stats_row(s)["ate_posyaw_mean_m"] for s in stats], float)
    means = means[np.isfinite(means)]
    per = np.array(per_seed)
    ok = sum(s.ok() for s in stats)
    runs = sum(len(s.runs) for s in stats)
    return {"sequence": name, "kind": "mean", "ok": f"{ok}/{runs}", "ate_posyaw_mean_m": _mean(means),
            "ate_posyaw_std_m": _std(per), "ate_posyaw_min_m": float(per.min()) if per.size else math.nan,
            "ate_posyaw_max_m": float(per.max()) if per.size else math.nan,
            "ate_se3_mean_m": _mean(np.array([stats_row(s)["ate_se3_mean_m"] for s in stats], float)
                                    [np.isfinite([stats_row(s)["ate_se3_mean_m"] for s in stats])]),
            "rpe_trans_perc": math.nan, "init_s": math.nan, "resets": sum(stats_row(s)["resets"] for s in stats),
            "statuses": [f"suite mean per seed over {len(per)} seeds with every sequence ok"]}


COLUMNS = [("sequence", "sequence", "{}"), ("runs ok", "ok", "{}"),
           ("ATE posyaw mean [m]", "ate_posyaw_mean_m", "{:.3f}"), ("spread (std) [m]", "ate_posyaw_std_m", "{:.3f}"),
           ("min [m]", "ate_posyaw_min_m", "{:.3f}"), ("max [m]", "ate_posyaw_max_m", "{:.3f}"),
           ("ATE se3 mean [m]", "ate_se3_mean_m", "{:.3f}"), ("RPE [%]", "rpe_trans_perc", "{:.2f}"),
           ("init [s]", "init_s", "{:.2f}"), ("resets", "resets", "{}"), ("failures", "statuses", "{}")]


def _cell(d: dict, key: str, fmt: str) -> str:
    v = d[key]
    if isinstance(v, list):
        return "; ".join(v) if v else "-"
    if isinstance(v, float) and not math.isfinite(v):
        return "-"
    return fmt.format(v)


def table(rows: list[tuple[int, Row]]) -> list[dict]:
    stats = group(rows)
    out = [stats_row(s) for s in stats]
    euroc = [s for s in stats if s.kind in ("euroc", "real_imu")]
    for name, sel in (("mean EuRoC trajectories", euroc), ("mean all", stats)):
        if sel:
            out.append(suite_row(name, sel))
    return out


def format_table(rows: list[tuple[int, Row]], markdown: bool = False) -> str:
    head = [c[0] for c in COLUMNS]
    body = [[_cell(d, k, f) for _, k, f in COLUMNS] for d in table(rows)]
    return render_table(head, body, markdown)
