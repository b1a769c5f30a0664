"""Where things are: the repository root and the shared EuRoC data (one setting, VINS_SHARED_DATA)."""
from __future__ import annotations

import os
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[3]


def shared_data_dir() -> Path:
    """`$VINS_SHARED_DATA`, defaulting to `../shared/data` beside the repository."""
    env = os.environ.get("VINS_SHARED_DATA")
    if env:
        return Path(env).expanduser().resolve()
    return (REPO_ROOT.parent / "shared" / "data").resolve()


def config_dir() -> Path:
    return REPO_ROOT / "config"


def default_config() -> Path:
    return config_dir() / "euroc" / "euroc_stereo_imu.yaml"


def offline_runner() -> Path:
    """The installed offline runner `vins_offline` (colcon package vins_offline, scripts/setup.sh builds it)."""
    return REPO_ROOT / "install" / "vins_offline" / "lib" / "vins_offline" / "vins_offline"
