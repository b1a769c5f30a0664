"""vins-tools report: on a synthetic run folder (estimate = ground truth moved by a known yaw and translation plus
1 cm noise per axis) the report holds the expected ATE and timing and writes the PNG plots."""
from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from vins_py_tools import cli, cpu_monitor
from vins_py_tools.run_io import BACKEND_COLUMNS, FRONTEND_COLUMNS

SIGMA = 0.01
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def write_tum(path, t, p, q):
    with open(path, "w") as fh:
        for k in range(len(t)):
            fh.write(f"{t[k]:.9f} " + " ".join(f"{v:.9f}" for v in (*p[k], *q[k])) + "\n")


def make_run(tmp_path):
    rng = np.random.default_rng(3)
    t = 1000.0 + np.arange(600) * 0.05                       # 30 s at 20 Hz
    a = 2 * np.pi * (t - t[0]) / 15.0
    p_gt = np.c_[2 * np.cos(a), 2 * np.sin(a), 1.0 + 0.3 * np.sin(2 * a)]
    R_gt = Rotation.from_euler("z", (a + np.pi / 2)[:, None])
    write_tum(tmp_path / "gt.tum", t, p_gt, R_gt.as_quat())
    # estimate in a world frame rotated by 30 deg yaw and shifted (the VIO gauge), plus noise
    R_off = Rotation.from_euler("z", 30, degrees=True)
    p_est = R_off.apply(p_gt) + np.array([0.5, -1.0, 0.2]) + rng.normal(0, SIGMA, p_gt.shape)
    run = tmp_path / "run"
    run.mkdir()
    write_tum(run / "trajectory.tum", t, p_est, (R_off * R_gt).as_quat())
    t_imu = 1000.0 + np.arange(6000) * 0.005                 # 200 Hz
    write_tum(run / "imu_propagate.tum", t_imu, np.zeros((6000, 3)), np.tile([0, 0, 0, 1.0], (6000, 1)))
    stamps = (t * 1e9).astype(np.int64)
    fe_total = rng.uniform(3, 6, len(t))
    with open(run / "timing_frontend.csv", "w") as fh:
        fh.write(",".join(FRONTEND_COLUMNS) + "\n")
        for k, s in enumerate(stamps):
            fh.write(f"{s},0.1,1.5,1.2,{2.0 if k % 2 == 0 else 0.0},0.4,{fe_total[k]:.4f},{int(k % 2 == 0)},190,160\n")
    with open(run / "timing_backend.csv", "w") as fh:
        fh.write(",".join(BACKEND_COLUMNS) + "\n")
        for s in stamps[::2]:
            fh.write(f"{s},0.02,6.0,2.0,8.5,1,250\n")
    (run / "init_log.jsonl").write_text(
        json.dumps({"stamp_ns": int(stamps[0]), "t_since_first_s": 0.0, "result": "waiting",
                    "reason": "window not full", "num_features": 150}) + "\n" +
        json.dumps({"stamp_ns": int(stamps[10]), "t_since_first_s": 0.5, "result": "success", "reason": "",
                    "num_features": 180, "parallax_px": 3.0, "pnp_inliers": 160, "gravity_error": 0.02}) + "\n")
    (run / "events.jsonl").write_text(json.dumps({"stamp_ns": int(stamps[300]), "event": "reset",
                                                  "reason": "too few features"}) + "\n")
    (run / "summary.json").write_text(json.dumps({"frames": 600, "keyframes": 300, "resets": 1}))
    rows = []
    for k in range(60):  # 30 s at 2 Hz, two processes
        rows.append((k * 0.5, 101, "nodelet_manager", 80.0 + (k % 3), 120.0, k * 0.4))
        rows.append((k * 0.5, 102, "rosbag", 10.0, 40.0, k * 0.05))
    cpu_monitor.write_csv(run / "cpu_usage.csv", rows)
    return tmp_path / "gt.tum", run


def test_report_numbers_and_plots(tmp_path, capsys):
    gt, run = make_run(tmp_path)
    out = tmp_path / "report"
    assert cli.main(["report", str(run), "--gt", str(gt), "--out", str(out)]) == 0
    assert "ATE posyaw" in capsys.readouterr().out
    for name in ("trajectory_top.png", "error_over_time.png", "cpu_usage.png", "init/init_report.png"):
        data = (out / name).read_bytes()
        assert data[:8] == PNG_MAGIC and len(data) > 10_000, name
    s = json.loads((out / "report.json").read_text())
    expected = SIGMA * np.sqrt(3)          # 3-axis noise RMSE after an exact gauge removal
    assert s["ate_posyaw_m"] == pytest.approx(expected, rel=0.1)
    assert s["ate_se3_m"] == pytest.approx(expected, rel=0.1)
    assert s["init_time_s"] == 0.5
    assert s["events"] == {"reset": 1}
    assert s["imu_propagate_hz"] == pytest.approx(200.0, rel=1e-6)
    assert s["trajectory_hz"] == pytest.approx(20.0, rel=1e-6)
    assert s["data_seconds"] == pytest.approx(30.0, abs=1e-6)
    fe = {r["module"]: r for r in s["timing"]["frontend"]}
    assert fe["Feature detection"]["rate_hz"] == pytest.approx(10.0)
    be = {r["module"]: r for r in s["timing"]["backend"]}
    assert be["Local BA"]["mean_ms"] == pytest.approx(6.0)
    assert s["cpu"]["nodelet_manager"]["mean_percent"] == pytest.approx(81.0, abs=0.05)
    assert s["cpu_seconds_total"] == pytest.approx(59 * 0.45)
    md = (out / "report.md").read_text()
    assert "| Back-end total | 8.50 | 8.50 | 8.50 | 10.0 | 300 |" in md
    assert "![trajectory](trajectory_top.png)" in md and "1 reset" in md


def test_report_without_trajectory_is_a_clear_error(tmp_path, capsys):
    gt, run = make_run(tmp_path)
    (run / "trajectory.tum").unlink()
    assert cli.main(["report", str(run), "--gt", str(gt), "--out", str(tmp_path / "r")]) == 2
    assert "trajectory.tum: no such file" in capsys.readouterr().err


def test_report_warns_when_back_end_fell_behind(tmp_path):
    """Back end covering 15 of 30 s of tracked frames (the bag ended with a backlog): said, with the numbers."""
    from vins_py_tools.report import make_report

    gt, run = make_run(tmp_path)
    assert "warning" not in make_report(run, gt, tmp_path / "r1")
    lines = (run / "timing_backend.csv").read_text().splitlines()
    (run / "timing_backend.csv").write_text("\n".join(lines[: 1 + 150]) + "\n")
    s = make_report(run, gt, tmp_path / "r2")
    assert s["warning"] == ("the back end processed only 15.0 s of the 30.0 s of tracked frames: it fell behind "
                            "real time and the input ended first")
    assert "**Warning:**" in (tmp_path / "r2" / "report.md").read_text()


def test_static_run_reports_drift_not_rotation_error(tmp_path):
    """A static run: posyaw's yaw is undefined, so the report gives the drift from the first pose instead, with the
    numbers put in (2 cm step in x at the end, 0.5 deg yaw, ground truth still within 2 mm)."""
    from vins_py_tools.report import make_report

    rng = np.random.default_rng(5)
    t = 500.0 + np.arange(100) * 0.05
    p_gt = np.array([1.0, 2.0, 0.1]) + rng.normal(0, 0.0005, (100, 3))
    write_tum(tmp_path / "gt.tum", t, p_gt, np.tile([0, 0, 0, 1.0], (100, 1)))
    p_est = np.zeros((100, 3))
    p_est[-1, 0] = 0.02
    yaw = np.zeros(100)
    yaw[50:] = 0.5
    run = tmp_path / "run"
    run.mkdir()
    write_tum(run / "trajectory.tum", t, p_est, Rotation.from_euler("z", yaw[:, None], degrees=True).as_quat())
    s = make_report(run, tmp_path / "gt.tum", tmp_path / "out")
    assert s["static"] is True
    assert s["drift_pos_m"] == pytest.approx(0.02, abs=1e-6)
    assert s["drift_rot_deg"] == pytest.approx(0.5, abs=1e-4)
    assert s["gt_motion_m"] < 0.004
    assert "Static run" in (tmp_path / "out" / "report.md").read_text()
    # a moving run is not static
    (tmp_path / "moving").mkdir()
    gt, run2 = make_run(tmp_path / "moving")
    assert make_report(run2, gt, tmp_path / "out2")["static"] is False


def test_cpu_csv_process_relabelled_is_counted_once(tmp_path):
    """A process whose label changes for one sample (an exiting node's command line read short) keeps one label and
    its CPU seconds are counted once (they were doubled: 1.39 instead of 0.73 CPU s per s in a demo run)."""
    rows = [(k * 0.5, 7, "vins_manager", 60.0, 10.0, 0.3 * k) for k in range(10)]
    rows.append((5.0, 7, "nodelet", 2.0, 10.0, 3.0))
    rows += [(k * 0.5, 8, "player", 4.0, 10.0, 0.02 * k) for k in range(11)]
    cpu_monitor.write_csv(tmp_path / "cpu.csv", rows)
    s = cpu_monitor.read_csv(tmp_path / "cpu.csv")
    assert set(s.cpu) == {"vins_manager", "player"}
    assert s.cpu_seconds["vins_manager"] == pytest.approx(3.0)
    assert sum(s.cpu_seconds.values()) == pytest.approx(3.0 + 0.2)
    assert len(s.cpu["vins_manager"]) == 11
