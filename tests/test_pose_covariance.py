"""The estimator's pose covariance (issue 12 item 4) is consistent with its actual errors on a rendered sequence.

Fixture: v1_02_synth (scripts/run_tests.sh renders it: 40 s of EuRoC V1_02's trajectory, synthetic IMU with the
config's noise densities, rendered stereo images), run by vins_offline through the whole pipeline (tracker too),
with estimator.pose_covariance turned on (off by default for its cost). Measured: position NEES 7.48, yaw 1.52.

Which error: the VIO's position and yaw are unobservable, so the window's information holds them only relative to
the gauge, the window's oldest frame (its position and yaw are pinned by the gauge anchor); the covariance in
covariance.csv is conditioned on that frame, which each row names. The fair error is the newest pose's error with
the truth aligned in position and yaw at that frame (vins_py_tools/eval/nees.py). A posyaw alignment of the whole
run would instead measure the drift accumulated since the start, which no window covariance holds (it is
unbounded), and the error of relative motion over a fixed span would mix in frames outside the window.

Consistency: the mean NEES over the run within a factor 3 of its ideal value, position (3 dof) in [1, 9], yaw
(1 dof) in [1/3, 3]. The first 2 s after initialization are left out (the first windows are held by the
initializer's pose, not yet by a marginalization prior).
"""
from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np
import pytest

from conftest import require
from vins_py_tools import run_io
from vins_py_tools.bench.accuracy import run_offline
from vins_py_tools.errors import ToolError
from vins_py_tools.eval.nees import nees
from vins_py_tools.eval.trajectory import load_trajectory
from vins_py_tools.paths import default_config, offline_runner

SETTLE_S = 2.0


@pytest.fixture(scope="module")
def v1_02_run(tmp_path_factory) -> Path:
    fixtures = os.environ.get("VINS_TEST_FIXTURES", "")
    asl = Path(fixtures) / "v1_02_synth"
    require(bool(fixtures) and (asl / "mav0").is_dir() and (asl / "sim.gt.tum").is_file(),
            f"{asl}/mav0 and sim.gt.tum (scripts/run_tests.sh renders them; set VINS_TEST_FIXTURES)")
    exe = offline_runner()
    require(exe.is_file(), f"{exe} (colcon build of vins_offline)")
    tmp = tmp_path_factory.mktemp("cov")
    config = tmp / "config.yaml"  # the key is off by default (its cost, docs/benchmarks.md)
    text, n = re.subn(r"(?m)^(\s+pose_covariance:)\s*\S+", r"\g<1> true", default_config().read_text())
    assert n == 1
    config.write_text(text)
    run = run_offline(exe, config, asl, tmp / "run", ["--quiet"])
    assert run.exit_code == 0, run.log.read_text()[-2000:]
    return run.run_dir


def test_nees_of_position_and_yaw_within_a_factor_3(v1_02_run: Path) -> None:
    asl = Path(os.environ["VINS_TEST_FIXTURES"]) / "v1_02_synth"
    cov = run_io.read_covariance(v1_02_run)
    assert cov is not None, "the run wrote no covariance.csv"
    est = load_trajectory(v1_02_run / run_io.TRAJECTORY)
    gt = load_trajectory(asl / "sim.gt.tum")
    result = nees(cov, est, gt)
    keep = result.stamps_s >= est[0][0] + SETTLE_S
    pos, yaw = result.position[keep], result.yaw[keep]
    sig_p = np.sqrt(np.trace(cov.P[keep, :3, :3], axis1=1, axis2=2) / 3.0)
    sig_yaw = np.degrees(np.sqrt(cov.P[keep, 5, 5]))
    print(f"\nNEES over {keep.sum()} of {len(est[0])} frames: position mean {pos.mean():.2f} (ideal 3, median "
          f"{np.median(pos):.2f}), yaw mean {yaw.mean():.2f} (ideal 1, median {np.median(yaw):.2f}); "
          f"median sigma position {np.median(sig_p) * 100:.2f} cm, yaw {np.median(sig_yaw):.3f} deg")
    assert keep.sum() > 0.8 * len(est[0]) - 20 * SETTLE_S, "covariance rows missing for many frames"
    assert 1.0 <= pos.mean() <= 9.0
    assert 1.0 / 3.0 <= yaw.mean() <= 3.0


def test_readers_accept_runs_with_and_without_the_covariance(tmp_path: Path) -> None:
    assert run_io.read_covariance(tmp_path) is None  # a run without covariance.csv (older, or the key off)
    header = ",".join(run_io.COVARIANCE_COLUMNS)
    P = np.diag([1e-4, 2e-4, 3e-4, 1e-6, 2e-6, 3e-6, 1e-3, 2e-3, 3e-3])
    P[0, 1] = P[1, 0] = 5e-5
    tri = [P[i, j] for i in range(9) for j in range(i, 9)]
    row = ",".join(["1403715525000000000", "1403715524500000000", "1", "2", "3", "0", "0", "0", "1"] +
                   [f"{v:.6e}" for v in tri])
    (tmp_path / run_io.COVARIANCE).write_text(header + "\n" + row + "\n")
    cov = run_io.read_covariance(tmp_path)
    assert cov.stamp_ns[0] == 1403715525000000000 and np.allclose(cov.P[0], P)
    (tmp_path / run_io.COVARIANCE).write_text(header + "\n")  # tracking never started: header only
    assert len(run_io.read_covariance(tmp_path).stamp_ns) == 0
    bad = tri.copy()
    bad[0] = -1.0
    (tmp_path / run_io.COVARIANCE).write_text(header + "\n" + row.rsplit(",", 45)[0] + "," +
                                              ",".join(f"{v:.6e}" for v in bad) + "\n")
    with pytest.raises(ToolError, match="variance is not positive"):
        run_io.read_covariance(tmp_path)
