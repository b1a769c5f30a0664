"""vins_offline (issue 6 "Offline runner", "Bad input"): determinism and the refusal of bad inputs before any work.

Runs the installed binary (colcon build of vins_offline) on the real EuRoC excerpt (95 stereo pairs, static MAV)
and on small hand-made bags.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from rosbags.rosbag1 import Writer
from rosbags.typesys import Stores, get_typestore

from conftest import require
from vins_py_tools.paths import REPO_ROOT, offline_runner

CONFIG = REPO_ROOT / "config" / "euroc" / "euroc_stereo_imu.yaml"
TS = get_typestore(Stores.ROS1_NOETIC)
T = TS.types


@pytest.fixture(scope="module")
def vins_offline() -> Path:
    exe = offline_runner()
    require(exe.is_file(), f"{exe} (colcon build of vins_offline)")
    return exe


def run(exe: Path, *args: str, timeout: float = 600) -> subprocess.CompletedProcess:
    # The installed binary finds its libraries by RPATH: no install/setup.bash needed.
    env = {k: v for k, v in os.environ.items() if k != "LD_LIBRARY_PATH"}
    return subprocess.run([str(exe), "--config", str(CONFIG), *args], capture_output=True, text=True,
                          timeout=timeout, env=env)


def header(stamp_ns: int, frame: str):
    stamp = T["builtin_interfaces/msg/Time"](sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9)
    return T["std_msgs/msg/Header"](seq=0, stamp=stamp, frame_id=frame)


def image(stamp_ns: int, w: int = 752, h: int = 480):
    rng = np.random.default_rng(stamp_ns % 1000)
    data = rng.integers(0, 255, size=w * h, dtype=np.uint8)
    return T["sensor_msgs/msg/Image"](header=header(stamp_ns, "cam"), height=h, width=w, encoding="mono8",
                                       is_bigendian=0, step=w, data=data)


def imu(stamp_ns: int):
    v3 = T["geometry_msgs/msg/Vector3"]
    q = T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)
    cov = np.zeros(9)
    return T["sensor_msgs/msg/Imu"](header=header(stamp_ns, "imu0"), orientation=q,
                                     orientation_covariance=np.r_[-1.0, np.zeros(8)],
                                     angular_velocity=v3(x=0.0, y=0.0, z=0.0), angular_velocity_covariance=cov,
                                     linear_acceleration=v3(x=0.0, y=0.0, z=9.81),
                                     linear_acceleration_covariance=cov)


def write_bag(path: Path, topics: dict[str, list]) -> Path:
    """topics: name -> list of (stamp_ns, msg, msgtype)."""
    with Writer(path) as w:
        conns = {}
        for name, msgs in topics.items():
            if msgs:
                conns[name] = w.add_connection(name, msgs[0][2], typestore=TS)
        for name, stamp, msg, mtype in sorted(((n, s, m, t) for n, ms in topics.items() for s, m, t in ms),
                                              key=lambda r: r[1]):
            w.write(conns[name], stamp, TS.serialize_ros1(msg, mtype))
    return path


def small_bag(path: Path, cams=("/cam0/image_raw", "/cam1/image_raw"), with_imu=True, size=(752, 480)) -> Path:
    t0 = 1_000_000_000_000
    topics: dict[str, list] = {}
    for c in cams:
        topics[c] = [(t0 + k * 50_000_000, image(t0 + k * 50_000_000, *size), "sensor_msgs/msg/Image")
                     for k in range(3)]
    if with_imu:
        topics["/imu0"] = [(t0 + k * 5_000_000, imu(t0 + k * 5_000_000), "sensor_msgs/msg/Imu") for k in range(30)]
    return write_bag(path, topics)


# --------------------------------------------------------------------------------------------- determinism
def test_same_input_gives_the_same_trajectory(vins_offline: Path, euroc_micro: Path, tmp_path: Path) -> None:
    outs = []
    for k in range(2):
        out = tmp_path / f"run{k}"
        r = run(vins_offline, "--asl", str(euroc_micro), "--output", str(out))
        assert r.returncode == 0, r.stderr
        outs.append(out)
    traj = [(o / "trajectory.tum").read_text() for o in outs]
    n = len(traj[0].splitlines())
    # The static excerpt initializes early: most of its 95 frames must produce a pose, or the check is vacuous.
    assert n >= 50, f"only {n} poses in {outs[0]}/trajectory.tum"
    assert traj[0] == traj[1], "two runs on the same input gave different trajectories"
    assert (outs[0] / "imu_propagate.tum").read_text() == (outs[1] / "imu_propagate.tum").read_text()
    for name in ("timing_frontend.csv", "timing_backend.csv", "init_log.jsonl", "events.jsonl", "summary.json",
                 "config_used.yaml"):
        assert (outs[0] / name).is_file(), name
    fe = (outs[0] / "timing_frontend.csv").read_text().splitlines()
    assert len(fe) == 96, f"{len(fe) - 1} front-end timing rows for 95 stereo pairs"
    print(f"determinism: {n} identical poses in two runs")


def test_rate_paces_the_input_by_its_stamps_and_keeps_the_results(vins_offline: Path, euroc_micro: Path,
                                                                   tmp_path: Path) -> None:
    """--rate R hands each message on at its stamp's place in the input over R (rosbag play -r R): the run lasts
    the data's span over R, and the outputs are those of the unpaced run (bench timing measures live-input CPU so)."""
    outs, walls = [], []
    for k, extra in enumerate(([], ["--rate", "2"])):
        out = tmp_path / f"run{k}"
        r = run(vins_offline, "--asl", str(euroc_micro), "--output", str(out), *extra)
        assert r.returncode == 0, r.stderr
        outs.append(out)
        walls.append(json.loads((out / "summary.json").read_text())["wall_s"])
    span_s = json.loads((outs[0] / "summary.json").read_text())["data_s"]   # the stamps fed, first to last
    assert span_s > 4.0
    print(f"--rate 2: wall {walls[1]:.2f} s for {span_s:.2f} s of data (unpaced {walls[0]:.2f} s)")
    assert walls[1] >= 0.95 * span_s / 2 and walls[1] > walls[0]   # unpaced: ~1.3 s
    assert walls[1] < span_s / 2 + 5.0   # paced, not stalled
    assert (outs[0] / "trajectory.tum").read_text() == (outs[1] / "trajectory.tum").read_text()
    assert (outs[0] / "imu_propagate.tum").read_text() == (outs[1] / "imu_propagate.tum").read_text()


@pytest.mark.parametrize("rate", ["0", "-1", "fast", "nan"])
def test_bad_rate_is_refused(vins_offline: Path, euroc_micro: Path, tmp_path: Path, rate: str) -> None:
    out = tmp_path / "out"
    r = run(vins_offline, "--asl", str(euroc_micro), "--output", str(out), "--rate", rate)
    assert r.returncode == 2 and f"--rate needs a positive number, got {rate}" in r.stderr, r.stderr
    assert not (out / "trajectory.tum").exists()


# --------------------------------------------------------------------------------------------- bad input
def assert_refused(r: subprocess.CompletedProcess, out: Path, *needles: str) -> None:
    assert r.returncode != 0, f"accepted bad input:\n{r.stderr}"
    for n in needles:
        assert n in r.stderr, f"error does not name {n!r}:\n{r.stderr}"
    assert not (out / "trajectory.tum").exists(), "outputs were written before the input was checked"
    assert "Traceback" not in r.stderr and "terminate called" not in r.stderr


def test_bag_missing_a_topic_is_refused_naming_it(vins_offline: Path, tmp_path: Path) -> None:
    bag = small_bag(tmp_path / "no_cam1.bag", cams=("/cam0/image_raw",))
    out = tmp_path / "out"
    assert_refused(run(vins_offline, "--bag", str(bag), "--output", str(out)), out, "/cam1/image_raw")


def test_bag_without_imu_is_refused_naming_the_topic(vins_offline: Path, tmp_path: Path) -> None:
    bag = small_bag(tmp_path / "no_imu.bag", with_imu=False)
    out = tmp_path / "out"
    assert_refused(run(vins_offline, "--bag", str(bag), "--output", str(out)), out, "/imu0")


def test_empty_bag_is_refused(vins_offline: Path, tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "empty.bag", {})
    out = tmp_path / "out"
    assert_refused(run(vins_offline, "--bag", str(bag), "--output", str(out)), out, "empty", str(bag))


def test_corrupt_bag_is_refused(vins_offline: Path, tmp_path: Path) -> None:
    good = small_bag(tmp_path / "good.bag")
    data = good.read_bytes()
    truncated = tmp_path / "truncated.bag"
    truncated.write_bytes(data[: len(data) // 2])
    garbage = tmp_path / "garbage.bag"
    garbage.write_bytes(b"this is not a bag\n" * 100)
    for bag in (truncated, garbage):
        out = tmp_path / f"out_{bag.stem}"
        assert_refused(run(vins_offline, "--bag", str(bag), "--output", str(out)), out, str(bag))


def test_images_of_another_size_are_refused(vins_offline: Path, tmp_path: Path) -> None:
    bag = small_bag(tmp_path / "small_images.bag", size=(640, 480))
    out = tmp_path / "out"
    assert_refused(run(vins_offline, "--bag", str(bag), "--output", str(out)), out, "640x480", "752x480",
                   "/cam0/image_raw")


def test_asl_folder_without_imu_is_refused(vins_offline: Path, euroc_micro: Path, tmp_path: Path) -> None:
    asl = tmp_path / "asl" / "mav0"
    for cam in ("cam0", "cam1"):
        (asl / cam).mkdir(parents=True)
        shutil.copy(euroc_micro / "mav0" / cam / "data.csv", asl / cam / "data.csv")
        os.symlink(euroc_micro / "mav0" / cam / "data", asl / cam / "data")
    out = tmp_path / "out"
    assert_refused(run(vins_offline, "--asl", str(asl.parent), "--output", str(out)), out, "imu0/data.csv")


def test_missing_input_and_bad_arguments_are_refused(vins_offline: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    assert_refused(run(vins_offline, "--bag", str(tmp_path / "nope.bag"), "--output", str(out)), out, "nope.bag")
    assert_refused(run(vins_offline, "--asl", str(tmp_path / "nofolder"), "--output", str(out)), out, "nofolder")
    r = run(vins_offline, "--output", str(out))
    assert r.returncode != 0 and "--asl" in r.stderr


# --------------------------------------------------------------------------------------------- offline vs ROS
def test_offline_runner_matches_nodelet_pipeline_on_embedded_default(embedded_default_run, tmp_path: Path) -> None:
    """Issue 6: on the embedded default (hover_then_fly, seed 1, the main job's input) the offline runner's posyaw
    ATE differs from the nodelet pipeline's at rate 1 by less than 1 cm. The sequence is rendered once into
    results/sim_cache (shared with `vins-tools demo`); the offline run is the session's (conftest.py)."""
    from vins_py_tools import demo
    from vins_py_tools.eval.metrics import evaluate

    require(Path("/usr/bin/roslaunch").is_file(), "/usr/bin/roslaunch (Debian ROS)")
    launch = REPO_ROOT / "launch" / "vins_stereo_bag.launch"
    demo.check_ros(launch)
    inputs, offline_dir = embedded_default_run
    sup = demo.Supervisor()
    port = demo.free_port()
    try:
        demo.run_pipeline(sup, demo.ros_command(launch, inputs.bag, 1.0, CONFIG, tmp_path / "ros", port),
                          tmp_path / "ros", demo.ros_env(tmp_path / "ros_home", port), 600.0, "roslaunch")
    finally:
        assert sup.shutdown() == []
    ate = {k: evaluate(inputs.gt, d / "trajectory.tum", align="posyaw")
           for k, d in (("offline", offline_dir), ("ros", tmp_path / "ros"))}
    a_off, a_ros = ate["offline"]["ate_trans_rmse_m"], ate["ros"]["ate_trans_rmse_m"]
    print(f"embedded default: ATE posyaw offline {a_off:.4f} m, ROS pipeline {a_ros:.4f} m, "
          f"difference {abs(a_off - a_ros) * 100:.2f} cm")
    # both runs must cover the sequence, or a short run could agree by accident
    for k, ev in ate.items():
        assert ev["matched_gt_length_m"] > 0.9 * ev["gt_length_m"], f"{k}: only part of the sequence estimated"
    assert a_off < 0.10 and a_ros < 0.10
    assert abs(a_off - a_ros) < 0.01
