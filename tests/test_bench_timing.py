"""`vins-tools bench timing`: the CPU lines it prints, with the paced offline run as the reference of the ROS row
and the medians of repeated rounds (pure formatting of the results dicts; the runs themselves are measured by the
command, not in tests)."""
from __future__ import annotations

import argparse

import pytest

from vins_py_tools.bench import timing
from vins_py_tools.errors import ToolError


def rows() -> list[dict]:
    common = {"status": "ok", "table": "", "markdown": "", "data_s": 65.0, "wall_s": 65.0, "x_real_time": 1.0}
    bag = dict(common, pipeline="offline runner from the bag (raw images, no decoding)", from_bag=True,
               paced=False, cpu_s=13.0, cpu_per_data_s=0.2, per_process={"vins_offline": 13.0})
    paced = dict(common, pipeline="offline runner from the bag paced at rate 1", from_bag=False, paced=True,
                 cpu_s=20.8, cpu_per_data_s=0.32, per_process={"vins_offline": 20.8},
                 unpaced_cpu_s=13.0)
    ros = dict(common, pipeline="ROS pipeline (rate 1)", cpu_s=32.5, cpu_per_data_s=0.5,
               vins_cpu_per_data_s=0.32, per_process={"vins_manager": 20.8, "player": 3.0},
               unpaced_cpu_s=13.0, paced_cpu_s=20.8)
    return [bag, paced, ros]


def test_paced_row_says_what_pacing_costs():
    line = timing.cpu_lines(rows()[1], markdown=False)
    assert "1.60x the CPU of the same run unpaced" in line, line
    assert "target" not in line   # the targets belong to the unpaced bag run and the ROS processes


def test_ros_row_compares_its_own_processes_with_both_offline_runs():
    line = timing.cpu_lines(rows()[2], markdown=False)
    assert "VINS-Stereo processes alone (no roscore, roslaunch, rosbag) 0.32 CPU s per s = 1.07x the target" in line
    assert "(1.00x the paced offline runner's CPU, 1.60x the unpaced one's)" in line, line
    bag_line = timing.cpu_lines(rows()[0], markdown=True)
    assert "**0.20 CPU s per s of data**" in bag_line and "0.80x the target of 0.25" in bag_line


def test_repeated_rounds_are_judged_by_their_medians():
    rounds = []
    for ros_vins, bag_cpu in ((0.26, 0.17), (0.36, 0.21), (0.30, 0.19)):
        r = rows()
        r[0]["cpu_per_data_s"] = bag_cpu
        r[2]["vins_cpu_per_data_s"] = ros_vins
        rounds.append(r)
    lines = timing.median_lines(rounds, markdown=False)
    assert len(lines) == 3, lines
    assert lines[0].endswith("CPU s per s of data over 3 rounds: 0.170, 0.210, 0.190; median 0.190 = 0.760x the "
                             "target of 0.25"), lines[0]
    assert "target" not in lines[1]   # the paced run has none
    assert lines[2].endswith("VINS-Stereo processes over 3 rounds: 0.260, 0.360, 0.300; median 0.300 = 1.000x the "
                             "target of 0.3"), lines[2]
    assert "median **0.300**" in timing.median_lines(rounds, markdown=True)[2]


def test_no_round_is_refused(tmp_path):
    p = argparse.ArgumentParser()
    timing.add_arguments(p)
    args = p.parse_args(["--repeat", "0", "--out", str(tmp_path)])
    with pytest.raises(ToolError, match="--repeat 0"):
        timing.run(args)
