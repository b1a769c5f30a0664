"""Issue 15, output folder: `roslaunch launch/vins_stereo_bag.launch bag:=... rate:=1 output_dir:=...` exactly as the
README shows, into a folder that does not exist yet, writes every promised output file and `vins_output.bag` with
its topics (roslaunch starts every node at once, and `rosbag record` used to die at once on the missing folder); an
output folder that cannot be created stops the run with a message naming it.

Input: the real static EuRoC excerpt's bag (scripts/run_tests.sh fixture micro.bag, 4.2 s). A private roscore port.
"""
from __future__ import annotations

import os
import subprocess
from pathlib import Path

from conftest import require
from vins_py_tools.demo import Supervisor, free_port, ros_env
from vins_py_tools.paths import REPO_ROOT

LAUNCH = REPO_ROOT / "launch" / "vins_stereo_bag.launch"
PROMISED = ("trajectory.tum", "imu_propagate.tum", "timing_frontend.csv", "timing_backend.csv", "init_log.jsonl",
            "events.jsonl", "summary.json", "config_used.yaml", "vins_output.bag")
RECORDED = ("/vins_estimator/odometry", "/vins_estimator/imu_propagate", "/vins_estimator/path",
            "/vins_estimator/bias", "/vins_estimator/extrinsic", "/vins_estimator/timing", "/feature_tracker/timing",
            "/tf")


def micro_bag() -> Path:
    fixtures = os.environ.get("VINS_TEST_FIXTURES", "")
    bag = Path(fixtures) / "micro.bag"
    require(bool(fixtures) and bag.is_file(), f"{bag} (scripts/run_tests.sh converts it; set VINS_TEST_FIXTURES)")
    require(Path("/usr/bin/roslaunch").is_file(), "/usr/bin/roslaunch (Debian ros-core)")
    require((REPO_ROOT / "install" / "setup.bash").is_file(), f"{REPO_ROOT}/install/setup.bash (scripts/setup.sh)")
    return bag


def roslaunch(tmp_path: Path, bag: Path, out_dir: Path, rate: float = 1) -> tuple[int, str]:
    """The README's command line (plus a private port), run to its end; (exit code, screen output)."""
    return run_launch(tmp_path, f"launch/vins_stereo_bag.launch bag:={bag} rate:={rate:g} output_dir:={out_dir}")


def run_launch(tmp_path: Path, launch_args: str, timeout_s: float = 180.0) -> tuple[int, str]:
    """`roslaunch -p PORT launch_args` from the repository root, run to its end; (exit code, screen output)."""
    port = free_port()
    script = f'source "{REPO_ROOT / "install" / "setup.bash"}" && exec roslaunch -p {port} {launch_args}'
    sup = Supervisor()
    log = tmp_path / "roslaunch.log"
    proc = sup.start(["bash", "-c", script], log, env=ros_env(tmp_path / "ros_home", port), cwd=REPO_ROOT)
    try:
        code = sup.wait(proc, timeout_s)
    finally:
        left = sup.shutdown()
    assert not left, f"processes left after roslaunch ended: {left}"
    return code, log.read_text(errors="replace")


def recorded_topics(bag: Path) -> dict[str, int]:
    from rosbags.rosbag1 import Reader
    counts: dict[str, int] = {}
    with Reader(bag) as reader:
        for c in reader.connections:
            counts[c.topic] = counts.get(c.topic, 0) + c.msgcount
    return counts


def test_bag_launch_creates_its_output_folder_and_writes_every_output(tmp_path):
    bag = micro_bag()
    out = tmp_path / "new" / "folder"
    assert not out.parent.exists()
    code, screen = roslaunch(tmp_path, bag, out)
    assert code == 0, screen[-3000:]
    assert "REQUIRED process [player" in screen, screen[-3000:]   # ended by the bag's end, nothing died
    assert "REQUIRED process [recorder" not in screen, screen[-3000:]
    missing = [f for f in PROMISED if not (out / f).is_file() or (out / f).stat().st_size == 0]
    assert not missing, f"missing or empty in {out}: {missing}; {sorted(p.name for p in out.iterdir())}"
    assert not (out / "vins_output.bag.active").exists()   # closed by the recorder at shutdown
    counts = recorded_topics(out / "vins_output.bag")
    print(f"vins_output.bag: {counts}")
    empty = [t for t in RECORDED if counts.get(t, 0) == 0]
    assert not empty, f"topics missing or empty in vins_output.bag: {empty} (has {counts})"
    assert counts["/vins_estimator/imu_propagate"] > 5 * counts["/vins_estimator/odometry"]   # IMU rate


def test_bag_launch_refuses_an_output_folder_it_cannot_create(tmp_path):
    bag = micro_bag()
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder\n")
    code, screen = roslaunch(tmp_path, bag, blocker / "out")
    print(screen[-1500:])
    assert f"cannot create the output folder {blocker / 'out'}" in screen
    assert "REQUIRED process [recorder" in screen   # the run stopped instead of going on without its bag
    assert not (blocker.parent / "out").exists()
    assert "lock_error" not in screen and "terminate called" not in screen   # the manager shut down cleanly


def test_a_nodelet_that_cannot_start_is_refused_and_the_manager_survives(tmp_path):
    """The estimator nodelet cannot create its output folder: its `nodelet load` fails (the manager's Loader drops
    a nodelet whose onInit throws) and, required, ends the launch naming vins_estimator. The manager itself does not
    go down first or crash: it used to shut ROS down from onInit, which raced roslaunch's kill and died in nodelet's
    ~Loader with boost::lock_error (2 of 6 runs of the test above, ros/nodelet_core#99). No bag, no recorder: the
    estimator's refusal is the only way this launch ends."""
    from vins_py_tools.demo import first_required_death
    micro_bag()   # the same requirements (roslaunch, install/setup.bash)
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder\n")
    launch = tmp_path / "estimator_only.launch"
    launch.write_text(f"""<launch>
  <include file="{REPO_ROOT / 'launch' / 'vins_stereo.launch'}">
    <arg name="output_dir" value="{blocker / 'out'}"/>
  </include>
</launch>
""")
    _, screen = run_launch(tmp_path, str(launch), timeout_s=120.0)
    print(screen[-2500:])
    assert f"vins_estimator cannot start: cannot create output directory {blocker / 'out'}" in screen
    death = first_required_death(tmp_path / "roslaunch.log")
    assert death is not None and death[0].startswith("vins_estimator-"), death   # the loader, not the manager
    assert "exit code 255" in death[1], death                                    # `nodelet load` refused
    assert "lock_error" not in screen and "terminate called" not in screen
    assert not (tmp_path / "ros_home" / "core").exists()
