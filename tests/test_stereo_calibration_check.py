"""The front end's stereo calibration check (feature_tracker/stereo_calibration_check.h), end to end in vins_offline.

Real EuRoC frames with EuRoC's calibration and the embedded default (exact calibration) pass it: the accepted stereo
matches' median distance from the config's epipolar lines is 0.135 px on euroc_micro. A render whose cam1 sits
0.25 deg off in cam0 (everything else exact) fails it: the runner warns on stderr and in events.jsonl, and
summary.json carries the figures (measured: 0.715 px median, one warning in 12 s).
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from conftest import require
from vins_py_tools.bench.accuracy import run_offline
from vins_py_tools.paths import default_config, offline_runner


def _summary(run_dir: Path) -> dict:
    return json.loads((run_dir / "summary.json").read_text())


def _print(name: str, s: dict) -> None:
    print(f"{name}: {s['stereo_matches']} stereo matches, median epipolar distance "
          f"{s['stereo_epipolar_median_px']} px, {100 * s['stereo_epipolar_rejected_share']:.1f} % rejected, "
          f"{s['stereo_calibration_warnings']} warnings")


def test_real_euroc_and_the_embedded_default_pass(euroc_micro: Path, embedded_default_run, tmp_path: Path) -> None:
    exe = offline_runner()
    require(exe.is_file(), f"{exe} (colcon build of vins_offline)")
    r = run_offline(exe, default_config(), euroc_micro, tmp_path / "micro", ["--quiet"])
    assert r.exit_code == 0, r.log.read_text()[-2000:]
    real = _summary(tmp_path / "micro")
    _print("real euroc_micro", real)
    assert real["stereo_matches"] > 5000
    assert real["stereo_epipolar_median_px"] < 0.3 and real["stereo_calibration_warnings"] == 0
    _, run_dir = embedded_default_run
    sim = _summary(run_dir)
    _print("embedded default", sim)
    assert sim["stereo_matches"] > 50000
    assert sim["stereo_epipolar_median_px"] < 0.3 and sim["stereo_calibration_warnings"] == 0
    assert "stereo_calibration" not in (run_dir / "events.jsonl").read_text()


def test_a_stereo_pair_off_by_a_quarter_degree_warns(tmp_path: Path) -> None:
    exe = offline_runner()
    require(exe.is_file(), f"{exe} (colcon build of vins_offline)")
    sim = tmp_path / "sim"
    cmd = [sys.executable, "-m", "vins_py_tools.cli", "simulate", str(sim), "--builtin", "hover_then_fly",
           "--duration", "12", "--seed", "5", "--calib-stereo-rot-deg", "0.25", "--no-bag", "--quiet"]
    p = subprocess.run(cmd, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr[-2000:]
    r = run_offline(exe, default_config(), sim, tmp_path / "run", ["--quiet"])
    assert r.exit_code == 0, r.log.read_text()[-2000:]
    s = _summary(tmp_path / "run")
    _print("cam1 0.25 deg off", s)
    assert s["stereo_calibration_warnings"] >= 1
    assert s["stereo_epipolar_median_px"] > 0.5
    log = r.log.read_text()
    assert "warning: stereo calibration looks off" in log and "px (median)" in log, log[-2000:]
    events = [json.loads(line) for line in (tmp_path / "run" / "events.jsonl").read_text().splitlines()]
    assert any(e["event"] == "stereo_calibration" for e in events)
