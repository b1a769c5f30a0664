"""`vins-tools bench extrinsics` (bench/extrinsics.py): the perturbed config, the error measure and the table."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from vins_py_tools.bench.extrinsics import (SeedResult, body_T_cam, extrinsic_errors, format_table,
                                            perturbed_config_text)
from vins_py_tools.errors import ToolError
from vins_py_tools.paths import default_config


def test_perturbation_moves_both_cameras_with_the_rig_and_keeps_the_stereo_pair():
    text = default_config().read_text()
    out, truth = perturbed_config_text(text, 1.0, (12.0, -12.0, 10.7))
    assert "estimate_extrinsic: true" in out
    T = {c: body_T_cam(out, c)[0] for c in (0, 1)}
    for c in (0, 1):
        assert np.allclose(truth[c], body_T_cam(text, c)[0])
        rot = np.degrees((Rotation.from_matrix(truth[c][:3, :3]).inv() * Rotation.from_matrix(T[c][:3, :3])).magnitude())
        assert rot == pytest.approx(1.0, abs=1e-6)
    # dT T: the stereo pair T_c0_c1 is unchanged; the rig's translation moves each camera by R(dT) p + dp - p.
    pair = np.linalg.inv(T[0]) @ T[1]
    assert np.allclose(pair, np.linalg.inv(truth[0]) @ truth[1], atol=1e-9)
    held, _ = perturbed_config_text(text, 0.0, (0.0, 0.0, 0.0), estimate=False)
    assert all(np.allclose(body_T_cam(held, c)[0], truth[c], atol=1e-11) for c in (0, 1))
    with pytest.raises(ToolError, match="cam0"):
        perturbed_config_text("estimator:\n  estimate_extrinsic: false\n", 1.0)


def test_extrinsic_errors_of_a_known_estimate(tmp_path):
    truth = {0: np.eye(4), 1: np.eye(4)}
    truth[1][:3, 3] = [0.11, 0.0, 0.0]
    q = Rotation.from_rotvec([0.0, 0.0, np.radians(0.5)]).as_quat()
    rows = ["stamp_ns,camera,px,py,pz,qx,qy,qz,qw"]
    for k in range(3):
        rows.append(f"{k * 50_000_000},0,0.003,0,0.004,{q[0]},{q[1]},{q[2]},{q[3]}")
        rows.append(f"{k * 50_000_000},1,0.11,0.002,0,0,0,0,1")
    csv = tmp_path / "extrinsics.csv"
    csv.write_text("\n".join(rows) + "\n")
    t, errs = extrinsic_errors(csv, truth)
    assert np.allclose(t, [0.0, 0.05, 0.1])
    assert np.allclose(errs[0], [[0.5, 0.005]] * 3)
    assert np.allclose(errs[1], [[0.0, 0.002]] * 3, atol=1e-9)


def test_table_reports_the_ratio_of_the_means_not_the_mean_ratio():
    res = [SeedResult(2, 0.010, 0.020, 0.05, 0.002, True), SeedResult(3, 0.030, 0.030, 0.04, 0.001, True)]
    text = format_table(res)
    assert "ratio of the mean ATEs 1.250x" in text       # (2 + 3) / (1 + 3) cm; the mean of the ratios is 1.5x
    assert "median 1.50x, range 1.00-2.00x" in text
    assert format_table(res, markdown=True).splitlines()[0].startswith("| seed |")
