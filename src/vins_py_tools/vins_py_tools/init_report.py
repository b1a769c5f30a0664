"""`vins-tools init-report LOG [--out DIR]`: why the initializer waited or failed, attempt by attempt.

Reads init_log.jsonl (one object per attempt: stamp_ns, t_since_first_s, result waiting|failed|success, reason,
num_features, parallax_px, pnp_inliers, gravity_error, residual; docs/architecture.md) and writes init_report.md
with a reason table, the attempt list and init_report.png (features, parallax, PnP inliers, gravity error against
time since the first frame, coloured by result).
"""
from __future__ import annotations

import argparse
import re
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import ToolError
from .run_io import number_or_nan, read_jsonl

RESULTS = ("waiting", "failed", "success")
REQUIRED = ("stamp_ns", "t_since_first_s", "result", "reason")
PLOTTED = [("num_features", "features"), ("parallax_px", "parallax [px]"), ("pnp_inliers", "PnP inliers"),
           ("gravity_error", "gravity error"), ("residual", "residual")]
COLOURS = {"waiting": "tab:orange", "failed": "tab:red", "success": "tab:green"}


@dataclass
class InitLog:
    path: Path
    attempts: list[dict]

    @property
    def t(self) -> np.ndarray:
        return np.array([number_or_nan(a["t_since_first_s"]) for a in self.attempts])

    def column(self, key: str) -> np.ndarray:
        return np.array([number_or_nan(a.get(key)) for a in self.attempts])

    def results(self) -> list[str]:
        return [a["result"] for a in self.attempts]

    def successes(self) -> list[dict]:
        return [a for a in self.attempts if a["result"] == "success"]

    def time_to_init(self) -> float | None:
        """t_since_first_s of the first success, None if it never initialized."""
        s = self.successes()
        return float(s[0]["t_since_first_s"]) if s else None

    def reason_counts(self) -> list[tuple[str, str, int, float]]:
        """(result, reason pattern, count, t of the first), most frequent first. Numbers in a reason become '#'
        so that "window filling (3/11 frames)" and "(4/11 frames)" count as one reason."""
        c: Counter = Counter()
        first: dict[tuple[str, str], float] = {}
        for a in self.attempts:
            key = (a["result"], reason_pattern(str(a.get("reason") or "")))
            c[key] += 1
            first.setdefault(key, float(a["t_since_first_s"]))
        return sorted(((r, why, n, first[(r, why)]) for (r, why), n in c.items()),
                      key=lambda x: (-x[2], x[0], x[1]))


def reason_pattern(reason: str) -> str:
    """Numbers (not exponents like m/s^2) replaced by '#'."""
    return re.sub(r"(?<![\^\w.])[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?", "#", reason)


def load(path: str | Path) -> InitLog:
    path = Path(path)
    attempts = read_jsonl(path, REQUIRED)
    for a in attempts:
        if a["result"] not in RESULTS:
            raise ToolError(f"{path}:{a['_line']}: field 'result' is {a['result']!r}, expected one of "
                            f"{', '.join(RESULTS)}")
        if not np.isfinite(number_or_nan(a["t_since_first_s"])):
            raise ToolError(f"{path}:{a['_line']}: field 't_since_first_s' is not a number")
    return InitLog(path, attempts)


def _cell(v) -> str:
    x = number_or_nan(v)
    if not np.isfinite(x):
        return "-"
    return str(int(x)) if float(x).is_integer() and abs(x) < 1e9 else f"{x:.4g}"


def plot(log: InitLog, png: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = log.t
    res = np.array(log.results())
    fig, axes = plt.subplots(len(PLOTTED), 1, figsize=(8, 2.0 * len(PLOTTED)), sharex=True)
    for ax, (key, label) in zip(axes, PLOTTED):
        y = log.column(key)
        for r in RESULTS:
            m = (res == r) & np.isfinite(y)
            if m.any():
                ax.plot(t[m], y[m], "o", ms=3, color=COLOURS[r], label=r)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        t_init = log.time_to_init()
        if t_init is not None:
            ax.axvline(t_init, color="tab:green", lw=0.8, ls="--")
    handles = [h for ax in axes for h in ax.get_legend_handles_labels()[0]]
    labels = [l for ax in axes for l in ax.get_legend_handles_labels()[1]]
    by_label = dict(zip(labels, handles))  # one entry per result, from whichever panel has it
    if by_label:
        axes[0].legend(by_label.values(), by_label.keys(), loc="best", fontsize=8)
    axes[-1].set_xlabel("time since first frame [s]")
    axes[0].set_title("initialization attempts")
    fig.tight_layout()
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=90)
    plt.close(fig)


def markdown(log: InitLog, png_name: str | None, max_rows: int = 60) -> str:
    counts = Counter(log.results())
    t_init = log.time_to_init()
    lines = [f"# Initialization report", "", f"Log: `{log.path}`", ""]
    if t_init is None:
        lines.append(f"**Not initialized**: {len(log.attempts)} attempts, none succeeded.")
    else:
        lines.append(f"**Initialized {t_init:.2f} s after the first frame** (attempt "
                     f"{[a['result'] for a in log.attempts].index('success') + 1} of {len(log.attempts)}).")
        if len(log.successes()) > 1:
            times = ", ".join(f"{float(a['t_since_first_s']):.2f}" for a in log.successes())
            lines.append(f"Re-initialized after resets: {len(log.successes())} successes at t = {times} s.")
    lines += ["", "Attempts: " + ", ".join(f"{counts.get(r, 0)} {r}" for r in RESULTS), "",
              "## Why attempts waited or failed", "", "| result | reason (numbers as #) | attempts | first at t [s] |",
              "|---|---|---:|---:|"]
    for r, why, n, t0 in log.reason_counts():
        lines.append(f"| {r} | {why or '-'} | {n} | {t0:.2f} |")
    if png_name:
        lines += ["", f"![attempts]({png_name})"]
    lines += ["", "## Attempts", ""]
    head = ["t [s]", "result", "reason"] + [label for _, label in PLOTTED]
    lines += ["| " + " | ".join(head) + " |", "|" + "|".join(["---"] * len(head)) + "|"]
    shown = log.attempts if len(log.attempts) <= max_rows else log.attempts[: max_rows // 2] + log.attempts[-max_rows // 2:]
    for k, a in enumerate(shown):
        if len(log.attempts) > max_rows and k == max_rows // 2:
            lines.append(f"| ... | {len(log.attempts) - max_rows} more | | | | | | |")
        lines.append("| " + " | ".join([f"{float(a['t_since_first_s']):.2f}", a["result"], str(a.get("reason") or "-")]
                                       + [_cell(a.get(key)) for key, _ in PLOTTED]) + " |")
    return "\n".join(lines) + "\n"


def write_report(log_path: str | Path, out_dir: str | Path) -> tuple[InitLog, Path]:
    log = load(log_path)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    png = out / "init_report.png"
    if log.attempts:
        plot(log, png)
    md = out / "init_report.md"
    md.write_text(markdown(log, png.name if log.attempts else None))
    return log, md


def run(args: argparse.Namespace) -> int:
    out = Path(args.out) if args.out else Path(args.log).resolve().parent / "init_report"
    log, md = write_report(args.log, out)
    t_init = log.time_to_init()
    print(f"{len(log.attempts)} attempts; " + ("not initialized" if t_init is None
                                               else f"initialized at {t_init:.2f} s after the first frame"))
    for r, why, n, t0 in log.reason_counts()[:8]:
        print(f"  {n:5d}  {r:8s} {why}  (first at {t0:.2f} s)")
    print(f"wrote {md}")
    return 0


def register(sub) -> None:
    p = sub.add_parser("init-report", help="readable report with plots from init_log.jsonl")
    p.add_argument("log", help="init_log.jsonl of a run")
    p.add_argument("--out", help="output folder (default: init_report/ beside the log)")
    p.set_defaults(func=run)
