"""`vins-tools compare`: three stand-in systems with known errors on two synthetic sequences.

A: truth with a 5 cm height step at mid-run (+5 cm first half, -5 cm second half: zero mean, no x/y change), then
   moved by a known yaw and translation; posyaw removes the move exactly, so every pose is off by 5 cm: ATE 0.05 m.
B: truth + Gaussian position noise, sigma 2 cm, one seed per run: ATE ~ sigma sqrt(3) (Maxwell RMS).
C: truth scaled by 1 + eps about its first position (eps 1, 2, 3 % for the runs): under posyaw the residual is
   -eps (p - centroid), so ATE = eps * RMS distance from the centroid; sim3 removes it entirely.
Every figure in the CSVs must equal `evaluate()` on the same file exactly.
"""
from __future__ import annotations

import csv
import math

import matplotlib.pyplot as plt
import numpy as np
import pytest
from scipy.spatial.transform import Rotation as Rot

from vins_py_tools.cli import main
from vins_py_tools.errors import ToolError
from vins_py_tools.eval.align import rot_z
from vins_py_tools.eval.compare_commands import compare_to_folder
from vins_py_tools.eval.compare_inputs import ground_truths, system_runs
from vins_py_tools.eval.metrics import evaluate
from vins_py_tools.eval.trajectory import write_tum

SIGMA = 0.02
EPS = (0.01, 0.02, 0.03)
A_MOVES = ((30.0, (1.0, -2.0, 0.5)), (-75.0, (-0.3, 0.4, 0.0)))


def _truth(seq: str):
    if seq == "loop":   # 60 s at 20 Hz, figure-eight with height changes, yawing
        t = np.arange(1200) * 0.05
        p = np.c_[2.0 * np.cos(0.2 * t), 1.5 * np.sin(0.4 * t), 1.0 + 0.3 * np.sin(0.3 * t)]
        euler = np.c_[0.3 * t, 0.05 * np.sin(0.5 * t), 0.04 * np.cos(0.7 * t)]
    else:               # 40 s, another time base, outward climbing path
        t = 100.0 + np.arange(800) * 0.05
        s = t - 100.0
        p = np.c_[0.5 * s, 0.3 * np.sin(0.5 * s), 0.01 * s ** 2]
        euler = np.c_[0.1 * s, 0.02 * np.sin(s), np.zeros_like(s)]
    return t, p, Rot.from_euler("zyx", euler).as_quat()


@pytest.fixture(scope="module")
def layout(tmp_path_factory):
    """truth/<seq>.txt (OpenVINS), sysA/<seq>/*.tum, sysB/<seq>/*.tum, algorithms/C/<seq>/run*.txt (OpenVINS)."""
    root = tmp_path_factory.mktemp("compare")
    for seq in ("loop", "line"):
        t, p, q = _truth(seq)
        write_tum(root / "truth" / f"{seq}.txt", t, p, q)
        step = np.where(np.arange(len(t)) < len(t) // 2, 0.05, -0.05)
        for k, (yaw, shift) in enumerate(A_MOVES):
            R = rot_z(np.radians(yaw))
            write_tum(root / "sysA" / seq / f"run{k}.tum", t, (p + np.c_[0 * t, 0 * t, step]) @ R.T + shift,
                      (Rot.from_matrix(R) * Rot.from_quat(q)).as_quat())
        for seed in (1, 2, 3):
            noise = np.random.default_rng(seed).normal(0.0, SIGMA, p.shape)
            write_tum(root / "sysB" / seq / f"seed{seed}.tum", t, p + noise, q)
        for k, eps in enumerate(EPS):
            write_tum(root / "algorithms" / "C" / seq / f"run{k}.txt", t, p[0] + (1 + eps) * (p - p[0]), q)
    t, p, q = _truth("line")
    write_tum(root / "sysB" / "line" / "seed9_late.tum", t + 1000.0, p, q)  # no time overlap: reported
    return root


def _read_csv(path):
    with path.open() as f:
        return list(csv.DictReader(f))


def _num(text):
    return float(text) if text else math.nan


@pytest.fixture(scope="module")
def posyaw(layout):
    gt = ground_truths([str(layout / "truth")])
    runs = system_runs([f"A={layout / 'sysA'}", f"B={layout / 'sysB'}"], [layout / "algorithms"], sorted(gt))
    out = layout / "out_posyaw"
    comp, written = compare_to_folder(gt, runs, out, plots=True, align="posyaw")
    return gt, comp, out, written


def _expected_run(gt_file, run_file, align):
    """The figures straight from evaluate(): ATE RMSEs, RPE averaged over the lengths with samples."""
    r = evaluate(gt_file, run_file, align=align)
    rpe = [e for e in r["rpe"] if e["num_samples"] > 0]
    return {"ate_trans_rmse_m": r["ate_trans_rmse_m"], "ate_rot_rmse_deg": r["ate_rot_rmse_deg"],
            "rpe_trans_perc": sum(e["trans_perc"]["mean"] for e in rpe) / len(rpe),
            "rpe_rot_deg_per_m": sum(e["rot_deg_per_m"]["mean"] for e in rpe) / len(rpe)}


def _check_exact(out, gt, align):
    """Every run row and every summary cell equals evaluate() (and numpy over runs) to 1e-12; returns the runs."""
    per_cell = {}
    for row in _read_csv(out / "runs.csv"):
        if row["status"] != "ok":
            continue
        expected = _expected_run(gt[row["sequence"]], row["file"], align)
        for key, value in expected.items():
            assert abs(float(row[key]) - value) <= 1e-12, (row["file"], key)
        per_cell.setdefault((row["system"], row["sequence"]), []).append(expected)
    for row in _read_csv(out / "summary.csv"):
        if row["sequence"] == "mean":
            continue
        runs = per_cell[(row["system"], row["sequence"])]
        assert int(row["runs"]) == len(runs)
        for key in runs[0]:
            v = np.array([r[key] for r in runs])
            for stat, ref in (("mean", np.mean(v)), ("std", np.std(v)), ("median", np.median(v))):
                assert abs(float(row[f"{key}_{stat}"]) - ref) <= 1e-12, (row["system"], key, stat)
    return per_cell


def test_figures_equal_evaluate_and_known_errors_recovered(posyaw):
    gt, comp, out, _ = posyaw
    cells = _check_exact(out, gt, "posyaw")
    assert sorted(cells) == [(s, q) for s in "ABC" for q in ("line", "loop")]
    for seq in ("line", "loop"):
        a = [r["ate_trans_rmse_m"] for r in cells[("A", seq)]]
        b = [r["ate_trans_rmse_m"] for r in cells[("B", seq)]]
        c = [r["ate_trans_rmse_m"] for r in cells[("C", seq)]]
        _, p, _ = _truth(seq)
        rms_radius = np.sqrt(np.mean(np.sum((p - p.mean(axis=0)) ** 2, axis=1)))
        print(f"{seq}: A ATE {a} (expect 0.05), B ATE {b} (expect {SIGMA * np.sqrt(3):.5f}), "
              f"C ATE {c} (expect {[e * rms_radius for e in EPS]})")
        assert a == pytest.approx([0.05, 0.05], abs=1e-8)                 # the step, exactly
        assert max(r["ate_rot_rmse_deg"] for r in cells[("A", seq)]) < 1e-5
        assert b == pytest.approx([SIGMA * np.sqrt(3.0)] * 3, rel=0.03)
        assert c == pytest.approx([e * rms_radius for e in EPS], rel=1e-6)
        stats = comp.cell_stats("C", seq)["ate_trans_rmse_m"]
        assert stats["std"] == pytest.approx(rms_radius * np.std(EPS), rel=1e-6)
        assert stats["median"] == pytest.approx(0.02 * rms_radius, rel=1e-6)
        # C's relative error is eps times the chord of each pair: proportional to eps, at most eps * 1.2 L
        # (rpg's 20 % end slack); on the straight-ish climb the chord is nearly the length
        per_eps = [run["rpe_trans_perc"] / eps for run, eps in zip(cells[("C", seq)], EPS)]
        print(f"{seq}: C RPE trans [%] / eps = {per_eps}")
        assert per_eps == pytest.approx([per_eps[0]] * 3, rel=1e-6) and per_eps[0] <= 120.0 + 1e-6
        if seq == "line":
            assert per_eps[0] > 95.0


def test_run_without_overlap_is_reported_not_fatal(posyaw):
    gt, comp, out, _ = posyaw
    failed = [r for r in _read_csv(out / "runs.csv") if r["status"] != "ok"]
    assert [(r["system"], r["sequence"]) for r in failed] == [("B", "line")]
    assert "seed9_late.tum" in failed[0]["file"] and "no time overlap" in failed[0]["reason"]
    row = next(r for r in _read_csv(out / "summary.csv") if r["system"] == "B" and r["sequence"] == "line")
    assert (row["runs"], row["failed_runs"]) == ("3", "1")
    md = (out / "comparison.md").read_text()
    assert "## Runs not evaluated" in md and "seed9_late.tum" in md and "| line | B | 3 of 4 |" in md


def test_markdown_csv_and_plots_parse(posyaw):
    _, comp, out, written = posyaw
    summary = {(r["system"], r["sequence"]): r for r in _read_csv(out / "summary.csv")}
    rows = [line for line in (out / "comparison.md").read_text().splitlines() if line.startswith("| ")]
    table = [[c.strip() for c in line.strip("|").split("|")] for line in rows]
    head = table[0]
    assert head[:4] == ["sequence", "system", "runs", "ATE trans [m] mean"] and len(head) == 15
    body = [r for r in table[1:] if len(r) == len(head) and r[0] in ("line", "loop")]
    assert len(body) == 6
    for cells in body:
        ref = summary[(cells[1], cells[0])]
        for name, value in zip(head[3:], cells[3:]):
            key = {"ATE trans [m]": "ate_trans_rmse_m", "ATE rot [deg]": "ate_rot_rmse_deg",
                   "RPE trans [%]": "rpe_trans_perc", "RPE rot [deg/m]": "rpe_rot_deg_per_m"}[name.rsplit(" ", 1)[0]]
            assert float(value) == pytest.approx(_num(ref[f"{key}_{name.rsplit(' ', 1)[1]}"]), abs=5.1e-5)
    # the mean over sequences: mean of the two per-sequence means
    for system in "ABC":
        means = [_num(summary[(system, q)]["ate_trans_rmse_m_mean"]) for q in ("line", "loop")]
        assert _num(summary[(system, "mean")]["ate_trans_rmse_m_mean"]) == pytest.approx(np.mean(means), abs=1e-15)
    rpe = _read_csv(out / "rpe.csv")
    assert len(rpe) == 5 * 16 and all(int(r["num_samples"]) > 0 for r in rpe)
    pngs = [p for p in written if p.suffix == ".png"]
    assert sorted(p.name for p in pngs) == ["boxplot_line.png", "boxplot_loop.png", "summary.png"]
    for png in pngs:
        image = plt.imread(png)
        print(png.name, image.shape)
        assert image.shape[0] > 300 and image.shape[1] > 500 and image.std() > 0.05


def test_cli_sim3_one_sequence_and_malformed_file(layout, capsys):
    out = layout / "out_sim3"
    args = ["compare", "--gt", f"loop={layout / 'truth' / 'loop.txt'}", "--gt", str(layout / "truth" / "line.txt"),
            "--system", f"B={layout / 'sysB'}", "--systems-dir", str(layout / "algorithms"),
            "--align", "sim3", "--out", str(out)]
    assert main(args) == 0
    assert "# Trajectory comparison (alignment sim3)" in capsys.readouterr().out
    gt = {"loop": layout / "truth" / "loop.txt", "line": layout / "truth" / "line.txt"}
    cells = _check_exact(out, gt, "sim3")
    c = [r["ate_trans_rmse_m"] for q in ("line", "loop") for r in cells[("C", q)]]
    rpe = [r["rpe_trans_perc"] for q in ("line", "loop") for r in cells[("C", q)]]
    print(f"sim3: C ATE max {max(c):.2e} m, RPE max {max(rpe):.2e} %")
    assert max(c) < 1e-6 and max(rpe) < 1e-5          # sim3 takes the scale out, of RPE too

    # one sequence: bare files, the option repeated
    one = layout / "out_one"
    runs = [str(p) for p in sorted((layout / "sysA" / "loop").glob("*.tum"))]
    assert main(["compare", "--gt", f"loop={gt['loop']}", "--system", f"A={runs[0]}", "--system", f"A={runs[1]}",
                 "--out", str(one)]) == 0
    rows = _read_csv(one / "runs.csv")
    assert [r["file"] for r in rows] == runs and all(float(r["ate_trans_rmse_m"]) == pytest.approx(0.05, abs=1e-8)
                                                     for r in rows)

    # a malformed run: the error names the file and the line, no tables
    bad = layout / "bad" / "loop"
    bad.mkdir(parents=True)
    lines = (layout / "sysA" / "loop" / "run0.tum").read_text().splitlines()
    lines[5] = "12.5 0.1 oops 0.3 0 0 0 1"
    (bad / "run0.tum").write_text("\n".join(lines) + "\n")
    capsys.readouterr()
    assert main(["compare", "--gt", str(gt["loop"]), "--system", f"X={layout / 'bad'}", "--out",
                 str(layout / "out_bad")]) == 2
    err = capsys.readouterr().err
    print(err)
    assert f"{bad / 'run0.tum'}:6: not a number" in err
    with pytest.raises(ToolError, match=r"run0.tum:6: not a number"):
        compare_to_folder({"loop": gt["loop"]}, {"X": {"loop": [bad / "run0.tum"]}}, layout / "out_bad2")
    with pytest.raises(ToolError, match=r"--system Y=.*nowhere: no such file or folder"):
        system_runs([f"Y={layout / 'nowhere'}"], [], ["loop"])
    notes = []
    assert sorted(system_runs([f"B={layout / 'sysB'}"], [], ["loop"], log=notes.append)["B"]) == ["loop"]
    assert notes == [f"compare: B: no --gt for line in {layout / 'sysB'}; left out"]
