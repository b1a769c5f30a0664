"""eval and trajectory loading refuse bad input with the file and line named, and the CLI exits non-zero."""
from __future__ import annotations

import numpy as np
import pytest

from vins_py_tools.cli import main
from vins_py_tools.errors import ToolError
from vins_py_tools.eval.metrics import evaluate
from vins_py_tools.eval.trajectory import load_trajectory, write_tum

GOOD = ["1.0 0 0 0 0 0 0 1", "1.1 1 0 0 0 0 0 1", "1.2 2 0 0 0 0 0 1", "1.3 3 1 0 0 0 0 1"]


def _tum(tmp_path, lines, name="t.tum"):
    path = tmp_path / name
    path.write_text("# timestamp tx ty tz qx qy qz qw\n" + "\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize("lines, message", [
    (GOOD[:2] + ["1.1 2 0 0 0 0 0 1"] + GOOD[3:], ":4: duplicate timestamp"),
    (GOOD[:2] + ["1.05 2 0 0 0 0 0 1"] + GOOD[3:], ":4: unsorted"),
    (GOOD[:2] + ["1.2 nan 0 0 0 0 0 1"] + GOOD[3:], ":4: NaN"),
    (GOOD[:2] + ["1.2 2 0 0 0 0 1"] + GOOD[3:], ":4: TUM row needs 8 columns, got 7"),
    (GOOD[:2] + ["1.2 2 0 x 0 0 0 1"] + GOOD[3:], ":4: not a number"),
    (GOOD[:2] + ["1.2 2 0 0 0 0 0 2"] + GOOD[3:], ":4: quaternion norm 2.0000"),
    (["1 2 3 4 5"], "unknown trajectory format"),
    ([], "no data rows"),
])
def test_bad_tum_names_file_and_line(tmp_path, lines, message):
    path = _tum(tmp_path, lines)
    with pytest.raises(ToolError) as exc:
        load_trajectory(path)
    assert str(path) in str(exc.value)
    assert message in str(exc.value)


def test_bad_euroc_csv_names_line(tmp_path):
    path = tmp_path / "gt.csv"
    path.write_text("#timestamp [ns],px,py,pz,qw,qx,qy,qz\n"
                    "1000000000,0,0,0,1,0,0,0\n"
                    "1000000000,1,0,0,1,0,0,0\n")
    with pytest.raises(ToolError, match=rf"{path}:3: duplicate timestamp"):
        load_trajectory(path)
    path.write_text("#timestamp [ns],px,py,pz,qw,qx,qy,qz\n1.5e9,0,0,0,1,0,0,0\n")
    with pytest.raises(ToolError, match=rf"{path}:2: not a number"):
        load_trajectory(path)


def test_euroc_nanoseconds_keep_precision(tmp_path):
    path = tmp_path / "gt.csv"
    path.write_text("#t\n1403715273262142976,0,0,0,1,0,0,0\n1403715273262143977,1,0,0,1,0,0,0\n")
    t, p, q = load_trajectory(path)
    assert t[1] - t[0] == pytest.approx(1.001e-6, abs=3e-7)   # float64 seconds at 1.4e9 s resolve ~0.2 us
    assert q[0].tolist() == [0.0, 0.0, 0.0, 1.0]                  # w first in the csv, w last here


def test_missing_file_and_no_overlap(tmp_path):
    gt = _tum(tmp_path, GOOD, "gt.tum")
    with pytest.raises(ToolError, match=r"est.tum: no such file"):
        evaluate(gt, tmp_path / "est.tum")
    t = np.array([50.0, 50.1, 50.2, 50.3])
    write_tum(tmp_path / "late.tum", t, np.c_[t, t, t], np.tile([0.0, 0, 0, 1], (4, 1)))
    with pytest.raises(ToolError, match=r"no time overlap: .*late.tum covers 50.000 .. 50.300 s, .*gt.tum"):
        evaluate(gt, tmp_path / "late.tum")


def test_cli_exits_nonzero_with_message(tmp_path, capsys):
    gt = _tum(tmp_path, GOOD, "gt.tum")
    bad = _tum(tmp_path, GOOD[:2] + ["1.2 nan 0 0 0 0 0 1"], "bad.tum")
    assert main(["eval", str(gt), str(bad)]) == 2
    err = capsys.readouterr().err
    assert f"vins-tools eval: error: {bad}:4: NaN" in err
    with pytest.raises(SystemExit) as exc:
        main(["eval", str(gt), str(gt), "--align", "bogus"])
    assert exc.value.code != 0
