"""Issue 12.3: online camera-IMU extrinsics (`estimate_extrinsic: true`).

The rendered V1_02 fixture (40 s along EuRoC's V1_02_medium ground truth, synthetic IMU, rendered with the true
EuRoC extrinsics) is run twice through `vins_offline`: with the true extrinsics held constant (the default), and from
extrinsics perturbed by 1 deg and 2 cm per camera (other axes for each camera) with `estimate_extrinsic: true`.
The estimate, written per tracking update into `extrinsics.csv`, must be within 0.2 deg / 5 mm of the truth for
both cameras from 20 s after initialization on, and the posyaw ATE within 1.2x of the run with the true ones.
"""
from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from conftest import require
from vins_py_tools.bench.accuracy import run_offline
from vins_py_tools.eval.metrics import evaluate
from vins_py_tools.paths import default_config, offline_runner

CONFIG = default_config()
# Perturbation per camera: rotation vector direction, angle, translation offset [m].
PERTURB = {0: (np.array([1.0, 2.0, -1.0]), 1.0, np.array([0.02, 0.0, 0.0])),
           1: (np.array([-2.0, 1.0, 1.0]), 1.0, np.array([0.0, -0.0141, 0.0141]))}
SETTLE_S = 20.0


def body_T_cam(text: str, cam: int) -> tuple[np.ndarray, tuple[int, int]]:
    """The 4x4 body_T_cam of camera `cam` in the config text and the span of its list."""
    sec = re.search(rf"(?m)^cam{cam}:\s*$", text)
    assert sec, f"cam{cam} section"
    m = re.compile(r"body_T_cam:\s*\[([^\]]*)\]").search(text, sec.end())
    assert m, f"cam{cam}.body_T_cam"
    return np.array([float(v) for v in m.group(1).split(",")]).reshape(4, 4), m.span(1)


def perturbed(T: np.ndarray, cam: int) -> np.ndarray:
    axis, deg, dp = PERTURB[cam]
    out = T.copy()
    out[:3, :3] = T[:3, :3] @ Rotation.from_rotvec(np.deg2rad(deg) * axis / np.linalg.norm(axis)).as_matrix()
    out[:3, 3] = T[:3, 3] + dp
    return out


def write_config(tmp: Path) -> tuple[Path, dict[int, np.ndarray]]:
    """Config with both extrinsics perturbed and estimate_extrinsic on; returns it and the true T_b_c."""
    text = CONFIG.read_text()
    truth = {}
    for cam in (0, 1):
        T, (a, b) = body_T_cam(text, cam)
        truth[cam] = T
        text = text[:a] + ", ".join(f"{v:.12g}" for v in perturbed(T, cam).ravel()) + text[b:]
    text, n = re.subn(r"(?m)^(\s+estimate_extrinsic:)\s*\S+", r"\g<1> true", text)
    assert n == 1
    out = tmp / "config_ext.yaml"
    out.write_text(text)
    return out, truth


def extrinsic_errors(csv: Path, truth: dict[int, np.ndarray]) -> tuple[np.ndarray, dict[int, np.ndarray]]:
    """Stamps [s] and per camera the (rotation [deg], translation [m]) error of each row of extrinsics.csv."""
    rows = np.loadtxt(csv, delimiter=",", skiprows=1)
    assert rows.ndim == 2 and rows.shape[1] == 9, f"{csv}: stamp_ns,camera,px,py,pz,qx,qy,qz,qw"
    errs = {}
    t = None
    for cam in (0, 1):
        r = rows[rows[:, 1] == cam]
        t = r[:, 0] * 1e-9
        R = Rotation.from_quat(r[:, 5:9])
        rot = np.rad2deg((Rotation.from_matrix(truth[cam][:3, :3]).inv() * R).magnitude())
        errs[cam] = np.stack([rot, np.linalg.norm(r[:, 2:5] - truth[cam][:3, 3], axis=1)], axis=1)
    return t, errs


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
    ref = run_offline(exe, CONFIG, v1_02, tmp_path / "true")
    assert ref.exit_code == 0, ref.log.read_text()[-2000:]
    cfg, truth = write_config(tmp_path)
    est = run_offline(exe, cfg, v1_02, tmp_path / "estimated")
    assert est.exit_code == 0, est.log.read_text()[-2000:]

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
    print(f"posyaw ATE: true extrinsics {100 * ate_ref:.2f} cm, estimated from perturbed {100 * ate_est:.2f} cm "
          f"({ate_est / ate_ref:.2f}x)")
    for c in (0, 1):
        assert worst[c][0] <= 0.2, f"cam{c} rotation {worst[c][0]:.3f} deg"
        assert worst[c][1] <= 0.005, f"cam{c} translation {1000 * worst[c][1]:.1f} mm"
    assert ate_est <= 1.2 * ate_ref
