"""`vins-tools simulate` end to end: ASL folder + bag + manifest, determinism, no shared data, bad input."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from vins_py_tools.cli import main
from vins_py_tools.dataset.asl import read_asl

SHORT = ["--builtin", "hover_then_fly", "--start", "9", "--duration", "0.5", "--quiet"]


def _files(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Two runs with seed 5 (with VINS_SHARED_DATA pointing to an empty folder) and one with seed 6."""
    base = tmp_path_factory.mktemp("sim")
    empty = base / "empty_shared"
    empty.mkdir()
    mp = pytest.MonkeyPatch()
    mp.setenv("VINS_SHARED_DATA", str(empty))
    try:
        codes = [main(["simulate", str(base / name), *SHORT, "--seed", str(seed)])
                 for name, seed in (("a", 5), ("b", 5), ("c", 6))]
    finally:
        mp.undo()
    assert codes == [0, 0, 0]
    return base


def test_output_is_a_loadable_asl_folder_with_bag_and_manifest(runs):
    root = runs / "a"
    ds = read_asl(root)
    assert len(ds.pairs) == 11                        # 0.5 s at 20 Hz, both ends included
    assert len(ds.imu) == 101                         # 200 Hz
    assert ds.groundtruth is not None and len(ds.groundtruth) == 101
    assert ds.pairs[0].stamp_ns == ds.imu.stamps_ns[0] == ds.groundtruth.stamps_ns[0]
    assert np.all(np.diff([p.stamp_ns for p in ds.pairs]) == 50_000_000)
    gt_rows = (root / "mav0" / "state_groundtruth_estimate0" / "data.csv").read_text().splitlines()
    assert gt_rows[0].startswith("#timestamp, p_RS_R_x [m]")
    assert all(len(r.split(",")) == 17 for r in gt_rows)
    for sensor in ("cam0", "cam1", "imu0", "state_groundtruth_estimate0"):
        assert (root / "mav0" / sensor / "sensor.yaml").read_text().startswith("%YAML:1.0")
    assert "distortion_coefficients: [-0.28340811" in (root / "mav0" / "cam0" / "sensor.yaml").read_text()
    m = json.loads((root / "manifest.json").read_text())
    assert m["seed"] == 5 and m["frames"] == 11 and m["software_version"]
    assert m["scene"]["boxes"] > 5 and m["scene"]["pillars"] > 0
    assert m["options"]["duration"] == 0.5
    bag = root / "sim.bag"
    assert bag.stat().st_size > 11 * 2 * 752 * 480    # both image streams are inside
    from vins_py_tools.dataset.bag import bag_poses
    stamps, _, _ = bag_poses(bag, "/gt/pose")
    assert len(stamps) == 101
    assert not list(runs.glob(".*tmp*"))              # the temporary folder was renamed away


def test_same_seed_is_byte_identical_and_another_seed_differs(runs):
    a, b, c = (_files(runs / n) for n in "abc")
    assert a.keys() == b.keys()
    differing = [k for k in a if a[k] != b[k]]
    assert differing == []
    assert len([k for k in a if k.endswith(".png")]) == 22
    changed = [k for k in a if k in c and a[k] != c[k]]
    assert any(k.endswith(".png") for k in changed)
    assert "mav0/imu0/data.csv" in changed            # other biases and noise
    # the ground-truth trajectory does not depend on the seed
    assert "mav0/state_groundtruth_estimate0/data.csv" in changed  # its bias columns do
    ga = np.loadtxt(runs / "a/mav0/state_groundtruth_estimate0/data.csv", delimiter=",")
    gc = np.loadtxt(runs / "c/mav0/state_groundtruth_estimate0/data.csv", delimiter=",")
    np.testing.assert_array_equal(ga[:, :11], gc[:, :11])


def _bad(tmp_path: Path, name: str, text: str) -> Path:
    f = tmp_path / name
    f.write_text(text)
    return f


def _tum_rows(n=60, dt=0.005, t0=100.0):
    return [f"{t0 + k * dt:.5f} {0.01 * k:.6f} 0.0 1.0 0.0 0.0 0.0 1.0" for k in range(n)]


@pytest.mark.parametrize("case,expect", [
    ("unsorted", "traj.txt:7: unsorted"),
    ("duplicate", "traj.txt:7: duplicate"),
    ("gap", "traj.txt:7: gap of 60.0 ms"),
    ("quaternion", "traj.txt:7: non-unit quaternion"),
    ("past_end", "traj.txt:61: start 0.0 s + duration 5.0 s is past the file's end"),
    ("builtin", "unknown built-in trajectory 'nope'"),
])
def test_bad_input_names_file_and_line_and_leaves_nothing(tmp_path, capsys, case, expect):
    rows = _tum_rows()
    if case == "unsorted":
        rows[5], rows[4] = rows[4], rows[5]
    elif case == "duplicate":
        rows[5] = rows[4]
    elif case == "gap":
        rows = rows[:5] + [r.replace(r.split()[0], f"{float(r.split()[0]) + 0.055:.5f}", 1) for r in rows[5:]]
    elif case == "quaternion":
        rows[5] = rows[5].rsplit(" ", 1)[0] + " 1.2"
    f = _bad(tmp_path, "traj.txt", "# t tx ty tz qx qy qz qw\n" + "\n".join(rows) + "\n")
    out = tmp_path / "out"
    src = ["--builtin", "nope"] if case == "builtin" else ["--trajectory", str(f)]
    dur = "5.0" if case == "past_end" else "0.2"
    code = main(["simulate", str(out), *src, "--duration", dur, "--quiet", "--no-bag"])
    err = capsys.readouterr().err
    assert code != 0
    assert expect in err, err
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["traj.txt"]


def test_real_imu_mode_copies_the_recorded_imu_on_the_groundtruth_time_base(tmp_path, shared_data,
                                                                            groundtruth_dir):
    from conftest import require

    imu_csv = shared_data / "euroc_micro" / "mav0" / "imu0" / "data.csv"
    gt = groundtruth_dir / "V1_01_easy.csv"
    require(imu_csv.is_file() and gt.is_file(), f"{imu_csv} and {gt}")
    out = tmp_path / "real"
    code = main(["simulate", str(out), "--trajectory", str(gt), "--start", "30", "--duration", "0.3",
                 "--imu", "real", "--real-imu", str(imu_csv), "--no-bag", "--quiet"])
    assert code == 0
    ds = read_asl(out)
    rows = [r.split(",") for r in imu_csv.read_text().splitlines() if r and not r.startswith("#")]
    stamps = np.array([int(r[0]) for r in rows], dtype=np.int64)      # exact ns, not via float
    gyro = np.array([[float(x) for x in r[1:4]] for r in rows])
    t0, t1 = ds.pairs[0].stamp_ns, ds.pairs[-1].stamp_ns
    keep = (stamps >= t0) & (stamps <= t1)
    assert len(ds.imu) == keep.sum() >= 59
    np.testing.assert_array_equal(ds.imu.stamps_ns, stamps[keep])
    np.testing.assert_allclose(ds.imu.gyro, gyro[keep], rtol=1e-11, atol=1e-12)
    first_gt = int(gt.read_text().splitlines()[1].split(",")[0])
    assert t0 == first_gt + 30_000_000_000               # the ground truth's time base


def test_time_offset_shifts_the_camera_stamps_against_the_imu_clock(tmp_path, capsys):
    """--time-offset S: the pair stamped s is the scene at IMU time s + S (camera stamp + td = IMU time, td = S).
    With S = one camera period and no pixel noise, the offset run's image at stamp s is, byte for byte, the plain
    run's image at stamp s + S; IMU and ground truth are untouched."""
    args = [*SHORT, "--seed", "5", "--pixel-noise", "0", "--no-bag"]
    assert main(["simulate", str(tmp_path / "plain"), *args]) == 0
    assert main(["simulate", str(tmp_path / "shifted"), *args, "--time-offset", "0.05"]) == 0
    plain, shifted = read_asl(tmp_path / "plain"), read_asl(tmp_path / "shifted")
    m = json.loads((tmp_path / "shifted" / "manifest.json").read_text())
    assert m["time_offset_s"] == 0.05
    assert np.array_equal(plain.imu.stamps_ns, shifted.imu.stamps_ns)
    for sub in ("imu0", "state_groundtruth_estimate0"):
        assert ((tmp_path / "plain" / "mav0" / sub / "data.csv").read_bytes()
                == (tmp_path / "shifted" / "mav0" / sub / "data.csv").read_bytes())
    stamps = [p.stamp_ns for p in shifted.pairs]
    assert len(stamps) == len(plain.pairs) - 1     # the last stamp would be rendered past the trajectory
    matched = 0
    for s in stamps:
        for cam in (0, 1):
            a = (tmp_path / "shifted" / "mav0" / f"cam{cam}" / "data" / f"{s}.png").read_bytes()
            b = (tmp_path / "plain" / "mav0" / f"cam{cam}" / "data" / f"{s + 50_000_000}.png").read_bytes()
            assert a == b, f"cam{cam} at {s}"
            matched += 1
    print(f"time offset 0.05 s: {matched} images equal the plain run's 50 ms later")
    assert main(["simulate", str(tmp_path / "bad"), *args, "--time-offset", "0.5"]) != 0
    assert "--time-offset must be within" in capsys.readouterr().err
