"""Online camera-IMU time offset (issue 12 item 1): rendered flights whose camera stamps are shifted against the IMU
clock (`vins-tools simulate --time-offset S`, camera stamp + td = IMU time with td = S), run with the default
configuration but estimate_td: true, td: 0. Fixtures: scripts/run_tests.sh renders td_fast_0, td_fast_-0.010,
td_fast_0.005 and td_fast_0.015 (14 s of the built-in `fast` flight from 2 s, seed 4) into $VINS_TEST_FIXTURES.

td must come within 1 ms of S after 10 s of tracking and stay there (measured: within 0.03 ms from 2 s on, every
offset). The ATE must stay within 1.2x of the run without an offset: not met (strict xfail, the suite turns red once
it holds): measured ATE SE3 0.38 cm without offset, 0.45 / 0.52 / 0.55 cm (1.17x / 1.37x / 1.45x) for -10 / +5 /
+15 ms; with td known and held (estimate_td false, td 15 ms) the +15 ms clip gives 0.43 cm, so part of the ratio is
the clips' own difference (the same flight sampled 15 ms later). On the smooth hover_then_fly flight td does not
converge (docs/benchmarks.md "Time offset").
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from conftest import require
from vins_py_tools.bench.accuracy import run_offline
from vins_py_tools.eval.metrics import evaluate
from vins_py_tools.paths import default_config, offline_runner

OFFSETS = ("-0.010", "0.005", "0.015")


def _fixture(name: str) -> Path:
    fixtures = os.environ.get("VINS_TEST_FIXTURES", "")
    asl = Path(fixtures) / name
    require(bool(fixtures) and (asl / "mav0" / "cam0" / "data.csv").is_file(),
            f"{asl} (scripts/run_tests.sh renders it; set VINS_TEST_FIXTURES)")
    return asl


def _run(name: str, out: Path) -> dict:
    exe = offline_runner()
    require(exe.is_file(), f"{exe} (colcon build of vins_offline)")
    asl = _fixture(name)
    out.mkdir(parents=True)
    cfg = out.parent / f"{name}.yaml"
    text = default_config().read_text()
    assert "estimate_td: false" in text
    cfg.write_text(text.replace("estimate_td: false", "estimate_td: true ", 1))
    r = run_offline(exe, cfg, asl, out, ["--quiet"])
    assert r.exit_code == 0, r.log.read_text()[-2000:]
    td = np.loadtxt(out / "time_offset.csv", delimiter=",", skiprows=1, ndmin=2)
    ate = evaluate(asl / "mav0" / "state_groundtruth_estimate0" / "data.csv", out / "trajectory.tum", "se3")
    return {"t": (td[:, 0] - td[0, 0]) * 1e-9, "td": td[:, 1], "ate": ate["ate_trans_rmse_m"]}


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict:
    base = tmp_path_factory.mktemp("td")
    return {s: _run(f"td_fast_{s}", base / s) for s in ("0", *OFFSETS)}


def test_td_converges_to_the_rendered_offset_within_1ms_in_10s(runs):
    worst = {}
    for s in ("0", *OFFSETS):
        r, truth = runs[s], float(s)
        marks = [float(np.interp(k, r["t"], r["td"])) * 1e3 for k in range(0, int(r["t"][-1]) + 1, 2)]
        print(f"td truth {truth * 1e3:+.1f} ms, estimate every 2 s [ms]: " + " ".join(f"{m:+.2f}" for m in marks))
        late = r["t"] >= 10.0
        assert late.sum() > 40, "too short a tracked run"
        worst[s] = float(np.max(np.abs(r["td"][late] - truth))) * 1e3
        print(f"  worst |td - truth| after 10 s of tracking: {worst[s]:.3f} ms")
    assert max(worst.values()) < 1.0


@pytest.mark.xfail(strict=True, reason="issue 12 item 1: ATE up to 1.45x the offset-free run")
def test_ate_with_an_offset_stays_within_1_2x_of_the_run_without(runs):
    base = runs["0"]["ate"]
    print(f"ATE SE3 without offset: {base * 100:.2f} cm")
    ratios = [runs[s]["ate"] / base for s in OFFSETS]
    for s, ratio in zip(OFFSETS, ratios):
        print(f"ATE SE3 with td {float(s) * 1e3:+.0f} ms: {runs[s]['ate'] * 100:.2f} cm ({ratio:.2f}x)")
    assert max(ratios) <= 1.2
