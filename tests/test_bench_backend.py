"""vins-tools bench backend: the rows of vins_backend_bench are parsed into wall and CPU figures per module (and the
optional split of the local BA), and a report missing a module is refused naming the rows. The binary itself runs
in the benchmark, not here."""
from __future__ import annotations

import pytest

from vins_py_tools.bench import backend
from vins_py_tools.errors import ToolError

OUTPUT = """backend bench: 30 s synthetic flight at 20 Hz, window 10, max 200 features, 590 updates, 0 resets, keyframes 221
module                median_ms     p95_ms    mean_ms
triangulation              0.02       0.04       0.02
local_ba                  21.32      26.22      20.73
marginalization            0.61       8.42       3.23
total                     23.60      31.18      24.07
triangulation_cpu          0.02       0.04       0.02
local_ba_cpu              18.37      23.29      20.09
marginalization_cpu        0.60       8.14       3.13
total_cpu                 22.91      29.26      23.32
ba_build_cpu               0.41       0.52       0.42
ba_solve_cpu              12.86      16.54      13.98
ceres_preprocessor         0.44       0.61       0.47
ceres_minimizer           12.40      16.23      13.56
ceres_linear_solver        5.59       7.07       5.99
ceres_residual_eval        1.29       1.60       1.29
ceres_jacobian_eval        4.33       6.06       4.67
ceres_postprocessor        0.02       0.03       0.02
covariance_cpu             6.22       8.88       6.49
landmarks_in_ba median 226
residual_blocks_in_ba median 2203
ba_iterations mean 3.55, capped_by_time 2 of 590
ate_posyaw_m 0.0230
"""


def test_parses_wall_and_cpu_rows():
    res = backend.parse_output(OUTPUT)
    assert set(res["modules"]) == set(backend.MODULES)
    assert len(backend.MODULES) == 8
    assert res["modules"]["total"] == {"median_ms": 23.60, "p95_ms": 31.18, "mean_ms": 24.07}
    assert res["modules"]["local_ba_cpu"]["median_ms"] == pytest.approx(18.37)
    assert res["modules"]["marginalization"]["p95_ms"] == pytest.approx(8.42)
    assert res["landmarks_in_ba"] == 226.0
    assert res["ate_posyaw_m"] == pytest.approx(0.0230)
    assert res["ba_iterations"].startswith("ba_iterations mean 3.55")
    assert res["header"].startswith("backend bench: 30 s")
    assert set(res["ba_split"]) == set(backend.BA_SPLIT)
    assert res["ba_split"]["ceres_linear_solver"] == {"median_ms": 5.59, "p95_ms": 7.07, "mean_ms": 5.99}
    assert res["ba_split"]["ba_build_cpu"]["median_ms"] == pytest.approx(0.41)
    assert res["ba_split"]["covariance_cpu"]["p95_ms"] == pytest.approx(8.88)
    assert res["residual_blocks_in_ba"] == 2203.0


def test_split_rows_are_optional_but_must_parse():
    text = "\n".join(line for line in OUTPUT.splitlines() if not line.startswith(("ba_", "ceres_", "covariance_")))
    res = backend.parse_output(text)
    assert res["ba_split"] == {}
    assert res["modules"]["total_cpu"]["median_ms"] == pytest.approx(22.91)
    with pytest.raises(ToolError, match="cannot parse row 'ceres_minimizer"):
        backend.parse_output(OUTPUT.replace("12.40", "n/a"))


def test_missing_module_rows_are_refused():
    text = "\n".join(line for line in OUTPUT.splitlines() if not line.startswith(("local_ba_cpu", "total ")))
    with pytest.raises(ToolError, match=r"lacks rows \['total', 'local_ba_cpu'\]"):
        backend.parse_output(text)


def test_unparsable_number_is_refused():
    with pytest.raises(ToolError, match="cannot parse row"):
        backend.parse_output(OUTPUT.replace("18.37", "x18"))


def _args(tmp_path, binary, *extra):
    import argparse
    p = argparse.ArgumentParser()
    backend.add_arguments(p)
    cfg = tmp_path / "cfg.yaml"
    cfg.write_text("# stand-in: the fake binary ignores it\n")
    return p.parse_args(["--binary", str(binary), "--config", str(cfg), "--no-pin", *extra])


def _fake_binary(tmp_path, total_cpu_medians):
    """A stand-in for vins_backend_bench printing OUTPUT with the given total_cpu median, one per call."""
    script = tmp_path / "fake_bench.sh"
    counter = tmp_path / "calls"
    counter.write_text("0")
    cases = "\n".join(f"  {i}) t={t} ;;" for i, t in enumerate(total_cpu_medians))
    body = OUTPUT.replace("total_cpu                 22.91", "total_cpu                 $t")
    script.write_text(f"""#!/bin/sh
n=$(cat {counter}); echo $((n + 1)) > {counter}
case $n in
{cases}
esac
cat <<END
{body}update_split total_cpu median: keyframe updates 30.00 ms (219), other updates 20.00 ms (371)
END
""")
    script.chmod(0o755)
    return script


def test_repeat_reports_the_median_over_the_runs(tmp_path, capsys):
    binary = _fake_binary(tmp_path, ["10.00", "14.00", "12.00"])
    assert backend.run(_args(tmp_path, binary, "--repeat", "3")) == 0
    out = capsys.readouterr().out
    assert "total CPU medians 10.00, 14.00, 12.00 ms; median over runs CPU 12.00 ms (1.00x the target)" in out
    assert "update_split total_cpu median: keyframe updates 30.00 ms" in out


def test_repeat_below_one_is_refused(tmp_path):
    binary = _fake_binary(tmp_path, ["10.00"])
    with pytest.raises(ToolError, match="--repeat must be at least 1, got 0"):
        backend.run(_args(tmp_path, binary, "--repeat", "0"))
