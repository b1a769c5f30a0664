"""Issue 12, hover and standstill: over the hover of the built-ins the position error of vins_offline grows by at
most 1 cm, without a reset.

- `hover` (take-off, 30 s of hover with centimetre wobble from 6 s to 36 s, flight): the first 40 s, seed 4,
  rendered by scripts/run_tests.sh (sim_fixture hover, $VINS_TEST_FIXTURES).
- `hover_then_fly` (the embedded default, seed 1; results/sim_cache, shared with test_offline_checksum.py): its
  5 s on the floor before the take-off, from the first tracked pose.

e = aligned estimate - truth (posyaw alignment over the whole run). Two figures per span:
- growth of the error: max |e(t)| - |e(t0)| over the span from its start t0 (the error never exceeds its value at
  the start of the hover by more than 1 cm);
- drift: max |e(t) - e(t1)| from t1 = 5 s into the hover (until then the newest pose still settles by 2-3 cm as the
  window re-estimates the take-off: the error falls, it does not grow).
Measured with the behaviour before issue 12 (keyframe interval unbounded, IMU factor dropped past 10 s): growth
0.2 cm but drift 8 cm on `hover` (a 7 cm jump between 10 and 14 s).
"""
from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from conftest import require
from vins_py_tools.bench.accuracy import run_offline
from vins_py_tools.eval.metrics import evaluate
from vins_py_tools.paths import REPO_ROOT, offline_runner
from vins_py_tools.sim.builtins import HOVER_END_S, HOVER_START_S

CONFIG = REPO_ROOT / "config" / "euroc" / "euroc_stereo_imu.yaml"
T0_S = 1_600_000_000.0   # built-in epoch (vins_py_tools.sim.builtins.BUILTIN_T0_NS)


def _run(source: Path, gt: Path, out: Path, flag: str) -> tuple[dict, list[dict]]:
    exe = offline_runner()
    require(exe.is_file(), f"{exe} (colcon build of vins_offline)")
    r = run_offline(exe, CONFIG, source, out, ["--quiet"], source_flag=flag)
    assert r.exit_code == 0, r.log.read_text()[-2000:]
    return _judge(out, gt)


def _judge(out: Path, gt: Path) -> tuple[dict, list[dict]]:
    ev = evaluate(gt, out / "trajectory.tum", align="posyaw", keep_arrays=True)
    events = [json.loads(x) for x in (out / "events.jsonl").read_text().splitlines() if x.strip()]
    return ev, events


def _span_errors(ev: dict, t_begin: float, t_settled: float, t_end: float) -> tuple[float, float, float]:
    """(growth of |e| from the span's first pose, drift from t_settled, time of the first pose)."""
    a = ev["_arrays"]
    t = np.asarray(a["t"]) - T0_S
    e = np.asarray(a["p_est_aligned"]) - np.asarray(a["p_gt"])
    span = (t >= t_begin) & (t <= t_end)
    assert span.sum() > 10 * (t_end - t_begin), "the span is not tracked"   # >= 10 Hz of poses
    first = int(np.argmax(span))
    growth = float(np.linalg.norm(e[span], axis=1).max() - np.linalg.norm(e[first]))
    settled = (t >= t_settled) & (t <= t_end)
    ref = int(np.argmax(settled))
    drift = float(np.linalg.norm(e[settled] - e[ref], axis=1).max())
    return growth, drift, float(t[first])


def test_hover_builtin_error_grows_at_most_1cm_over_the_hover(tmp_path: Path) -> None:
    fixtures = os.environ.get("VINS_TEST_FIXTURES", "")
    folder = Path(fixtures) / "hover"
    require(bool(fixtures) and (folder / "sim.bag").is_file(),
            f"{folder}/sim.bag (scripts/run_tests.sh renders it; set VINS_TEST_FIXTURES)")
    ev, events = _run(folder / "sim.bag", folder / "sim.gt.tum", tmp_path / "out", "--bag")
    growth, drift, t_first = _span_errors(ev, HOVER_START_S, HOVER_START_S + 5.0, HOVER_END_S)
    resets = [e for e in events if e.get("event") == "reset"]
    still = [e for e in events if e.get("event") == "standstill"]
    print(f"hover: error growth {growth * 100:.2f} cm over {t_first:.1f}-{HOVER_END_S} s, drift "
          f"{drift * 100:.2f} cm from {HOVER_START_S + 5.0} s, ATE posyaw {ev['ate_trans_rmse_m'] * 100:.2f} cm, "
          f"{len(resets)} resets, {len(still)} standstill starts")
    assert not resets, resets
    assert growth <= 0.01
    assert drift <= 0.01


def test_hover_then_fly_error_grows_at_most_1cm_on_the_floor(embedded_default_run) -> None:
    inputs, out = embedded_default_run   # the session's one run of the embedded default (conftest.py)
    ev, events = _judge(out, inputs.gt)
    growth, drift, t_first = _span_errors(ev, 0.0, 0.0, 5.0)
    resets = [e for e in events if e.get("event") == "reset"]
    still = [e for e in events if e.get("event") == "standstill"]
    print(f"hover_then_fly: on the floor {t_first:.1f}-5.0 s error growth {growth * 100:.2f} cm, drift "
          f"{drift * 100:.2f} cm, ATE posyaw {ev['ate_trans_rmse_m'] * 100:.2f} cm, {len(resets)} resets, "
          f"{len(still)} standstill starts")
    assert not resets, resets
    assert growth <= 0.01
    assert drift <= 0.01
