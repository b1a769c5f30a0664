"""eval: alignment (posyaw/se3/sim3/none), ATE and RPE on trajectories with known answers."""
from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.optimize import minimize_scalar
from scipy.spatial.transform import Rotation as Rot

from vins_py_tools.cli import main
from vins_py_tools.eval.align import align_posyaw, rot_z
from vins_py_tools.eval.metrics import evaluate
from vins_py_tools.eval.trajectory import load_trajectory, write_tum


@pytest.fixture(scope="module")
def v1_02_file(groundtruth_dir, tmp_path_factory):
    """Real V1_02 ground truth at 50 Hz (every 4th row: the association is O(N^2), keep tests lean)."""
    t, p, q = load_trajectory(groundtruth_dir / "V1_02_medium.txt")
    path = tmp_path_factory.mktemp("gt") / "V1_02_50hz.tum"
    write_tum(path, t[::4], p[::4], q[::4])
    return path


@pytest.fixture(scope="module")
def v1_02(v1_02_file):
    return load_trajectory(v1_02_file)


def _moved(tmp_path, traj, R, t, name="est.tum"):
    stamps, p, q = traj
    path = tmp_path / name
    write_tum(path, stamps, p @ R.T + t, (Rot.from_matrix(R) * Rot.from_quat(q)).as_quat())
    return path


def test_euroc_csv_and_tum_load_alike(groundtruth_dir):
    t_csv, p_csv, q_csv = load_trajectory(groundtruth_dir / "V1_02_medium.csv")
    t_txt, p_txt, q_txt = load_trajectory(groundtruth_dir / "V1_02_medium.txt")
    assert len(t_csv) == len(t_txt) == 16702
    assert np.max(np.abs(t_csv - t_txt)) < 6e-6          # the .txt prints 5 decimals of seconds
    assert np.max(np.abs(p_csv - p_txt)) < 1e-6
    # csv is w first, txt w last: after loading both are x, y, z, w
    assert np.max(np.abs(np.abs(np.sum(q_csv * q_txt, axis=1)) - 1.0)) < 1e-5


def test_known_yaw_and_translation_gives_zero_after_posyaw_and_se3(tmp_path, v1_02_file, v1_02):
    R, t = rot_z(np.radians(37.0)), np.array([1.5, -2.0, 0.4])
    est = _moved(tmp_path, v1_02, R, t)
    gt = v1_02_file
    for kind in ("posyaw", "se3", "sim3"):
        r = evaluate(gt, est, align=kind)
        assert r["num_matched"] == 4176
        assert r["ate_trans_rmse_m"] < 1e-6, kind
        assert r["ate_rot_rmse_deg"] < 1e-3, kind
    r = evaluate(gt, est, align="posyaw")
    assert r["alignment"]["yaw_deg"] == pytest.approx(-37.0, abs=1e-6)
    # RPE does not see the gauge
    assert all(e["trans_m"]["max"] < 1e-6 for e in r["rpe"])
    # without alignment the error is the displacement the transform gives each point
    p = v1_02[1]
    expected = np.linalg.norm(p @ R.T + t - p, axis=1)
    r = evaluate(gt, est, align="none")
    assert r["ate_trans_rmse_m"] == pytest.approx(np.sqrt(np.mean(expected ** 2)), rel=1e-6)
    assert r["ate_trans_max_m"] == pytest.approx(expected.max(), rel=1e-6)
    assert r["ate_rot_rmse_deg"] == pytest.approx(37.0, abs=1e-3)


def test_tilt_is_absorbed_by_se3_not_posyaw(tmp_path, v1_02_file, v1_02):
    R = Rot.from_euler("zyx", [20.0, 4.0, -3.0], degrees=True).as_matrix()
    est = _moved(tmp_path, v1_02, R, np.array([0.3, 0.2, -0.1]))
    gt = v1_02_file
    assert evaluate(gt, est, align="se3")["ate_trans_rmse_m"] < 1e-6
    posyaw = evaluate(gt, est, align="posyaw")
    assert posyaw["ate_trans_rmse_m"] > 0.05   # 5 deg of tilt over a room-sized path
    assert posyaw["ate_rot_rmse_deg"] == pytest.approx(np.hypot(4.0, 3.0), abs=0.05)


def test_gaussian_noise_gives_sigma_sqrt3(tmp_path, v1_02_file, v1_02):
    sigma = 0.05
    stamps, p, q = v1_02
    noisy = p + np.random.default_rng(7).normal(0.0, sigma, p.shape)
    write_tum(tmp_path / "noisy.tum", stamps, noisy, q)
    for kind in ("none", "posyaw", "se3"):
        r = evaluate(v1_02_file, tmp_path / "noisy.tum", align=kind)
        assert r["ate_trans_rmse_m"] == pytest.approx(sigma * np.sqrt(3.0), rel=0.02), kind
        # |error| is Maxwell distributed: mean 2 sigma sqrt(2/pi), median 1.5382 sigma
        assert r["ate_trans_mean_m"] == pytest.approx(2 * sigma * np.sqrt(2 / np.pi), rel=0.02), kind
        assert r["ate_trans_median_m"] == pytest.approx(1.5382 * sigma, rel=0.03), kind
        assert r["ate_rot_rmse_deg"] < 0.2   # only the alignment's fit to the noise rotates


def test_sim3_recovers_scale(tmp_path, v1_02_file, v1_02):
    stamps, p, q = v1_02
    write_tum(tmp_path / "scaled.tum", stamps, 0.8 * p + 1.0, q)
    r = evaluate(v1_02_file, tmp_path / "scaled.tum", align="sim3")
    assert r["alignment"]["scale"] == pytest.approx(1.25, rel=1e-6)
    assert r["ate_trans_rmse_m"] < 1e-6
    assert r["rpe"][0]["trans_m"]["max"] < 1e-6   # the scale is applied to the relative motion too


def _drift_case(tmp_path):
    """Outward climbing path, estimate with 0.5 deg/s yaw drift: se3 tilts to fit positions."""
    t = np.arange(0.0, 40.0, 0.05)
    p = np.c_[0.5 * t, 0.3 * np.sin(0.5 * t), 0.01 * t ** 2]
    R = Rot.from_euler("z", (0.1 * t)[:, None])
    drift = Rot.from_euler("z", (np.radians(0.5) * t)[:, None])
    write_tum(tmp_path / "gt.tum", t, p, R.as_quat())
    write_tum(tmp_path / "est.tum", t, drift.apply(p - p[0]) + p[0], (drift * R).as_quat())
    return tmp_path / "gt.tum", tmp_path / "est.tum"


def test_yaw_drift_posyaw_below_se3(tmp_path):
    gt, est = _drift_case(tmp_path)
    posyaw, se3 = evaluate(gt, est, align="posyaw"), evaluate(gt, est, align="se3")
    # the orientation error of posyaw is the yaw drift only; se3 adds the tilt it used to fit positions
    assert posyaw["ate_rot_rmse_deg"] < 0.6 * se3["ate_rot_rmse_deg"]
    assert posyaw["ate_rot_rmse_deg"] == pytest.approx(11.5, abs=0.1)
    # positions alone: se3 has more freedom, never worse
    assert se3["ate_trans_rmse_m"] <= posyaw["ate_trans_rmse_m"]
    # the relative error does not depend on the alignment (rigid), and sees the drift
    for a, b in zip(posyaw["rpe"], se3["rpe"]):
        assert a["num_samples"] == b["num_samples"] > 100
        assert a["yaw_deg"]["mean"] == pytest.approx(b["yaw_deg"]["mean"], rel=1e-9)
        assert a["yaw_deg"]["mean"] > 0.5 and a["gravity_deg"]["max"] < 1e-6


def test_posyaw_is_the_least_squares_yaw():
    rng = np.random.default_rng(3)
    g = rng.uniform(-5, 5, (200, 3))
    e = (g - 1.0) @ rot_z(0.7) + rng.normal(0, 0.2, g.shape)

    def cost(yaw):
        R = rot_z(yaw)
        tt = g.mean(0) - R @ e.mean(0)
        return np.sum((g - e @ R.T - tt) ** 2)

    best = minimize_scalar(cost, bounds=(-np.pi, np.pi), method="bounded", options={"xatol": 1e-10})
    res = align_posyaw(e, g)
    assert np.arctan2(res.R[1, 0], res.R[0, 0]) == pytest.approx(best.x, abs=1e-6)
    assert res.R[2, 2] == 1.0 and res.scale == 1.0


def test_rpe_lengths_and_scale_error(tmp_path):
    # 100 m straight at 1 m/s, identity orientation; estimate 1 % too long
    t = np.arange(0.0, 100.0 + 1e-9, 0.1)
    p = np.c_[t, np.zeros_like(t), np.zeros_like(t)]
    q = np.tile([0.0, 0.0, 0.0, 1.0], (len(t), 1))
    write_tum(tmp_path / "gt.tum", t, p, q)
    write_tum(tmp_path / "est.tum", t, 1.01 * p, q)
    r = evaluate(tmp_path / "gt.tum", tmp_path / "est.tum", align="none", rpe_lengths_m=[5.0])
    assert [e["length_m"] for e in r["rpe"]] == [10.0, 20.0, 30.0, 40.0, 50.0, 5.0]
    d = 0.1 * np.arange(len(t))
    for e in r["rpe"]:
        L = e["length_m"]
        # rpg accepts an end within 0.2 L of d + L: near the end the pair is shorter than L
        starts = d[d + L - 100.0 < 0.2 * L - 1e-6]
        assert abs(e["num_samples"] - len(starts)) <= 1
        pair_len = np.minimum(L, 100.0 - starts)
        assert e["trans_m"]["max"] == pytest.approx(0.01 * L, rel=1e-6)
        assert e["trans_perc"]["mean"] == pytest.approx(np.mean(pair_len / L), rel=2e-3)
    # constant yaw rate of the estimate: relative yaw = rate x L / speed
    rate = np.radians(0.2)
    write_tum(tmp_path / "yaw.tum", t, p, Rot.from_euler("z", (rate * t)[:, None]).as_quat())
    r = evaluate(tmp_path / "gt.tum", tmp_path / "yaw.tum", align="none")
    for e in r["rpe"]:
        assert e["yaw_deg"]["max"] == pytest.approx(0.2 * e["length_m"], rel=1e-6)
        assert e["gravity_deg"]["max"] < 1e-9


def test_cli_eval_writes_json_table_and_plots(tmp_path, v1_02_file, v1_02, capsys):
    est = _moved(tmp_path, v1_02, rot_z(np.radians(-12.0)), np.array([0.5, 0.5, 0.0]))
    out = tmp_path / "out"
    assert main(["eval", str(v1_02_file), str(est), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "trans [m]   0.0000" in printed
    result = json.loads((out / "eval.json").read_text())
    assert result["align"] == "posyaw" and result["ate_trans_rmse_m"] < 1e-6
    assert len(result["rpe"]) == 5
    for png in ("trajectory_top.png", "ate_over_time.png", "rpe_boxplot.png"):
        assert (out / png).stat().st_size > 5000
