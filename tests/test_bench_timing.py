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


def against_row(vins: float) -> dict:
    return dict(rows()[2], pipeline="ROS pipeline (rate 1) of /x (ad847c7)", vins_cpu_per_data_s=vins, against=True,
                per_process={"vins_manager": 40.0})


def test_against_rows_have_no_target_and_pairs_give_the_ratio_per_round():
    rounds = []
    for own, other in ((0.36, 0.64), (0.40, 0.65), (0.37, 0.74)):
        r = rows()
        r[2]["vins_cpu_per_data_s"] = own
        rounds.append(r + [against_row(other)])
    assert "target" not in timing.cpu_lines(rounds[0][3], markdown=False)
    lines = timing.median_lines(rounds, markdown=False)
    assert len(lines) == 4 and "target" not in lines[3], lines
    assert lines[3].endswith("VINS-Stereo processes over 3 rounds: 0.640, 0.650, 0.740; median 0.650"), lines[3]
    pairs = timing.pair_lines(rounds, markdown=False)
    assert pairs == ["VINS-Stereo processes, this checkout / the other, per round (alternating which runs first): "
                     "0.562, 0.615, 0.500; median 0.562, this checkout lower in 3 of 3"], pairs
    assert timing.pair_lines([rows()], markdown=False) == []   # no --against: no pair line


def test_against_alternates_which_checkout_runs_first(tmp_path, monkeypatch):
    sim = tmp_path / "sim"
    sim.mkdir()
    (sim / "x.bag").write_bytes(b"")
    monkeypatch.setattr(timing.accuracy, "asl_root", lambda s: s)
    calls = []

    def fake_ros(args, bag, out, against=None):
        calls.append(against)
        return against_row(0.6) if against else dict(rows()[2], against=False)

    monkeypatch.setattr(timing, "bench_ros", fake_ros)
    args = argparse.Namespace(no_offline=True, no_ros=False, against=tmp_path / "other")
    for k in range(3):
        results, failed = timing.run_round(args, sim, tmp_path / f"r{k}", k)
        assert not failed and [r["against"] for r in results] == [False, True]   # same order in every round
    assert calls == [None, args.against, args.against, None, None, args.against]


def test_against_refuses_what_it_cannot_compare(tmp_path):
    p = argparse.ArgumentParser()
    timing.add_arguments(p)
    for argv, msg in ((["--against", str(tmp_path)], "no .*install/setup.bash"),
                      (["--against", str(timing.REPO_ROOT)], "that is this checkout"),
                      (["--against", str(tmp_path), "--no-ros"], "cannot go with --no-ros")):
        with pytest.raises(ToolError, match=msg):
            timing.run(p.parse_args(argv + ["--out", str(tmp_path / "out")]))
