"""IMU prediction (paper eqs. 1-5) on the simulator's `fast` built-in: ft_bench with and without prediction.

Prediction must cut both the temporal KLT failure rate and the mean initial-guess error (|guess - KLT result|).
The simulated gyro bias (ground-truth file) is handed to the tracker as the estimator would.
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import require
from vins_py_tools.bench.frontend import FT_BENCH, ground_truth_gyro_bias
from vins_py_tools.paths import default_config


@pytest.fixture(scope="module")
def fast_sequence(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("sim_fast")
    cmd = [sys.executable, "-m", "vins_py_tools.cli", "simulate", str(out), "--builtin", "fast", "--duration", "2",
           "--seed", "1", "--no-bag", "--overwrite", "--quiet"]
    res = subprocess.run(cmd, capture_output=True, text=True)
    require(res.returncode == 0 or "invalid choice" not in res.stderr, "vins-tools simulate --builtin fast")
    assert res.returncode == 0, res.stderr[-2000:]
    assert (out / "mav0" / "cam0" / "data.csv").is_file()
    return out


def summary(asl: Path, prediction: bool) -> dict:
    cmd = [str(FT_BENCH), "--asl", str(asl), "--config", str(default_config()), "--quiet"]
    if not prediction:
        cmd.append("--no-imu-prediction")
    bias = ground_truth_gyro_bias(asl)
    if bias:
        cmd += ["--gyro-bias", bias]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-2000:]
    line = [ln for ln in res.stdout.splitlines() if ln.startswith("SUMMARY ")][-1]
    return json.loads(line[len("SUMMARY "):])


def test_prediction_cuts_klt_failures_and_guess_error(fast_sequence: Path) -> None:
    require(FT_BENCH.is_file(), f"{FT_BENCH} (colcon build --packages-select feature_tracker)")
    on, off = summary(fast_sequence, True), summary(fast_sequence, False)
    print(f"\n[ measured ] fast built-in, {on['frames']} frames: KLT failure rate {on['klt_failure_rate']:.4f} with "
          f"prediction vs {off['klt_failure_rate']:.4f} without; initial-guess error {on['guess_error_px']:.2f} px "
          f"vs {off['guess_error_px']:.2f} px")
    assert on["prediction_frames"] >= on["frames"] - 2  # the IMU covered the intervals
    assert off["prediction_frames"] == 0
    assert on["klt_failure_rate"] < 0.75 * off["klt_failure_rate"]
    assert on["guess_error_px"] < 0.5 * off["guess_error_px"]
