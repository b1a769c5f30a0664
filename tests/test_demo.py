"""vins-tools demo: leaves no process behind when interrupted (Ctrl-C, SIGTERM), also processes that ignore SIGINT
or started their own session (as roslaunch's nodes do); names what is missing instead of faking a run; the
offline path end to end with a fake runner that writes a run folder."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import psutil
import pytest

# A fake pipeline: a parent that ignores SIGINT and a grandchild in its own session that ignores SIGINT and SIGTERM.
FAKE_RUNNER = textwrap.dedent("""\
    #!{python}
    import os, signal, subprocess, sys, time
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    child = subprocess.Popen([sys.executable, "-c",
        "import signal, time\\n"
        "signal.signal(signal.SIGINT, signal.SIG_IGN)\\n"
        "signal.signal(signal.SIGTERM, signal.SIG_IGN)\\n"
        "time.sleep(600)"], start_new_session=True)
    with open(os.environ["FAKE_PIDS"], "w") as fh:
        fh.write(f"{{os.getpid()}} {{child.pid}}\\n")
    time.sleep(600)
    """)


def make_asl(root: Path) -> Path:
    for cam in ("cam0", "cam1"):
        (root / "mav0" / cam).mkdir(parents=True)
        (root / "mav0" / cam / "data.csv").write_text("#timestamp [ns],filename\n")
    return root


def alive(pid: int) -> bool:
    try:
        return psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


@pytest.mark.parametrize("how", ["python SIGINT", "python SIGTERM", "run_demo.sh Ctrl-C to the group"])
def test_interrupt_leaves_no_process(tmp_path, repo_root, how):
    runner = tmp_path / "fake_runner"
    runner.write_text(FAKE_RUNNER.format(python=sys.executable))
    runner.chmod(0o755)
    pids_file = tmp_path / "pids"
    env = dict(os.environ, FAKE_PIDS=str(pids_file), VINS_DEMO_GRACE_S="1", VINS_DEMO_SKIP_SETUP="1")
    script = how.startswith("run_demo.sh")
    head = ["bash", str(repo_root / "scripts" / "run_demo.sh")] if script else [sys.executable, "-m",
                                                                               "vins_py_tools.cli", "demo"]
    demo = subprocess.Popen(head + ["--offline", "--runner", str(runner), "--asl", str(make_asl(tmp_path / "asl")),
                             "--out", str(tmp_path / "out"), "--cache", str(tmp_path / "cache")],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True)
    try:
        deadline = time.monotonic() + 30
        while not (pids_file.is_file() and pids_file.read_text().endswith("\n")):
            assert demo.poll() is None, demo.stdout.read()
            assert time.monotonic() < deadline, "fake runner never started"
            time.sleep(0.1)
        pids = [int(x) for x in pids_file.read_text().split()]
        assert all(alive(p) for p in pids)
        time.sleep(1.2)  # at least two CPU samples
        t0 = time.monotonic()
        if script:   # a terminal's Ctrl-C: SIGINT to the whole foreground process group
            os.killpg(demo.pid, signal.SIGINT)
        else:
            demo.send_signal(signal.SIGTERM if "SIGTERM" in how else signal.SIGINT)
        out, _ = demo.communicate(timeout=30)
        elapsed = time.monotonic() - t0
    finally:
        if demo.poll() is None:
            demo.kill()
    assert demo.returncode == 130, out
    assert "interrupted" in out
    time.sleep(0.2)
    assert [p for p in pids if alive(p)] == [], out
    # grace 1 s + SIGTERM 3 s before SIGKILL: bounded, no hang
    assert elapsed < 10.0
    # the CPU samples were written on the way out, with both processes labelled
    rows = (tmp_path / "out" / "run" / "cpu_usage.csv").read_text().splitlines()
    assert rows[0] == "t_s,pid,label,cpu_percent,rss_mb,cpu_seconds"
    seen = {int(r.split(",")[1]) for r in rows[1:]}
    assert set(pids) <= seen


def test_missing_pipeline_is_named(tmp_path, capsys):
    from vins_py_tools import cli

    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "report.md").write_text("stale report of an earlier run")
    handler = signal.getsignal(signal.SIGTERM)
    assert cli.main(["demo", "--launch", str(tmp_path / "no.launch"), "--out", str(tmp_path / "out"),
                     "--cache", str(tmp_path / "cache")]) == 3
    err = capsys.readouterr().err
    assert f"launch file {tmp_path / 'no.launch'}" in err and "nothing was evaluated" in err
    assert not (tmp_path / "out" / "report.md").exists()          # no stale report beside a failed run
    assert signal.getsignal(signal.SIGTERM) is handler             # handlers restored
    assert cli.main(["demo", "--offline", "--runner", str(tmp_path / "vins_offline"),
                     "--out", str(tmp_path / "out")]) == 3
    assert f"offline runner {tmp_path / 'vins_offline'} is not built yet" in capsys.readouterr().err


def test_offline_run_end_to_end_with_fake_runner(tmp_path, capsys):
    """The demo's wiring: arguments handed to the runner, report and summary from what the runner wrote."""
    gt = tmp_path / "gt.tum"
    t = 100.0 + np.arange(200) * 0.05
    p = np.c_[np.cos(t / 3), np.sin(t / 3), 0.1 * t]
    with open(gt, "w") as fh:
        for k in range(len(t)):
            fh.write(f"{t[k]:.6f} {p[k, 0]:.6f} {p[k, 1]:.6f} {p[k, 2]:.6f} 0 0 0 1\n")
    runner = tmp_path / "fake_offline"
    # writes the estimate = ground truth shifted by 2 cm in x (posyaw removes it) and a minimal init log
    runner.write_text(textwrap.dedent(f"""\
        #!{sys.executable}
        import json, sys
        a = sys.argv
        out = a[a.index("--output") + 1]
        assert a[a.index("--asl") + 1].endswith("asl"), a
        lines = open({str(gt)!r}).read().splitlines()
        with open(out + "/trajectory.tum", "w") as fh:
            for l in lines:
                f = l.split(); f[1] = str(float(f[1]) + 0.02); fh.write(" ".join(f) + "\\n")
        with open(out + "/init_log.jsonl", "w") as fh:
            fh.write(json.dumps(dict(stamp_ns=1, t_since_first_s=0.35, result="success", reason="")) + "\\n")
        with open(out + "/timing_frontend.csv", "w") as fh:
            fh.write("stamp_ns,prediction_ms,tracking_ms,stereo_ms,detection_ms,ransac_ms,total_ms,detected,"
                     "num_features,num_stereo\\n")
            for k in range(200):
                fh.write(f"{{100_000_000_000 + k * 50_000_000}},0.1,2,1,{{4 if k % 2 == 0 else 0}},0.5,{{7.6 if k % 2 == 0 else 3.6}},"
                         f"{{int(k % 2 == 0)}},190,160\\n")
        print("fake offline runner done")
        """))
    runner.chmod(0o755)
    from vins_py_tools import cli

    code = cli.main(["demo", "--offline", "--runner", str(runner), "--asl", str(make_asl(tmp_path / "asl")),
                     "--gt", str(gt), "--out", str(tmp_path / "out"), "--cache", str(tmp_path / "cache")])
    r = capsys.readouterr()
    assert code == 0, r.out + r.err
    assert "ATE RMSE     posyaw 0.000 m   se3 0.000 m" in r.out
    assert "Init         0.35 s after the first frame" in r.out
    table = {l.split()[0] + " " + l.split()[1]: l.split()[2:] for l in r.out.splitlines()
             if l.startswith("  ") and len(l.split()) > 6}
    assert table["Feature detection"][:4] == ["4.00", "4.00", "4.00", "10.0"]
    assert table["Front-end total"][:4] == ["5.60", "5.60", "7.60", "20.0"]
    s = json.loads((tmp_path / "out" / "report.json").read_text())
    assert s["ate_posyaw_m"] < 1e-5 and s["num_matched"] == 200
    assert (tmp_path / "out" / "trajectory_top.png").stat().st_size > 10_000
    assert "fake offline runner done" in (tmp_path / "out" / "run" / "pipeline.log").read_text()


FAKE_LAUNCH = """<launch>
  <arg name="bag"/> <arg name="rate"/> <arg name="config"/> <arg name="output_dir"/>
  <node pkg="rostopic" type="rostopic" name="talker" args="pub -r 10 /chatter std_msgs/String hello"/>
</launch>
"""


def test_roslaunch_on_private_port_leaves_no_roscore(tmp_path, repo_root, install_dir):
    """The ROS path of the demo with a stand-in launch file: roscore on a private port, nodes in their own
    sessions (roslaunch setsid's them); shutdown ends roslaunch, rosmaster, rosout and the node, by pid."""
    from vins_py_tools import demo
    from conftest import require

    require(os.path.isfile("/usr/bin/roslaunch"), "/usr/bin/roslaunch (Debian ROS)")
    launch = tmp_path / "fake.launch"
    launch.write_text(FAKE_LAUNCH)
    sup = demo.Supervisor(grace_s=10.0)
    port = demo.free_port()
    cmd = demo.ros_command(launch, tmp_path / "x.bag", 1.0, repo_root / "config" / "euroc" / "euroc_stereo_imu.yaml",
                           tmp_path / "run", port)
    env = demo.ros_env(tmp_path / "ros_home", port)
    assert env["ROS_MASTER_URI"] == f"http://127.0.0.1:{port}" and env["PATH"].startswith("/usr/bin:")
    try:
        sup.start(cmd, tmp_path / "run" / "pipeline.log", env=env, cpu_csv=tmp_path / "run" / "cpu.csv")
        deadline = time.monotonic() + 40
        labels = set()
        while "talker" not in labels:
            assert time.monotonic() < deadline, (tmp_path / "run" / "pipeline.log").read_text()
            time.sleep(0.5)
            labels = {s.label for s in sup.monitors[0].seen.values()}
        pids = list(sup.monitors[0].seen)
    finally:
        left = sup.shutdown()
    assert left == []
    assert {"roslaunch", "rosmaster", "rosout", "talker"} <= labels
    progs = {s.label: s.program for s in sup.monitors[0].seen.values()}
    assert progs["rosmaster"] == "rosmaster" and progs["talker"] == "rostopic"
    infra = {s.label: s.infrastructure for s in sup.monitors[0].seen.values()}
    assert infra["rosmaster"] and infra["roslaunch"] and not infra["talker"]
    assert [p for p in pids if alive(p)] == []
    assert (tmp_path / "ros_home" / "log").is_dir()      # ROS logs stay in the run's folder


def test_roslaunch_log_tells_bag_end_from_node_death(tmp_path):
    from vins_py_tools import demo

    log = tmp_path / "pipeline.log"
    log.write_text("started\n" + "=" * 80 + "REQUIRED process [vins_estimator-3] has died!\n"
                   "process has died [pid 42, exit code -11, cmd nodelet load]\nInitiating shutdown!\n"
                   + "=" * 80 + "REQUIRED process [player-5] has died!\n")
    assert demo.first_required_death(log) == ("vins_estimator-3", "process has died [pid 42, exit code -11, cmd nodelet load]")
    log.write_text("=" * 80 + "REQUIRED process [player-5] has died!\nprocess has finished cleanly\n")
    assert demo.first_required_death(log)[0] == "player-5"
    log.write_text("nothing\n")
    assert demo.first_required_death(log) is None


def test_supervisor_stops_when_roslaunch_cannot_start_a_node(tmp_path):
    """roslaunch keeps running without a node it cannot find: the wait ends at once, naming it, not at the timeout."""
    import time

    from vins_py_tools import demo
    from vins_py_tools.errors import ToolError

    log = tmp_path / "pipeline.log"
    # exec: the SIGINT of the shutdown reaches the sleep itself (a bash waiting on it would hold the signal until
    # the grace period ends); the bound is on the wait, not on the shutdown after it.
    script = ("echo started; echo 'ERROR: cannot launch node of type [vins_py_tools/soak_player.py]: Cannot "
              "locate node' ; exec sleep 60")
    sup = demo.Supervisor()
    proc = sup.start(["bash", "-c", script], log, cwd=tmp_path)
    t0 = time.monotonic()
    try:
        with pytest.raises(ToolError, match=r"soak_player\.py"):
            sup.wait(proc, 50.0, log)
        waited = time.monotonic() - t0
    finally:
        sup.shutdown()
    assert waited < 10.0


# --------------------------------------------------------------------------------------------- bad input (issue 6)
def _demo_on_bag(tmp_path, capsys, bag: Path, config: Path | None = None) -> tuple[int, str]:
    from vins_py_tools import cli

    args = ["demo", "--bag", str(bag), "--out", str(tmp_path / "out"), "--cache", str(tmp_path / "cache")]
    if config is not None:
        args += ["--config", str(config)]
    code = cli.main(args)
    return code, capsys.readouterr().err


@pytest.fixture()
def built_pipeline(install_dir):
    from conftest import require
    from vins_py_tools import demo

    require(demo.offline_runner().is_file(), f"{demo.offline_runner()} (colcon build of vins_offline)")
    require(os.path.isfile("/usr/bin/roslaunch"), "/usr/bin/roslaunch (Debian ROS)")
    demo.check_ros(Path(demo.REPO_ROOT) / "launch" / "vins_stereo_bag.launch")


@pytest.mark.parametrize("case", ["missing /cam1/image_raw", "missing /imu0", "empty", "corrupt", "640x480 config"])
def test_bad_bag_is_refused_before_ros_starts(tmp_path, capsys, repo_root, built_pipeline, case):
    """The ROS path refuses a bad bag or a config for another image size before roscore or any node starts, with a
    message naming what is missing (vins_offline --check)."""
    from test_offline_runner import small_bag, write_bag

    config = None
    if case == "missing /cam1/image_raw":
        bag, needles = small_bag(tmp_path / "no_cam1.bag", cams=("/cam0/image_raw",)), ["/cam1/image_raw"]
    elif case == "missing /imu0":
        bag, needles = small_bag(tmp_path / "no_imu.bag", with_imu=False), ["/imu0", "sensor_msgs/Imu"]
    elif case == "empty":
        bag = write_bag(tmp_path / "empty.bag", {})
        needles = ["empty"]
    elif case == "corrupt":
        good = small_bag(tmp_path / "good.bag").read_bytes()
        bag = tmp_path / "truncated.bag"
        bag.write_bytes(good[: len(good) // 2])
        needles = ["corrupt"]
    else:
        bag = small_bag(tmp_path / "good.bag")
        config = tmp_path / "other_size.yaml"
        config.write_text((repo_root / "config" / "euroc" / "euroc_stereo_imu.yaml").read_text()
                          .replace("image_width: 752", "image_width: 640"))
        needles = ["752x480", "640x480", str(config), "/cam0/image_raw"]
    code, err = _demo_on_bag(tmp_path, capsys, bag, config)
    assert code == 2, err
    assert "input refused, nothing was started" in err and str(bag) in err, err
    for n in needles:
        assert n in err, f"the error does not name {n!r}:\n{err}"
    assert not (tmp_path / "out" / "run" / "pipeline.log").exists(), "roslaunch was started on a bad input"
    assert not (tmp_path / "out" / "ros_home").exists()
    assert not (tmp_path / "out" / "report.md").exists()


DYING_LAUNCH = """<launch>
  <arg name="bag"/> <arg name="rate"/> <arg name="config"/> <arg name="output_dir"/>
  <node pkg="rostopic" type="rostopic" name="player" required="true" args="pub -r 10 /chatter std_msgs/String hello"/>
  <node pkg="rostopic" type="rostopic" name="vins_estimator" required="true" args="echo --no-such-option /chatter"/>
</launch>
"""


def test_node_death_ends_the_launch_with_an_error(tmp_path, repo_root, install_dir):
    """A required node that dies: roslaunch shuts the rest down (no hang), and run_pipeline turns roslaunch's exit
    code 0 (roslaunch 1.15 always exits 0 after a required node died) into an error naming the node."""
    from conftest import require
    from vins_py_tools import demo
    from vins_py_tools.errors import ToolError

    require(os.path.isfile("/usr/bin/roslaunch"), "/usr/bin/roslaunch (Debian ROS)")
    launch = tmp_path / "dying.launch"
    launch.write_text(DYING_LAUNCH)
    sup = demo.Supervisor(grace_s=10.0)
    port = demo.free_port()
    cmd = demo.ros_command(launch, tmp_path / "x.bag", 1.0, repo_root / "config" / "euroc" / "euroc_stereo_imu.yaml",
                           tmp_path / "run", port)
    t0 = time.monotonic()
    try:
        with pytest.raises(ToolError) as exc:
            demo.run_pipeline(sup, cmd, tmp_path / "run", demo.ros_env(tmp_path / "ros_home", port), 60.0, "roslaunch")
    finally:
        left = sup.shutdown()
    assert "node vins_estimator" in str(exc.value) and "died" in str(exc.value), str(exc.value)
    assert time.monotonic() - t0 < 45.0             # shut down by roslaunch, not by the 60 s timeout
    assert left == []
    assert [p for p in sup.monitors[0].seen if alive(p)] == []
