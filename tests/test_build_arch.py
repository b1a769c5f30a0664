"""The -march of the C++ packages (VINS_ARCH, src/vins_core/cmake/vins_build.cmake): Eigen's alignment follows it,
and Eigen members cross the packages, so a package configured with another VINS_ARCH than vins_core was built with
must refuse to configure, naming both values; the one vins_core exported must be what the build used."""
from __future__ import annotations

import re
import subprocess

from conftest import require
from vins_py_tools.paths import REPO_ROOT


def _configure(install, tmp_path, arch: str) -> subprocess.CompletedProcess:
    script = (f'source "{install / "setup.bash"}" && exec cmake -S "{REPO_ROOT / "src" / "feature_tracker"}" '
              f'-B "{tmp_path / "build"}" -DVINS_ARCH="{arch}" -DCATKIN_ENABLE_TESTING=OFF')
    return subprocess.run(["bash", "-c", script], capture_output=True, text=True, timeout=300,
                          env={"PATH": "/usr/bin:/bin", "HOME": str(tmp_path)})


def _exported_arch(install) -> str:
    extra = install / "vins_core" / "share" / "vins_core" / "cmake" / "vins_arch.cmake"
    require(extra.is_file(), f"{extra} (colcon build of vins_core)")
    m = re.search(r'set\(VINS_CORE_ARCH "([^"]*)"\)', extra.read_text())
    assert m, f"{extra}: no VINS_CORE_ARCH"
    return m.group(1)


def test_a_package_with_another_arch_than_vins_core_refuses_to_configure(install_dir, tmp_path):
    core = _exported_arch(install_dir)
    other = "x86-64" if core != "x86-64" else "native"
    r = _configure(install_dir, tmp_path, other)
    assert r.returncode != 0, "feature_tracker configured with another VINS_ARCH than vins_core's"
    out = re.sub(r"\s+", " ", r.stderr)
    assert f"VINS_ARCH '{other}' differs from vins_core's '{core}'" in out, r.stderr[-2000:]


def test_the_exported_arch_is_the_one_the_packages_were_compiled_with(install_dir):
    core = _exported_arch(install_dir)
    flags = REPO_ROOT / "build" / "vins_estimator" / "CMakeFiles" / "vins_estimator_core.dir" / "flags.make"
    require(flags.is_file(), f"{flags} (colcon build of vins_estimator)")
    cxx = next(line for line in flags.read_text().splitlines() if line.startswith("CXX_FLAGS"))
    if core:
        assert f"-march={core}" in cxx.split(), cxx
    else:
        assert "-march=" not in cxx, cxx
