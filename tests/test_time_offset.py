"""Online camera-IMU time offset (issue 12 item 1): rendered flights whose camera stamps are shifted against the IMU
clock (`vins-tools simulate --time-offset S`, camera stamp + td = IMU time with td = S), run with the default
configuration (estimate_td: true, td: 0) and, for reference, with td known and held (estimate_td: false, td: S).
Fixtures: scripts/run_tests.sh renders td_fast_{S}_s{seed} for S = 0, -0.010, 0.005, 0.015 and seeds 4-9 (14 s of
the built-in `fast` flight from 2 s) into $VINS_TEST_FIXTURES.

- td must come within 1 ms of S after 10 s of tracking and stay there, on every clip (measured: within 0.05 ms).
- The initializer sees a wrong td in the window's rotations and refills the window at the corrected td
  (Estimator::refillForTd): td's first estimate after the initialization is within 1 ms of S on every offset clip
  (the build before, 8f99256, started the tracking at -8.3 to -8.8 ms for -10 and at 13.0 for +15).
- The ATE with td estimated from 0 stays near the ATE with td known, on the same renders, as a mean over six seeds: a
  single render's ATE moves by 20-40 % between seeds, so a ratio over one or three clips measures the clips, not td.
  Measured (ATE SE3 [cm], mean over seeds 4-9, estimated / known): the build before 0.489 / 0.426 (1.15x) at -10 ms,
  0.484 / 0.413 (1.17x) at +5 ms, 0.473 / 0.330 (1.43x) at +15 ms; with the refill 0.466 / 0.426 (1.09x), 0.478 /
  0.413 (1.16x), 0.379 / 0.330 (1.15x). Limits: 1.25x for each offset and 1.2x for their mean, and the offset runs'
  own mean ATE at most 0.5 cm. The run without an offset (0.400 cm, byte-identical to the build before: no refill)
  is printed for scale; it is another render (the offset moves the stamps), so it is no reference. On the smooth
  hover_then_fly flight td does not converge (docs/benchmarks.md "Time offset").
"""
from __future__ import annotations

import os
import re
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from conftest import require
from vins_py_tools.bench.accuracy import run_offline
from vins_py_tools.eval.metrics import evaluate
from vins_py_tools.paths import default_config, offline_runner

OFFSETS = ("-0.010", "0.005", "0.015")
SEEDS = (4, 5, 6, 7, 8, 9)


def _fixture(name: str) -> Path:
    fixtures = os.environ.get("VINS_TEST_FIXTURES", "")
    asl = Path(fixtures) / name
    require(bool(fixtures) and (asl / "mav0" / "cam0" / "data.csv").is_file(),
            f"{asl} (scripts/run_tests.sh renders it; set VINS_TEST_FIXTURES)")
    return asl


def _known_td_config(base: Path, s: str) -> Path:
    """The default configuration with td held at the rendered offset."""
    text = default_config().read_text()
    text, n_est = re.subn(r"(?m)^(\s+estimate_td:) true\b", r"\1 false", text)
    text, n_td = re.subn(r"(?m)^(\s+td:) 0\.0\b", rf"\g<1> {float(s)}", text)
    assert n_est == 1 and n_td == 1, f"{default_config()}: estimate_td: true / td: 0.0 not found"
    path = base / f"known_td_{s}.yaml"
    path.write_text(text)
    return path


def _run(name: str, cfg: Path, out: Path) -> dict:
    exe = offline_runner()
    require(exe.is_file(), f"{exe} (colcon build of vins_offline)")
    asl = _fixture(name)
    out.mkdir(parents=True)
    r = run_offline(exe, cfg, asl, out, ["--quiet"])
    assert r.exit_code == 0, r.log.read_text()[-2000:]
    td = np.loadtxt(out / "time_offset.csv", delimiter=",", skiprows=1, ndmin=2)
    ate = evaluate(asl / "mav0" / "state_groundtruth_estimate0" / "data.csv", out / "trajectory.tum", "se3")
    events = (out / "events.jsonl").read_text()
    return {"t": (td[:, 0] - td[0, 0]) * 1e-9, "td": td[:, 1], "ate": ate["ate_trans_rmse_m"],
            "refills": events.count('"event": "init_td"')}


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict:
    """(offset, seed, known) -> run; two runs at a time (the runner is single-threaded, the machine has 2 cores)."""
    base = tmp_path_factory.mktemp("td")
    cfg = default_config()
    assert re.search(r"(?m)^\s+estimate_td: true\b", cfg.read_text()), f"{cfg}: estimate_td is not the default true"
    configs = {(s, False): cfg for s in ("0", *OFFSETS)}
    configs.update({(s, True): _known_td_config(base, s) for s in OFFSETS})
    keys = [(s, seed, known) for seed in SEEDS for (s, known) in configs]
    with ThreadPoolExecutor(max_workers=2) as pool:
        done = pool.map(lambda k: _run(f"td_fast_{k[0]}_s{k[1]}", configs[(k[0], k[2])],
                                       base / f"{k[0]}_s{k[1]}_{'known' if k[2] else 'est'}"), keys)
        return dict(zip(keys, done))


def test_td_converges_to_the_rendered_offset_within_1ms_in_10s(runs):
    worst = {}
    for (s, seed, known), r in runs.items():
        if known:
            continue
        truth = float(s)
        marks = [float(np.interp(k, r["t"], r["td"])) * 1e3 for k in range(0, int(r["t"][-1]) + 1, 2)]
        late = r["t"] >= 10.0
        assert late.sum() > 40, f"td {s} seed {seed}: too short a tracked run"
        worst[(s, seed)] = float(np.max(np.abs(r["td"][late] - truth))) * 1e3
        print(f"td truth {truth * 1e3:+.1f} ms, seed {seed}, estimate every 2 s [ms]: "
              + " ".join(f"{m:+.2f}" for m in marks) + f"; worst after 10 s {worst[(s, seed)]:.3f} ms")
    assert max(worst.values()) < 1.0


def test_initialization_starts_tracking_at_the_corrected_td(runs):
    for s in OFFSETS:
        for seed in SEEDS:
            r = runs[(s, seed, False)]
            first = r["td"][0]
            print(f"td truth {float(s) * 1e3:+.1f} ms, seed {seed}: {r['refills']} refill(s), first estimate "
                  f"{first * 1e3:+.2f} ms")
            assert r["refills"] >= 1, f"td {s} seed {seed}: the window was not refilled at the corrected td"
            assert abs(first - float(s)) < 1e-3, f"td {s} seed {seed}: tracking started at td {first * 1e3:.2f} ms"
    for seed in SEEDS:  # no offset: nothing to correct
        assert runs[("0", seed, False)]["refills"] == 0, f"no offset, seed {seed}: refilled for td"


def test_ate_with_td_estimated_stays_near_td_known(runs):
    def mean_ate(s: str, known: bool) -> float:
        return float(np.mean([runs[(s, seed, known)]["ate"] for seed in SEEDS]))

    def per_seed(s: str, known: bool) -> str:
        return " / ".join(f"{runs[(s, seed, known)]['ate'] * 100:.2f}" for seed in SEEDS)

    print(f"ATE SE3 [cm] seeds {SEEDS}: no offset, td estimated {per_seed('0', False)} "
          f"(mean {mean_ate('0', False) * 100:.3f})")
    ratios = {s: mean_ate(s, False) / mean_ate(s, True) for s in OFFSETS}
    for s, ratio in ratios.items():
        print(f"  td {float(s) * 1e3:+.0f} ms: estimated {per_seed(s, False)} (mean {mean_ate(s, False) * 100:.3f}), "
              f"known {per_seed(s, True)} (mean {mean_ate(s, True) * 100:.3f}): {ratio:.2f}x")
    assert max(ratios.values()) <= 1.25
    assert float(np.mean(list(ratios.values()))) <= 1.2
    assert max(mean_ate(s, False) for s in OFFSETS) <= 0.005
