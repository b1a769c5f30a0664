"""vins-tools timing: the Table 2 numbers equal numpy's on known inputs, rates come from the stamps, bad CSV rows
are refused naming the file and line."""
from __future__ import annotations

import numpy as np
import pytest

from vins_py_tools import cli, timing
from vins_py_tools.errors import ToolError
from vins_py_tools.run_io import BACKEND_COLUMNS, FRONTEND_COLUMNS

N = 200          # frames at 20 Hz = 10 s
T0 = 1_403_715_273_262_142_976


def write_frontend(path, rng):
    stamps = T0 + np.arange(N, dtype=np.int64) * 50_000_000
    cols = {"prediction_ms": rng.uniform(0.05, 0.2, N), "tracking_ms": rng.gamma(4.0, 1.5, N),
            "stereo_ms": rng.gamma(3.0, 1.2, N), "ransac_ms": rng.uniform(0.2, 0.9, N)}
    detected = (np.arange(N) % 2 == 0).astype(int)            # every other frame: 10 Hz
    cols["detection_ms"] = np.where(detected == 1, rng.gamma(5.0, 2.5, N), 0.0)
    cols["tracking_ms"][0] = 0.0                               # nothing to track on the first frame
    total = sum(cols[c] for c in ("prediction_ms", "tracking_ms", "stereo_ms", "detection_ms", "ransac_ms"))
    cols["total_ms"] = total + 0.1
    with open(path, "w") as fh:
        fh.write(",".join(FRONTEND_COLUMNS) + "\n")
        for k in range(N):
            fh.write(f"{stamps[k]},{cols['prediction_ms'][k]:.6f},{cols['tracking_ms'][k]:.6f},"
                     f"{cols['stereo_ms'][k]:.6f},{cols['detection_ms'][k]:.6f},{cols['ransac_ms'][k]:.6f},"
                     f"{cols['total_ms'][k]:.6f},{detected[k]},180,150\n")
    return {c: np.round(v, 6) for c, v in cols.items()}, detected


def write_backend(path, rng):
    # back end at 10 Hz over the same 10 s; marginalization skipped on every 4th update
    n = N // 2
    stamps = T0 + np.arange(n, dtype=np.int64) * 100_000_000
    tri, ba = rng.uniform(0.01, 0.05, n), rng.gamma(6.0, 1.5, n)
    marg = np.where(np.arange(n) % 4 == 3, 0.0, rng.gamma(3.0, 1.0, n))
    tot = tri + ba + marg + 0.2
    with open(path, "w") as fh:
        fh.write(",".join(BACKEND_COLUMNS) + "\n")
        for k in range(n):
            fh.write(f"{stamps[k]},{tri[k]:.6f},{ba[k]:.6f},{marg[k]:.6f},{tot[k]:.6f},{int(marg[k] > 0)},300\n")
    return {"triangulation_ms": np.round(tri, 6), "local_ba_ms": np.round(ba, 6),
            "marginalization_ms": np.round(marg, 6), "total_ms": np.round(tot, 6)}


def by_name(stats):
    return {s.module: s for s in stats}


def test_table_equals_numpy_and_rates(tmp_path):
    rng = np.random.default_rng(7)
    fe, detected = write_frontend(tmp_path / "timing_frontend.csv", rng)
    be = write_backend(tmp_path / "timing_backend.csv", rng)
    groups = timing.stats_for_files([tmp_path / "timing_backend.csv", tmp_path / "timing_frontend.csv"])
    assert [g[0] for g in groups] == ["frontend", "backend"]   # Table 2 order whatever the argument order
    f, b = by_name(groups[0][2]), by_name(groups[1][2])

    det = fe["detection_ms"][detected == 1]
    assert f["Feature detection"].runs == N // 2
    assert f["Feature detection"].mean_ms == pytest.approx(np.mean(det), abs=1e-12)
    assert f["Feature detection"].median_ms == pytest.approx(np.median(det), abs=1e-12)
    assert f["Feature detection"].p95_ms == pytest.approx(np.percentile(det, 95), abs=1e-12)
    assert f["Feature detection"].rate_hz == pytest.approx(10.0, abs=1e-9)
    trk = fe["tracking_ms"][1:]
    assert f["Feature tracking"].runs == N - 1
    assert f["Feature tracking"].mean_ms == pytest.approx(np.mean(trk), abs=1e-12)
    assert f["Front-end total"].p95_ms == pytest.approx(np.percentile(fe["total_ms"], 95), abs=1e-12)
    assert f["Front-end total"].rate_hz == pytest.approx(20.0, abs=1e-9)
    assert f["Stereo matching"].median_ms == pytest.approx(np.median(fe["stereo_ms"]), abs=1e-12)

    marg = be["marginalization_ms"][be["marginalization_ms"] > 0]
    assert b["Marginalization"].runs == 75
    assert b["Marginalization"].mean_ms == pytest.approx(np.mean(marg), abs=1e-12)
    assert b["Marginalization"].rate_hz == pytest.approx(7.5, abs=1e-9)
    assert b["Local BA"].p95_ms == pytest.approx(np.percentile(be["local_ba_ms"], 95), abs=1e-12)
    assert b["Back-end total"].rate_hz == pytest.approx(10.0, abs=1e-9)
    assert b["Back-end total"].mean_ms == pytest.approx(np.mean(be["total_ms"]), abs=1e-12)


def test_cli_prints_and_writes_markdown(tmp_path, capsys):
    rng = np.random.default_rng(1)
    fe, _ = write_frontend(tmp_path / "fe.csv", rng)
    out = tmp_path / "t.md"
    assert cli.main(["timing", str(tmp_path / "fe.csv"), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    line = next(l for l in text.splitlines() if l.startswith("Front-end total"))
    fields = line.split()
    assert float(fields[2]) == pytest.approx(np.mean(fe["total_ms"]), abs=0.006)
    assert float(fields[-2]) == pytest.approx(20.0)
    md = out.read_text().splitlines()
    assert md[0].startswith("| Module | Mean [ms]") and len(md) == 2 + 6


def test_bad_csv_names_file_and_line(tmp_path, capsys):
    rng = np.random.default_rng(2)
    p = tmp_path / "timing_frontend.csv"
    write_frontend(p, rng)
    lines = p.read_text().splitlines()
    lines[5] = lines[5].replace(",", ",abc,", 1).replace(",abc,", ",x", 1)   # non-number in prediction_ms
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(ToolError, match=r"timing_frontend\.csv:6: column 'prediction_ms'"):
        timing.stats_for_files([p])
    # the CLI turns it into a message and exit code 2, no traceback
    assert cli.main(["timing", str(p)]) == 2
    assert "timing_frontend.csv:6" in capsys.readouterr().err

    q = tmp_path / "other.csv"
    q.write_text("a,b,c\n1,2,3\n")
    with pytest.raises(ToolError, match=r"other\.csv:1: not a timing CSV"):
        timing.stats_for_files([q])
    short = tmp_path / "short.csv"
    short.write_text(",".join(BACKEND_COLUMNS) + "\n1,0.1,2.0,3.0,5.0,1,100\n2,0.1,2.0\n")
    with pytest.raises(ToolError, match=r"short\.csv:3: 3 fields, header has 7"):
        timing.stats_for_files([short])


def test_bench_docs_block_and_suite(tmp_path, groundtruth_dir):
    """bench accuracy/timing write their rows between markers, replacing only that block; the suite takes one
    ground-truth file per EuRoC sequence (the original ASL one for V1_01) plus V1_01 with its real IMU."""
    from vins_py_tools.bench import accuracy

    doc = tmp_path / "benchmarks.md"
    doc.write_text("# Benchmarks\n\nintro\n<!-- accuracy:begin -->\nold rows\n<!-- accuracy:end -->\ntail\n")
    accuracy.write_docs_block("accuracy", "| new | row |", doc)
    accuracy.write_docs_block("timing", "timing table", doc)
    text = doc.read_text()
    assert "old rows" not in text and "intro\n<!-- accuracy:begin -->\n| new | row |\n<!-- accuracy:end -->\ntail" in text
    assert text.endswith("<!-- timing:begin -->\ntiming table\n<!-- timing:end -->\n")
    doc.write_text("<!-- accuracy:begin -->\n")
    with pytest.raises(ToolError, match="only one of the markers"):
        accuracy.write_docs_block("accuracy", "x", doc)

    seqs = {s.name: s for s in accuracy.suite(groundtruth_dir.parent)}
    euroc = sorted(n for n, s in seqs.items() if s.kind == "euroc")
    assert euroc == ["MH_01_easy", "MH_03_medium", "MH_05_difficult", "V1_01_easy", "V1_02_medium", "V2_01_easy"]
    assert seqs["V1_01_easy"].source.endswith("V1_01_easy_original.txt")
    assert seqs["V1_01_easy_real_imu"].source.endswith("V1_01_easy.csv")
    assert {"hover_then_fly", "pure_rotation", "fast"} <= set(seqs)
    rows = [accuracy.Row("a", "euroc", ate_posyaw_m=0.04, ate_se3_m=0.05, resets=0),
            accuracy.Row("b", "euroc", ate_posyaw_m=0.06, ate_se3_m=0.07, resets=1),
            accuracy.Row("c", "builtin", status="runner exit 1")]
    means = {r.name: r for r in accuracy.table_rows(rows)}
    assert means["mean EuRoC trajectories"].ate_posyaw_m == pytest.approx(0.05)
    assert means["mean EuRoC trajectories"].status == "2/2 ok"
    assert means["mean all"].status == "2/3 ok" and means["mean all"].resets == 1


def test_sim_cache_reuses_and_replaces(tmp_path, monkeypatch):
    """A second request with the same options reuses the render; a request needing the bag re-renders once; a
    changed simulator renders anew and drops the stale folder; a failed render leaves no cache entry."""
    import sys as _sys
    from vins_py_tools.bench import accuracy

    calls = tmp_path / "calls"
    fake = tmp_path / "fake_sim.py"
    fake.write_text("import os, sys\n"
                    "a = sys.argv; out = a[a.index('--out') + 1]\n"
                    "open(os.environ['CALLS'], 'a').write(' '.join(a[1:]) + '\\n')\n"
                    "if '--fail' in a: sys.exit(4)\n"
                    "os.makedirs(out + '/mav0/cam0')\n"
                    "if '--no-bag' not in a: open(out + '/sim.bag', 'w').write('bag')\n")
    monkeypatch.setenv("CALLS", str(calls))
    extra: list[str] = []
    monkeypatch.setattr(accuracy, "simulate_command",
                        lambda seq, out, seed, duration, bag=True, preset="ideal":
                        [_sys.executable, str(fake), "simulate", "--preset", preset, "--out", str(out)] + extra
                        + ([] if bag else ["--no-bag"]))
    seq = accuracy.Sequence("hover_then_fly", "hover_then_fly", "builtin")
    n = lambda: len(calls.read_text().splitlines()) if calls.exists() else 0
    a = accuracy.ensure_sequence(seq, 1, 5.0, tmp_path / "cache", quiet=True, bag=False)
    assert n() == 1 and not any(a.glob("*.bag"))
    assert accuracy.ensure_sequence(seq, 1, 5.0, tmp_path / "cache", quiet=True, bag=False) == a and n() == 1
    b = accuracy.ensure_sequence(seq, 1, 5.0, tmp_path / "cache", quiet=True, bag=True)
    assert b == a and n() == 2 and (b / "sim.bag").is_file()
    assert accuracy.ensure_sequence(seq, 1, 5.0, tmp_path / "cache", quiet=True, bag=False) == a and n() == 2
    c = accuracy.ensure_sequence(seq, 2, 5.0, tmp_path / "cache", quiet=True, bag=False)   # other seed
    assert c != a and n() == 3
    monkeypatch.setattr(accuracy, "simulator_version", lambda: "changed")
    d = accuracy.ensure_sequence(seq, 1, 5.0, tmp_path / "cache", quiet=True, bag=False)
    assert d != a and n() == 4 and not a.exists() and c.exists()
    e = accuracy.ensure_sequence(seq, 1, 5.0, tmp_path / "cache", quiet=True, bag=False, preset="realistic")
    assert e != d and n() == 5 and d.exists() and "--preset realistic" in calls.read_text().splitlines()[-1]
    extra.append("--fail")
    with pytest.raises(ToolError, match="simulating hover_then_fly failed \\(exit 4\\)"):
        accuracy.ensure_sequence(seq, 3, 5.0, tmp_path / "cache", quiet=True)
    assert sorted(p.name for p in (tmp_path / "cache").iterdir() if (p / ".complete").exists()) == \
        sorted([c.name, d.name, e.name])


def test_shifted_columns_are_refused(tmp_path):
    """A row whose values slid one column (detected = 200) is named, instead of giving a plausible-looking table."""
    p = tmp_path / "timing_frontend.csv"
    p.write_text(",".join(FRONTEND_COLUMNS) + "\n"
                 "1000,0.1,2.0,1.0,3.0,0.5,7.0,1,200,150\n"
                 "\n"
                 "2000,0.1,2.0,1.0,0.0,0.5,4.0,200,200,1\n")
    with pytest.raises(ToolError, match=r"timing_frontend\.csv:4: column 'detected' is not 0 or 1: 200"):
        timing.stats_for_files([p])
    q = tmp_path / "timing_backend.csv"
    q.write_text(",".join(BACKEND_COLUMNS) + "\n1000,0.1,-2.0,1.0,3.0,1,50\n")
    with pytest.raises(ToolError, match=r"timing_backend\.csv:2: column 'local_ba_ms' is a negative time: -2"):
        timing.stats_for_files([q])
