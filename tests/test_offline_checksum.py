"""vins_offline is deterministic, so a change that should not change behaviour (issue 10, the vins_core refactor) is
checked to the bit: the sha256 of trajectory.tum on two fixtures the suite renders anyway.

- the embedded default (hover_then_fly, seed 1, 65 s; results/sim_cache, shared with `vins-tools demo` and
  tests/test_offline_runner.py), run from its ASL folder;
- 60 s of V1_01 with the real recorded IMU (scripts/run_tests.sh sim_fixture v1_01_real_imu, $VINS_TEST_FIXTURES),
  run from its bag.

A deliberate behaviour change (estimator, tracker, readers, configuration) must update the checksum below in the same
commit, and its commit message must say so and why. Recorded on commit 2a18b80 (before issue 10): hover_then_fly
39b5b934..., v1_01_real_imu 284cb277...; the refactor kept both. Changed with the gauge anchor (yaw_position), the
keyframe parallax of 20 px and the feature-gap bridge (issue 11): posyaw ATE hover_then_fly 2.26 -> 1.21 cm,
v1_01_real_imu 2.16 -> 1.12 cm (docs/benchmarks.md "Real data"). Changed with hover and standstill (issue 12: the
keyframe interval bounded by keyframe_max_interval, the IMU factor never dropped, the zero-velocity update):
hover_then_fly 1c7e57ba -> 704e03db with the merged defaults (keyframe_max_interval 2 s, try_zupt false:
the ZUPT made the run depend on the process environment and raised the attitude error at rest), posyaw ATE
1.21 -> 1.13 cm; v1_01_real_imu 69c52737 (the ZUPT never fires on it), 1.12 -> 1.09 cm and its reset at 5.1 s in the static start (accelerometer bias 2.08 m/s^2) gone. Changed with the
initial bias prior (init_bias_acc_sigma 0.1 m/s^2, init_bias_gyr_sigma 0.01 rad/s; the real static excerpt's tilt
run-away 10.4 -> 0.2 deg): hover_then_fly 704e03db -> 7895bbbc, posyaw ATE 1.13 -> 1.06 cm; v1_01_real_imu
69c52737 -> 3293eae1, 1.09 -> 1.10 cm. Changed when the window's parameter blocks moved into one buffer in window
order (sliding_window.h): Ceres orders an elimination group's blocks by address, and with three allocations the
trajectory depended on the heap layout (the old binary gave 8aeb59bc for a 7-character output path and 7895bbbc for
a 144-character one). Now one result for every path: hover_then_fly 4a6ba3e3, posyaw ATE 1.13 cm (the heap-dependent
variants were 1.06 and 1.17); v1_01_real_imu 9396a231, 1.10 -> 1.07 cm. Changed when `estimate_td: true` became
the default (td a window state from 0; issue 12): hover_then_fly 4a6ba3e3 -> 9f1b1705, posyaw ATE 1.13 -> 1.00 cm;
v1_01_real_imu 9396a231 -> db6f2db3, 1.07 -> 0.94 cm. Changed when `ba_solver: schur` became the default (issue 14:
the hand-written solver on the depth-eliminated system, the same window solution as Ceres to 1e-6 but other
rounding, which the closed loop carries on): hover_then_fly 9f1b1705 -> 3e127d6b, posyaw ATE 1.00 -> 0.99 cm;
v1_01_real_imu db6f2db3 -> 100d53fc, 0.94 -> 0.92 cm. Changed with the machine (2026-12-17, a fresh one): there
da32333's own simulator and runner give hover_then_fly e8a3effc (byte-identical render and trajectory to 2d00947's),
posyaw ATE 0.99 -> 1.09 cm, while v1_01_real_imu keeps 100d53fc; the pin holds per machine image, not across
machines. Changed when a keyframe's prior came from the local BA's own last linearization (issue 14,
`marginalize_from_solve`: keyframe updates 9.1 -> 6.5 ms in `bench backend`; accuracy suite 0.85x on the EuRoC
trajectories over three seeds, docs/benchmarks.md "Back end"): hover_then_fly e8a3effc -> 570bc394, posyaw ATE 1.09
-> 1.16 cm; v1_01_real_imu 100d53fc -> e27220ac, 0.92 -> 1.01 cm. Changed when the C++ packages were built for the
build machine (-march=native, VINS_ARCH in src/vins_core/cmake/vins_build.cmake: Eigen's AVX2/FMA round otherwise;
the back end 0.86x the CPU, the accuracy suite level, docs/benchmarks.md "Build for the machine"): hover_then_fly
570bc394 -> c23391e6, posyaw ATE 1.16 -> 0.98 cm; v1_01_real_imu e27220ac -> 1757957a, 1.01 -> 0.98 cm. With
-march=native the pins hold per CPU model too; a build with VINS_ARCH="" gave 570bc394 / e27220ac then. Changed when
the window solver took the visual factors' right-tangent path (651320c: the same Jacobians to 1.8e-16, other
rounding; docs/benchmarks.md "Back end", accuracy suite level over six seeds): hover_then_fly c23391e6 -> 198a4790,
posyaw ATE 0.98 -> 1.11 cm; v1_01_real_imu 1757957a -> 084648f4, 0.98 -> 0.98 cm. The runs below
write into a long output path on purpose, the case that used to move the result. The embedded default's run is the
session's shared one (conftest.py `embedded_default_run`, also judged by tests/test_hover_standstill.py and
tests/test_offline_runner.py).
"""
from __future__ import annotations

import hashlib
import os
import subprocess
from pathlib import Path


from conftest import LONG_OUTPUT, require
from vins_py_tools.paths import REPO_ROOT, offline_runner

CONFIG = REPO_ROOT / "config" / "euroc" / "euroc_stereo_imu.yaml"
EXE = offline_runner()

SHA256 = {
    "hover_then_fly": "198a479062533d4fe11b1bede04edafaedf5b882164451946d5cadbe63853671",
    "v1_01_real_imu": "084648f46b9fe6457ecd577f7ee218701dd006f98842a07efa45e0b956bcf840",
}


def run_and_hash(source: list[str], out: Path) -> str:
    require(EXE.is_file(), f"{EXE} (colcon build of vins_offline)")
    env = {k: v for k, v in os.environ.items() if k != "LD_LIBRARY_PATH"}  # RPATH finds the libraries
    r = subprocess.run([str(EXE), "--config", str(CONFIG), *source, "--output", str(out), "--quiet"],
                       capture_output=True, text=True, timeout=900, env=env)
    assert r.returncode == 0, r.stderr[-2000:]
    return hash_trajectory(out)


def hash_trajectory(out: Path) -> str:
    traj = out / "trajectory.tum"
    # An empty or short trajectory would hash just as stably: demand that the run tracked the sequence.
    assert len(traj.read_text().splitlines()) > 1000, f"{traj}: too few poses"
    return hashlib.sha256(traj.read_bytes()).hexdigest()


def test_embedded_default_trajectory_is_unchanged(embedded_default_run) -> None:
    _, out = embedded_default_run   # run from the ASL folder into a LONG_OUTPUT path
    assert out.name == LONG_OUTPUT
    assert hash_trajectory(out) == SHA256["hover_then_fly"]


def test_v1_01_real_imu_trajectory_is_unchanged(tmp_path: Path) -> None:
    fixtures = os.environ.get("VINS_TEST_FIXTURES", "")
    bag = Path(fixtures) / "v1_01_real_imu" / "sim.bag"
    # Skips only outside CI (with the reason); with CI=true a missing fixture fails.
    require(bool(fixtures) and bag.is_file(), f"{bag} (scripts/run_tests.sh renders it; set VINS_TEST_FIXTURES)")
    assert run_and_hash(["--bag", str(bag)], tmp_path / LONG_OUTPUT) == SHA256["v1_01_real_imu"]


