"""`vins-tools soak` (issue 15), shortened to 1.5 minutes: the ROS pipeline at rate 1 on the looped `soak_loop`
render, across four seams of the loop (stamps moved on by one 20 s period per pass).

Asserted: the loop seams are exact (the built-in repeats to machine precision), the run crosses every seam without
a reset and keeps tracking to the end, every minute's posyaw ATE is within the accuracy goal (0.05 m), the
latency p99 is under 100 ms (and the estimator's own stamp_latency_ms agrees with the player's figure, which
leaves out the player's image read), and memory is sampled every 10 s with under 5 MB of growth after the first minute.
The 30-minute figures are in docs/benchmarks.md ("Soak"); this test only shows that the tool and the pipeline hold
up over a few passes.
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

from conftest import require
from vins_py_tools.eval.trajectory import load_trajectory
from vins_py_tools.paths import REPO_ROOT
from vins_py_tools.sim.builtins import RATE_HZ, SOAK_LOOP_START_S, SOAK_PERIOD_S, builtin_samples


def test_soak_loop_repeats_exactly() -> None:
    s = builtin_samples("soak_loop")
    i0, n = int(SOAK_LOOP_START_S * RATE_HZ), int(SOAK_PERIOD_S * RATE_HZ)
    # the first 0.5 s past the seam (the attitude's second derivative is one-sided at the render's last samples)
    dp = np.abs(s.p[i0 + n:i0 + n + 100] - s.p[i0:i0 + 100]).max()
    dq = np.abs(np.abs(np.sum(s.q_xyzw[i0 + n:i0 + n + 100] * s.q_xyzw[i0:i0 + 100], axis=1)) - 1.0).max()
    print(f"seam: position {dp:.2e} m, quaternion {dq:.2e}")
    assert dp < 1e-9 and dq < 1e-9
    # and it flies: the loop is not a hover
    speed = np.linalg.norm(np.diff(s.p[i0:i0 + n], axis=0), axis=1) * RATE_HZ
    assert 0.3 < speed.max() < 1.5


def test_short_soak_runs_through_the_seams(tmp_path: Path) -> None:
    require((REPO_ROOT / "install" / "setup.bash").is_file(), "install/setup.bash (scripts/setup.sh)")
    require(Path("/usr/bin/roslaunch").is_file(), "/usr/bin/roslaunch")
    out = tmp_path / "soak"
    r = subprocess.run([sys.executable, "-m", "vins_py_tools.cli", "soak", "--minutes", "1.5", "--out", str(out)],
                       capture_output=True, text=True, timeout=900)
    print(r.stdout[-3000:])
    res = json.loads((out / "soak.json").read_text())
    assert res["player"]["passes"] == 4, res["player"]  # 10-30 s, then three replays: three seams
    assert res["resets"] == 0, res["reset_events"]
    est_t, _, _ = load_trajectory(out / "ros" / "trajectory.tum")
    gt_t, _, _ = load_trajectory(out / "ros" / "groundtruth_tiled.tum")
    print(f"trajectory {est_t[0] - gt_t[0]:.1f} .. {est_t[-1] - gt_t[0]:.1f} s of {gt_t[-1] - gt_t[0]:.1f} s")
    assert est_t[-1] > gt_t[0] + 85.0, "tracking ended before the last pass"
    assert len(res["minute_ate_m"]) >= 1 and max(res["minute_ate_m"]) <= 0.05
    assert len(res["memory_series"]) >= 8  # every 10 s
    assert res["latency_ms"]["n"] > 0.9 * res["player"]["frames"], "odometry missing for many frames"
    assert res["latency_ms"]["p99"] < 100.0
    # The estimator's own frame-stamp latency (timing_backend.csv) against the player's outside measurement: the
    # player starts its clock after reading the two PNGs of a frame, the estimator at the IMU sample of the frame's
    # stamp, published before that read; so the estimator's figure is the larger by about the read (~8 ms).
    own, player = res["estimator_stamp_latency_ms"], res["latency_ms"]
    print(f"latency p50: player {player['p50']:.1f} ms, estimator's stamp_latency_ms {own['p50']:.1f} ms")
    assert own["n"] > 0.9 * res["player"]["frames"]
    assert player["p50"] - 2.0 < own["p50"] < player["p50"] + 25.0
    assert res["rss_growth_mb"] < 5.0
    assert r.returncode == 0, r.stderr[-2000:]
