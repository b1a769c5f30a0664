"""PNG plots of one evaluation: top view, ATE over time, RPE box plots (matplotlib, no display)."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def write_plots(result: dict, out_dir: Path) -> list[Path]:
    arrays = result["_arrays"]
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []

    fig, ax = plt.subplots(figsize=(6, 6))
    ax.plot(arrays["p_gt"][:, 0], arrays["p_gt"][:, 1], "k-", lw=1, label="ground truth")
    ax.plot(arrays["p_est_aligned"][:, 0], arrays["p_est_aligned"][:, 1], "b-", lw=1,
            label=f"estimate ({result['align']} aligned)")
    ax.set_xlabel("x [m]"), ax.set_ylabel("y [m]"), ax.set_aspect("equal", adjustable="datalim")
    ax.set_title("top view"), ax.legend()
    written.append(_save(fig, out_dir / "trajectory_top.png"))

    fig, ax = plt.subplots(figsize=(8, 4))
    t = arrays["t"] - arrays["t"][0]
    ax.plot(t, arrays["trans_err"], "r-", lw=1)
    ax.set_xlabel("time [s]"), ax.set_ylabel("translation error [m]")
    ax.set_title(f"ATE, RMSE {result['ate_trans_rmse_m']:.4f} m")
    written.append(_save(fig, out_dir / "ate_over_time.png"))

    boxes = [(length, values) for length, values in arrays["rpe_trans"] if len(values)]
    fig, ax = plt.subplots(figsize=(8, 4))
    if boxes:
        ax.boxplot([v for _, v in boxes], showfliers=False)
        ax.set_xticks(range(1, len(boxes) + 1), [f"{length:g}" for length, _ in boxes])
    ax.set_xlabel("sub-trajectory length [m]"), ax.set_ylabel("relative translation error [m]")
    ax.set_title("RPE")
    written.append(_save(fig, out_dir / "rpe_boxplot.png"))
    return written


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
