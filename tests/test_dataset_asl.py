"""read_asl on the real EuRoC excerpt (its quirks counted) and on small synthetic folders (pairing, bad input)."""
from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from vins_py_tools.dataset.asl import read_asl
from vins_py_tools.errors import ToolError

T0 = 1_500_000_000_000_000_000
FRAME_NS = 50_000_000


def write_asl(root: Path, n: int = 6, right_offsets_ns: dict | None = None, drop_right: tuple = (),
              extra_right_rows: int = 0, imu_seconds: float = 3.0, gt: bool = True, seed: int = 0) -> Path:
    """Tiny ASL folder: n stereo frames 32x24 at 20 Hz from T0 + 1 s, IMU at 200 Hz from T0, GT at 100 Hz."""
    rng = np.random.default_rng(seed)
    mav0 = root / "mav0"
    right_offsets_ns = right_offsets_ns or {}
    for cam in ("cam0", "cam1"):
        (mav0 / cam / "data").mkdir(parents=True)
        rows = ["#timestamp [ns],filename"]
        for k in range(n):
            if cam == "cam1" and k in drop_right:
                continue
            stamp = T0 + 1_000_000_000 + k * FRAME_NS + (right_offsets_ns.get(k, 0) if cam == "cam1" else 0)
            cv2.imwrite(str(mav0 / cam / "data" / f"{stamp}.png"), rng.integers(0, 256, (24, 32), dtype=np.uint8))
            rows.append(f"{stamp},{stamp}.png")
        if cam == "cam1":  # rows without PNG, as in the real excerpt
            for k in range(extra_right_rows):
                stamp = T0 + 1_000_000_000 + (n + k) * FRAME_NS
                rows.append(f"{stamp},{stamp}.png")
        (mav0 / cam / "data.csv").write_text("\n".join(rows) + "\n")
    (mav0 / "imu0").mkdir()
    m = int(imu_seconds * 200)
    imu = rng.normal(size=(m, 6))
    lines = ["#timestamp [ns],w_RS_S_x,w_RS_S_y,w_RS_S_z,a_RS_S_x,a_RS_S_y,a_RS_S_z"]
    lines += [f"{T0 + i * 5_000_000}," + ",".join(repr(float(v)) for v in imu[i]) for i in range(m)]
    (mav0 / "imu0" / "data.csv").write_text("\n".join(lines) + "\n")
    if gt:
        (mav0 / "state_groundtruth_estimate0").mkdir()
        lines = ["#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z []"]
        for i in range(int(imu_seconds * 100)):
            a = 0.01 * i
            vals = [np.sin(a), np.cos(a), 0.1 * a, np.cos(a / 2), 0.0, 0.0, np.sin(a / 2)]
            lines.append(f"{T0 + i * 10_000_000}," + ",".join(repr(float(v)) for v in vals))
        (mav0 / "state_groundtruth_estimate0" / "data.csv").write_text("\n".join(lines) + "\n")
    return root


def test_micro_quirks_counted(euroc_micro):
    ds = read_asl(euroc_micro)
    q = ds.quirks
    assert len(ds.pairs) == 95
    assert (q["cam0_rows"], q["cam1_rows"]) == (95, 99)
    assert (q["cam0_missing_png"], q["cam1_missing_png"]) == (0, 4)
    assert (q["unpaired_left"], q["unpaired_right"], q["paired_inexact"]) == (0, 0, 0)
    assert ds.pairs[0].stamp_ns == 1403715273262142976 and ds.pairs[-1].stamp_ns == 1403715277962142976
    assert all(p.left.stamp_ns == p.right.stamp_ns for p in ds.pairs)
    assert len(ds.imu) == 29120 and ds.imu.gyro.shape == (29120, 3) and ds.imu.stamps_ns.dtype == np.int64
    assert q["imu_span_s"] == pytest.approx(145.595, abs=1e-3)
    assert q["gt_start_after_first_image_s"] == pytest.approx(1.04, abs=1e-6)
    assert len(ds.groundtruth) == 999
    # w first in the file, x y z w here: first row q_RS = (0.060514, -0.828459, -0.058956, -0.553641)
    assert ds.groundtruth.quats_xyzw[0].tolist() == [-0.828459, -0.058956, -0.553641, 0.060514]
    assert any("99 rows but 4 PNGs are missing" in m for m in ds.messages)


def test_unpaired_and_inexact_frames_are_paired_within_3ms(tmp_path):
    # frame 1: right 2.5 ms late (paired); frame 3: right 4 ms late (both unpaired); frame 4: right missing
    root = write_asl(tmp_path / "asl", n=6, right_offsets_ns={1: 2_500_000, 3: 4_000_000}, drop_right=(4,))
    ds = read_asl(root)
    assert [p.left.stamp_ns - T0 - 1_000_000_000 for p in ds.pairs] == [0, 50_000_000, 100_000_000, 250_000_000]
    assert ds.pairs[1].right.stamp_ns - ds.pairs[1].left.stamp_ns == 2_500_000
    assert (ds.quirks["unpaired_left"], ds.quirks["unpaired_right"], ds.quirks["paired_inexact"]) == (2, 1, 1)


def _replace_line(path: Path, number: int, text: str) -> None:
    lines = path.read_text().splitlines()
    lines[number - 1] = text
    path.write_text("\n".join(lines) + "\n")


@pytest.mark.parametrize("rel, line, text, message", [
    ("cam0/data.csv", 4, f"{T0 + 1_000_000_000},{T0 + 1_000_000_000}.png", "data.csv:4: unsorted timestamp"),
    ("cam0/data.csv", 3, f"{T0 + 1_000_000_000},x.png", "data.csv:3: duplicate timestamp"),
    ("cam1/data.csv", 2, "abc,x.png", "data.csv:2: timestamp 'abc' is not an integer"),
    ("imu0/data.csv", 10, f"{T0 + 8 * 5_000_000},0,0,nan,0,0,9.8", "data.csv:10: NaN"),
    ("imu0/data.csv", 10, f"{T0 + 8 * 5_000_000},0,0,0", "data.csv:10: expected at least 7"),
    ("state_groundtruth_estimate0/data.csv", 5, f"{T0 + 3 * 10_000_000},0,0,0,2,0,0,0", "data.csv:5: quaternion"),
])
def test_bad_csv_names_file_and_line(tmp_path, rel, line, text, message):
    root = write_asl(tmp_path / "asl")
    _replace_line(root / "mav0" / rel, line, text)
    with pytest.raises(ToolError) as exc:
        read_asl(root)
    assert str(root / "mav0" / rel).replace("/data.csv", "") in str(exc.value)
    assert message in str(exc.value)


def test_missing_parts(tmp_path):
    with pytest.raises(ToolError, match="no such folder"):
        read_asl(tmp_path / "nothing")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ToolError, match="not an ASL folder"):
        read_asl(tmp_path / "empty")
    root = write_asl(tmp_path / "asl")
    (root / "mav0" / "imu0" / "data.csv").unlink()
    with pytest.raises(ToolError, match=r"imu0/data.csv: missing"):
        read_asl(root)
