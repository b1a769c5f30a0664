"""Issue 12.3: online camera-IMU extrinsics (`estimate_extrinsic: true`).

The rendered V1_02 fixture (40 s along EuRoC's V1_02_medium ground truth, synthetic IMU, rendered with the true
EuRoC extrinsics) is run twice through `vins_offline`: with the true extrinsics held constant (the default), and from
extrinsics perturbed by 1 deg and 2 cm per camera with `estimate_extrinsic: true`. The perturbation is the stereo
rig's mounting on the IMU (one body-side transform for both cameras, T_b_c' = dT T_b_c): each camera is 1 deg /
2 cm off, the stereo calibration T_c1_c0 stays exact. That is the case of a user with a Kalibr stereo calibration
and a rough camera-IMU one; an independent 1 deg error of each camera would put the right camera 1.4 deg off the
left one, about 11 px of epipolar error, which no stereo front end matches through (eq. 14 bounds it at 1.5 px).
The estimate, written per tracking update into `extrinsics.csv`, must be within 0.2 deg / 5 mm of the truth for
both cameras from 20 s after initialization on (measured: 0.04 deg / 2.2 mm at 20 s, 0.007 deg / 1.3 mm at the end).

ATE: the issue's 1.2x of the run with the true extrinsics held is a statement about a mean. One run's ATE is
chaotic in its inputs: the true extrinsics held but moved by 0.01 / 0.05 / 0.2 / 1 mm gave 0.362 / 0.428 / 0.485 /
0.380 cm (seed 4), and the ratio estimated / held ranged 0.83-1.74x over seeds 2-10 of this clip. `vins-tools bench
extrinsics` runs the nine seeds and reports the ratio of the mean ATEs (docs/benchmarks.md "Online extrinsics").
This test runs seed 2 alone and bounds its ratio by 1.45x (measured 1.24x on 3da9922): that catches an estimator
that loses the trajectory while estimating, which a bound at the mean's 1.2x would confuse with the seed's luck.
The perturbed start is absorbed completely: at most 1.1x the run estimated from the truth (measured 0.80x / 0.98x).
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
from vins_py_tools.bench.extrinsics import extrinsic_errors, perturbed_config_text
from vins_py_tools.eval.metrics import evaluate
from vins_py_tools.paths import default_config, offline_runner

CONFIG = default_config()
# The rig's mounting error (body side, both cameras): 1 deg and bench/extrinsics.py's default 2.0 cm (TRANS_MM).
RIG_DEG = 1.0
SETTLE_S = 20.0


def write_config(tmp: Path) -> tuple[Path, dict[int, np.ndarray]]:
    """Config with both extrinsics perturbed and estimate_extrinsic on; returns it and the true T_b_c."""
    text, truth = perturbed_config_text(CONFIG.read_text(), RIG_DEG)
    out = tmp / "config_ext.yaml"
    out.write_text(text)
    return out, truth


@pytest.fixture(scope="module")
def v1_02() -> Path:
    fixtures = os.environ.get("VINS_TEST_FIXTURES", "")
    root = Path(fixtures) / "v1_02_synth"
    require(bool(fixtures) and (root / "mav0").is_dir() and (root / "sim.gt.tum").is_file(),
            f"{root}/mav0 and sim.gt.tum (scripts/run_tests.sh renders it; set VINS_TEST_FIXTURES)")
    return root


def test_perturbed_extrinsics_converge(v1_02, tmp_path):
    exe = offline_runner()
    require(exe.is_file(), f"{exe} (colcon build of vins_offline)")
    gt = v1_02 / "sim.gt.tum"
    cfg, truth = write_config(tmp_path)
    from_true = tmp_path / "config_ext_from_true.yaml"
    from_true.write_text(re.sub(r"(?m)^(\s+estimate_extrinsic:)\s*\S+", r"\g<1> true", CONFIG.read_text()))
    # Three independent single-threaded runs, two at a time on the 2 cores (the runs are deterministic).
    runs = {"true": CONFIG, "estimated": cfg, "estimated_from_true": from_true}
    with ThreadPoolExecutor(max_workers=2) as pool:
        done = dict(zip(runs, pool.map(lambda kv: run_offline(exe, kv[1], v1_02, tmp_path / kv[0]), runs.items())))
    for name, r in done.items():
        assert r.exit_code == 0, f"{name}: " + r.log.read_text()[-2000:]

    t, errs = extrinsic_errors(tmp_path / "estimated" / "extrinsics.csv", truth)
    assert len(t) > 500, "too few tracking updates"
    for cam in (0, 1):  # the start really is off by the perturbation
        assert errs[cam][0, 0] > 0.5 and errs[cam][0, 1] > 0.01, errs[cam][0]
    settled = t >= t[0] + SETTLE_S
    for when in (0.0, 5.0, 10.0, SETTLE_S, t[-1] - t[0]):
        k = min(np.searchsorted(t, t[0] + when), len(t) - 1)
        print(f"t0 + {when:4.1f} s: " + ", ".join(
            f"cam{c} {errs[c][k, 0]:.3f} deg {1000 * errs[c][k, 1]:.1f} mm" for c in (0, 1)))
    worst = {c: errs[c][settled].max(axis=0) for c in (0, 1)}
    print("worst from t0 + 20 s: " + ", ".join(f"cam{c} {w[0]:.3f} deg {1000 * w[1]:.1f} mm" for c, w in worst.items()))

    ate_ref = evaluate(gt, tmp_path / "true" / "trajectory.tum", align="posyaw")["ate_trans_rmse_m"]
    ate_est = evaluate(gt, tmp_path / "estimated" / "trajectory.tum", align="posyaw")["ate_trans_rmse_m"]
    ate_from_true = evaluate(gt, tmp_path / "estimated_from_true" / "trajectory.tum", align="posyaw")["ate_trans_rmse_m"]
    print(f"posyaw ATE: true extrinsics {100 * ate_ref:.2f} cm, estimated from perturbed {100 * ate_est:.2f} cm "
          f"({ate_est / ate_ref:.2f}x), estimated from the true ones {100 * ate_from_true:.2f} cm "
          f"(perturbed start {ate_est / ate_from_true:.2f}x that)")
    for c in (0, 1):
        assert worst[c][0] <= 0.2, f"cam{c} rotation {worst[c][0]:.3f} deg"
        assert worst[c][1] <= 0.005, f"cam{c} translation {1000 * worst[c][1]:.1f} mm"
    assert ate_est <= 1.45 * ate_ref  # the 1.2x: see the module docstring
    assert ate_est <= 1.1 * ate_from_true
