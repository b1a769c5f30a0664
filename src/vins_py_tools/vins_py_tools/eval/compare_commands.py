"""`vins-tools compare`: several systems' trajectories per sequence side by side (ATE/RPE tables, box plots).

Every run is evaluated by `evaluate()`, so each figure equals what `vins-tools eval GT RUN` prints with the same
options. Layouts: eval/compare_inputs.py.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from .commands import add_evaluation_options, evaluation_options
from .compare import compare
from .compare_inputs import ground_truths, system_runs
from .compare_tables import markdown, write_csvs


def register(sub) -> None:
    p = sub.add_parser("compare", help="ATE/RPE tables and box plots of several systems over several sequences")
    p.add_argument("--gt", action="append", required=True, metavar="SEQ=FILE",
                   help="ground truth of a sequence (repeat); FILE alone names the sequence by its stem, a FOLDER "
                        "gives one sequence per file (OpenVINS' truth/<seq>.txt)")
    p.add_argument("--system", action="append", default=[], metavar="NAME=PATH",
                   help="a system's runs (repeat): folder PATH/<seq>/*.tum (or .txt/.csv), or for one sequence "
                        "trajectory files / a folder of them")
    p.add_argument("--systems-dir", action="append", default=[], type=Path, metavar="FOLDER",
                   help="OpenVINS layout: every sub-folder FOLDER/<system>/<seq>/run*.txt is a system")
    p.add_argument("--out", type=Path, required=True, help="folder for comparison.md, the CSVs and plots/")
    add_evaluation_options(p)
    p.add_argument("--plots", action="store_true", help="write box plots per sequence and a summary plot")
    p.set_defaults(func=run)


def compare_to_folder(gt: dict, runs: dict, out: Path, plots: bool = False, log=print, **options) -> tuple:
    """compare() plus its files in `out`; returns (Comparison, written paths)."""
    comp = compare(gt, runs, log=log, **options)
    out.mkdir(parents=True, exist_ok=True)
    written = write_csvs(comp, out)
    pngs = []
    if plots:
        from .compare_plots import write_plots  # matplotlib only when asked

        pngs = write_plots(comp, out / "plots")
    md = out / "comparison.md"
    md.write_text(markdown(comp, pngs))
    return comp, [md] + written + pngs


def run(args: argparse.Namespace) -> int:
    gt = ground_truths(args.gt)
    runs = system_runs(args.system, args.systems_dir, sorted(gt))
    _, written = compare_to_folder(gt, runs, args.out, plots=args.plots, **evaluation_options(args))
    print(written[0].read_text())
    print(f"wrote {', '.join(str(p) for p in written)}")
    return 0
