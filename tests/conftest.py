"""Shared pytest fixtures. Shared EuRoC data comes from $VINS_SHARED_DATA (default ../shared/data).

When CI=true a missing data file or tool FAILS the test instead of skipping it.
"""
from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

from vins_py_tools.paths import REPO_ROOT, shared_data_dir

IN_CI = os.environ.get("CI", "").lower() == "true"


def require(condition: bool, what: str) -> None:
    """Skip locally, fail in CI, when a data file or tool is missing."""
    if condition:
        return
    if IN_CI:
        pytest.fail(f"required for this test but missing (CI=true): {what}")
    pytest.skip(f"missing: {what}")


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return REPO_ROOT


@pytest.fixture(scope="session")
def shared_data() -> Path:
    d = shared_data_dir()
    require(d.is_dir(), f"shared data folder {d} (set VINS_SHARED_DATA)")
    return d


@pytest.fixture(scope="session")
def euroc_micro(shared_data: Path) -> Path:
    d = shared_data / "euroc_micro"
    require((d / "mav0" / "cam0" / "data.csv").is_file(), f"{d}/mav0/cam0/data.csv")
    return d


@pytest.fixture(scope="session")
def groundtruth_dir(shared_data: Path) -> Path:
    d = shared_data / "euroc_groundtruth"
    require(d.is_dir(), str(d))
    return d


@pytest.fixture(scope="session")
def install_dir() -> Path:
    d = REPO_ROOT / "install"
    require((d / "setup.bash").is_file(), f"{d}/setup.bash (run scripts/setup.sh)")
    return d


def require_tool(name: str) -> str:
    path = shutil.which(name)
    require(path is not None, f"tool {name} on PATH")
    return path


# A path length that used to change the heap layout, and the result (tests/test_offline_checksum.py).
LONG_OUTPUT = "output_folder_" * 8


@pytest.fixture(scope="session")
def embedded_default_run(tmp_path_factory):
    """One `vins_offline` run of the embedded default (hover_then_fly, seed 1, 65 s, from its ASL folder, shipped
    config) shared by the tests that judge it: its checksum, the error on the floor, and the nodelet pipeline
    against it. The run is deterministic, so one run serves all three (it took 35 s each). Returns (demo inputs,
    run folder); the render is cached in results/sim_cache (scripts/run_tests.sh renders it before pytest)."""
    from vins_py_tools import demo
    from vins_py_tools.bench.accuracy import run_offline
    from vins_py_tools.paths import default_config, offline_runner

    exe = offline_runner()
    require(exe.is_file(), f"{exe} (colcon build of vins_offline)")
    inputs = demo.simulate_default(REPO_ROOT / "results" / "sim_cache", demo.DEFAULT_SEED, None, need_bag=True)
    out = tmp_path_factory.mktemp("embedded_default") / LONG_OUTPUT
    r = run_offline(exe, default_config(), inputs.asl, out, ["--quiet"])
    assert r.exit_code == 0, r.log.read_text()[-2000:]
    return inputs, out
