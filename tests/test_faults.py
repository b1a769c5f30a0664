"""Issue 15, faults in flight, through the whole offline pipeline (tracker on rendered images -> bounded buffer ->
estimator, IMU-rate output): 22 s of the rendered V1_02 fixture rewritten with its IMU removed for 1 s and, later,
its camera images removed for 0.4 s (rosbags rewrites the bag, no ROS needed). The process must finish with exit 0
and complete outputs, report each fault as an event, reset once after the IMU outage and re-initialize, keep
imu_propagate going (marked stale) through the camera outage and resume the window without a reset; each tracked
span is checked against the ground truth. The gtests (vins_estimator fault_test) cover the same faults on the cores,
and the back end starved by a slowed solve.
"""
from __future__ import annotations

import json
import os
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest
from rosbags.rosbag1 import Reader, Writer

from conftest import require
from vins_py_tools.eval.metrics import evaluate
from vins_py_tools.paths import REPO_ROOT, offline_runner

CONFIG = REPO_ROOT / "config" / "euroc" / "euroc_stereo_imu.yaml"
LENGTH_S = 22.0
NO_IMU_S = (6.0, 7.0)      # 5x imu_timeout
NO_CAMERA_S = (14.0, 14.4)  # 2x camera_timeout, well inside max_feature_gap


def rewrite(src: Path, dst: Path) -> int:
    """Copy the first LENGTH_S of `src` without the IMU in NO_IMU_S and the images in NO_CAMERA_S; returns t0 [ns]."""
    with Reader(src) as r, Writer(dst) as w:
        t0 = r.start_time
        out = {c.id: w.add_connection(c.topic, c.msgtype, msgdef=c.msgdef.data, md5sum=c.digest) for c in r.connections}
        for conn, t, raw in r.messages():
            s = (t - t0) * 1e-9
            if s >= LENGTH_S:
                break
            if conn.topic == "/imu0" and NO_IMU_S[0] <= s < NO_IMU_S[1]:
                continue
            if conn.topic.startswith("/cam") and NO_CAMERA_S[0] <= s < NO_CAMERA_S[1]:
                continue
            w.write(out[conn.id], t, raw)
    return t0


def tum_rows(path: Path) -> np.ndarray:
    return np.array([[float(x) for x in line.split()] for line in path.read_text().splitlines()
                     if line.strip() and not line.startswith("#")])


def span_ate(rows: np.ndarray, t0_s: float, begin: float, end: float, gt: Path, tmp: Path) -> tuple[float, int]:
    """Posyaw ATE [m] of the trajectory rows with stamps in [begin, end) s after t0, and their count."""
    t = rows[:, 0] - t0_s
    sel = rows[(t >= begin) & (t < end)]
    path = tmp / f"span_{begin:.1f}_{end:.1f}.tum"
    path.write_text("".join(f"{r[0]:.9f} " + " ".join(f"{v:.9f}" for v in r[1:]) + "\n" for r in sel))
    return float(evaluate(gt, path, align="posyaw")["ate_trans_rmse_m"]), len(sel)


@pytest.fixture(scope="module")
def faulted_run(tmp_path_factory) -> dict:
    fixtures = os.environ.get("VINS_TEST_FIXTURES", "")
    folder = Path(fixtures) / "v1_02_synth"
    require(bool(fixtures) and (folder / "sim.bag").is_file(),
            f"{folder}/sim.bag (scripts/run_tests.sh renders it; set VINS_TEST_FIXTURES)")
    exe = offline_runner()
    require(exe.is_file(), f"{exe} (colcon build of vins_offline)")
    tmp = tmp_path_factory.mktemp("faults")
    t0 = rewrite(folder / "sim.bag", tmp / "faulted.bag")
    env = {k: v for k, v in os.environ.items() if k != "LD_LIBRARY_PATH"}
    r = subprocess.run([str(exe), "--config", str(CONFIG), "--bag", str(tmp / "faulted.bag"), "--output",
                        str(tmp / "out")], capture_output=True, text=True, timeout=600, env=env)
    out = tmp / "out"
    events = [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines() if line.strip()]
    for e in events:
        if e["event"] not in ("init", "standstill", "standstill_end"):
            print(f"  {e['event']} at {(e['stamp_ns'] - t0) * 1e-9:.3f} s: {e['reason']}")
    return {"rc": r.returncode, "stderr": r.stderr, "out": out, "t0": t0, "events": events, "tmp": tmp,
            "gt": folder / "sim.gt.tum", "summary": json.loads((out / "summary.json").read_text())}


def at(run: dict, name: str, begin: float, end: float) -> list[dict]:
    return [e for e in run["events"] if e["event"] == name and begin <= (e["stamp_ns"] - run["t0"]) * 1e-9 < end]


def test_process_survives_both_outages_with_complete_outputs(faulted_run: dict) -> None:
    s = faulted_run["summary"]
    print(f"exit {faulted_run['rc']}; {s['frames']} frames, resets {s['resets']}, imu_outages {s['imu_outages']}, "
          f"imu_outage_frames {s['imu_outage_frames']}, stale_outputs {s['stale_outputs']}, latency max "
          f"{s['latency_max_ms']:.0f} ms, data {s['data_s']:.1f} s")
    assert faulted_run["rc"] == 0, faulted_run["stderr"][-2000:]
    assert s["data_s"] > LENGTH_S - 0.5  # it ran to the end of the input
    assert s["imu_outages"] == 1
    assert 18 <= s["imu_outage_frames"] <= 21  # the 20 frames of the 1 s hole (20 Hz)
    assert s["queue_overflow_frames"] == 0
    for name in ("trajectory.tum", "imu_propagate.tum", "timing_backend.csv", "timing_frontend.csv"):
        assert (faulted_run["out"] / name).stat().st_size > 0, name


def test_imu_outage_drops_frames_resets_once_and_reinitializes(faulted_run: dict) -> None:
    run = faulted_run
    a, b = NO_IMU_S
    rows = tum_rows(run["out"] / "trajectory.tum")
    t = rows[:, 0] - run["t0"] * 1e-9
    back = float(t[t >= b].min())
    ate_before, n_before = span_ate(rows, run["t0"] * 1e-9, 0.0, a, run["gt"], run["tmp"])
    ate_after, n_after = span_ate(rows, run["t0"] * 1e-9, b, NO_CAMERA_S[0], run["gt"], run["tmp"])
    resets = [e for e in run["events"] if e["event"] == "reset"]
    print(f"IMU outage {a}-{b} s: tracking again at {back:.2f} s; ATE posyaw {ate_before * 100:.2f} cm before "
          f"({n_before} poses), {ate_after * 100:.2f} cm after ({n_after} poses); resets: "
          f"{[r['reason'] for r in resets]}")
    # Declared while it lasts (the first frame past imu_timeout = 0.2 s) and ended when the IMU is back.
    assert len(at(run, "imu_outage", a + 0.2, a + 0.3)) == 1, at(run, "imu_outage", 0, LENGTH_S)
    assert len(at(run, "imu_outage_end", b, b + 0.05)) == 1
    assert len(resets) == 1 and "IMU outage" in resets[0]["reason"]
    assert not np.any((t > a) & (t < b))  # nothing published from inside the hole
    assert back < b + 1.0
    imu_prop = tum_rows(run["out"] / "imu_propagate.tum")[:, 0] - run["t0"] * 1e-9
    assert not np.any((imu_prop > a + 0.01) & (imu_prop < b)), "imu_propagate went on without IMU"
    assert ate_before < 0.05
    assert ate_after < 0.05
    assert n_after > 15 * (NO_CAMERA_S[0] - b - 1.0)


def test_camera_outage_keeps_imu_propagate_stale_and_resumes_the_window(faulted_run: dict) -> None:
    run = faulted_run
    a, b = NO_CAMERA_S
    stale = at(run, "stale_output", a, b)
    ended = at(run, "stale_output_end", b, b + 0.1)
    imu_prop = tum_rows(run["out"] / "imu_propagate.tum")[:, 0] - run["t0"] * 1e-9
    during = int(np.sum((imu_prop >= a) & (imu_prop < b)))
    rows = tum_rows(run["out"] / "trajectory.tum")
    # The same world before and after (no reset): one alignment over the whole span from the re-initialization.
    ate_span, n_span = span_ate(rows, run["t0"] * 1e-9, NO_IMU_S[1], LENGTH_S, run["gt"], run["tmp"])
    ate_after, n_after = span_ate(rows, run["t0"] * 1e-9, b, LENGTH_S, run["gt"], run["tmp"])
    print(f"camera outage {a}-{b} s: {during} imu_propagate poses inside it, stale events {len(stale)}, ended "
          f"{len(ended)}; ATE posyaw {ate_span * 100:.2f} cm over {NO_IMU_S[1]}-{LENGTH_S} s ({n_span} poses), "
          f"{ate_after * 100:.2f} cm after the outage ({n_after} poses)")
    assert len(stale) == 1, stale
    assert "covariance grows" in stale[0]["reason"]
    assert len(ended) == 1, ended
    assert during >= 0.9 * 200 * (b - a)  # the IMU-rate output went on (200 Hz)
    assert not at(run, "reset", a, LENGTH_S)
    t = rows[:, 0] - run["t0"] * 1e-9
    first_back = float(t[t >= b].min())
    # The first frame back (20 Hz) is tracked on the 0.45 s IMU interval: the window resumed, no re-initialization.
    assert first_back < b + 0.06, f"first tracked pose after the outage at {first_back:.3f} s"
    assert ate_span < 0.05
    assert ate_after < 0.05
    assert n_after > 15 * (LENGTH_S - b - 0.5)


# The ROS pipeline (nodelets, rosbag play at rate 1) on the real static EuRoC excerpt (micro.bag, 4.2 s) with its
# images removed 0.9-1.2 s and its IMU 1.6-2.6 s: live, the frames keep coming during the IMU outage, so the buffer
# declares it (event imu_outage) rather than finding the hole afterwards as vins_offline does.
MICRO_NO_CAMERA_S = (0.9, 1.2)
MICRO_NO_IMU_S = (1.6, 2.6)


def test_ros_pipeline_survives_camera_and_imu_outages(tmp_path: Path) -> None:
    from test_launch_outputs import micro_bag, roslaunch

    global NO_IMU_S, NO_CAMERA_S, LENGTH_S
    saved = NO_IMU_S, NO_CAMERA_S, LENGTH_S
    NO_IMU_S, NO_CAMERA_S, LENGTH_S = MICRO_NO_IMU_S, MICRO_NO_CAMERA_S, 1e9
    try:
        t0 = rewrite(micro_bag(), tmp_path / "faulted.bag")
    finally:
        NO_IMU_S, NO_CAMERA_S, LENGTH_S = saved
    out = tmp_path / "out"
    code, log = roslaunch(tmp_path, tmp_path / "faulted.bag", out)
    events = [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines() if line.strip()]
    rel = lambda e: (e["stamp_ns"] - t0) * 1e-9  # noqa: E731
    for e in events:
        print(f"  {e['event']} at {rel(e):.3f} s: {e['reason']}")
    s = json.loads((out / "summary.json").read_text())
    rows = tum_rows(out / "trajectory.tum")
    t = rows[:, 0] - t0 * 1e-9
    after = rows[t >= MICRO_NO_IMU_S[1]]
    drift = float(np.linalg.norm(after[:, 1:4] - after[0, 1:4], axis=1).max()) if len(after) else float("nan")
    print(f"roslaunch exit {code}; frames {s['frames']}, resets {s['resets']}, imu_outage_frames "
          f"{s['imu_outage_frames']}, stale_outputs {s['stale_outputs']}; {len(after)} poses after the IMU returned "
          f"(first at {float(t[t >= MICRO_NO_IMU_S[1]].min()) if len(after) else float('nan'):.2f} s), static "
          f"drift {drift * 100:.2f} cm")
    # The player ends the launch when the bag is over (a required node); any other death is a failure.
    died = [m for m in re.findall(r"process \[([^\]]+)\] has died", log) if not m.startswith("player")]
    assert code == 0 and not died, log[-3000:]
    names = [e["event"] for e in events]
    assert "imu_outage" in names and "imu_outage_end" in names
    assert [e for e in events if e["event"] == "reset" and "IMU outage" in e["reason"]]
    assert s["resets"] == 1
    assert s["imu_outage_frames"] >= 15  # 20 frames of the 1 s hole (rosbag play may clip the first ones)
    assert [e for e in events if e["event"] == "stale_output" and MICRO_NO_CAMERA_S[0] <= rel(e) < 1.3]
    assert len(after) >= 10, "no re-initialization after the IMU returned"
    assert drift < 0.03  # the excerpt is static: the re-initialized estimate holds still


def test_ros_pipeline_overloaded_drops_oldest_frames_and_survives(tmp_path: Path) -> None:
    """The rendered V1_02 bag played 8x faster than real time (160 stereo pairs/s: no back end keeps up): the
    estimator's queue drops its oldest frames, latency stays bounded by the queue, no IMU sample is lost, tracking
    goes on (before the gate's full-queue release the tracker stalled here) and no node dies."""
    from test_launch_outputs import roslaunch

    fixtures = os.environ.get("VINS_TEST_FIXTURES", "")
    bag = Path(fixtures) / "v1_02_synth" / "sim.bag"
    require(bool(fixtures) and bag.is_file(), f"{bag} (scripts/run_tests.sh renders it; set VINS_TEST_FIXTURES)")
    out = tmp_path / "out"
    code, log = roslaunch(tmp_path, bag, out, rate=8)
    s = json.loads((out / "summary.json").read_text())
    events = [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines() if line.strip()]
    overflow = [e for e in events if e["event"] == "queue_overflow"]
    lines = (out / "timing_backend.csv").read_text().splitlines()[1:]
    worst_update = max(float(x.split(",")[4]) for x in lines)  # total_ms
    bound = (10 + 2) * worst_update  # estimator.max_queued_frames 10, one in progress, one publishing
    died = [m for m in re.findall(r"process \[([^\]]+)\] has died", log) if not m.startswith("player")]
    print(f"rate 8: exit {code}, frames {s['frames']}, queue_overflow_frames {s['queue_overflow_frames']} "
          f"({len(overflow)} events), dropped_imu {s['dropped_imu']}, latency max {s['latency_max_ms']:.0f} ms "
          f"(bound {bound:.0f} ms from the slowest update {worst_update:.0f} ms), resets {s['resets']}")
    assert code == 0 and not died, log[-3000:]
    assert s["queue_overflow_frames"] > 0
    assert len(overflow) == s["queue_overflow_frames"]
    assert s["dropped_imu"] == 0
    assert s["frames"] > 60  # of 801 (128-207 measured; the stalled tracker gave 25)
    assert s["latency_max_ms"] < bound
