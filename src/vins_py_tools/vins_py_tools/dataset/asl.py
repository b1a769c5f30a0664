"""EuRoC ASL folders (mav0/cam0, cam1, imu0, state_groundtruth_estimate0): strict loading and stereo pairing.

Real EuRoC quirks are counted, not fatal: csv rows whose PNG is missing, left or right frames without a partner
within PAIR_TOLERANCE_NS (MH_04, V2_03), pairs whose stamps differ by less than the tolerance, ground truth that
starts after the first image, IMU far beyond the image span. Malformed files raise ToolError naming file and line.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ToolError

PAIR_TOLERANCE_NS = 3_000_000  # 3 ms


@dataclass
class Frame:
    stamp_ns: int
    path: Path


@dataclass
class StereoPair:
    left: Frame
    right: Frame

    @property
    def stamp_ns(self) -> int:  # the pair carries the left stamp
        return self.left.stamp_ns


@dataclass
class ImuData:
    stamps_ns: np.ndarray  # (N,) int64
    gyro: np.ndarray       # (N, 3) rad/s
    acc: np.ndarray        # (N, 3) m/s^2

    def __len__(self) -> int:
        return len(self.stamps_ns)

    def window(self, t0_ns: int, t1_ns: int) -> "ImuData":
        keep = (self.stamps_ns >= t0_ns) & (self.stamps_ns <= t1_ns)
        return ImuData(self.stamps_ns[keep], self.gyro[keep], self.acc[keep])


@dataclass
class GroundTruth:
    stamps_ns: np.ndarray  # (N,) int64
    positions: np.ndarray  # (N, 3) p_RS_R
    quats_xyzw: np.ndarray  # (N, 4) q_RS, stored x, y, z, w (file has w first)

    def __len__(self) -> int:
        return len(self.stamps_ns)

    def window(self, t0_ns: int, t1_ns: int) -> "GroundTruth":
        keep = (self.stamps_ns >= t0_ns) & (self.stamps_ns <= t1_ns)
        return GroundTruth(self.stamps_ns[keep], self.positions[keep], self.quats_xyzw[keep])


@dataclass
class AslDataset:
    root: Path
    cam0: list[Frame]            # frames whose PNG exists, in time order
    cam1: list[Frame]
    pairs: list[StereoPair]
    imu: ImuData
    groundtruth: GroundTruth | None
    quirks: dict = field(default_factory=dict)      # counters
    messages: list[str] = field(default_factory=list)  # one human-readable line per quirk kind


def mav0_dir(root: str | Path) -> Path:
    root = Path(root)
    for cand in (root / "mav0", root):
        if (cand / "cam0").is_dir():
            return cand
    if not root.exists():
        raise ToolError(f"{root}: no such folder")
    raise ToolError(f"{root}: not an ASL folder (no mav0/cam0 inside)")


def _csv_rows(path: Path, min_cols: int, what: str) -> list[tuple[int, list[str]]]:
    if not path.is_file():
        raise ToolError(f"{path}: missing ({what})")
    rows = []
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        fields = [f.strip() for f in line.split(",")]
        if len(fields) < min_cols:
            raise ToolError(f"{path}:{number}: expected at least {min_cols} comma-separated columns ({what}), "
                            f"got {len(fields)}")
        rows.append((number, fields))
    return rows


def _stamp(path: Path, number: int, text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise ToolError(f"{path}:{number}: timestamp {text!r} is not an integer nanosecond count") from None
    if value < 0:
        raise ToolError(f"{path}:{number}: negative timestamp {value}")
    return value


def _check_order(path: Path, stamps: list[int], lines: list[int]) -> None:
    for k in range(1, len(stamps)):
        if stamps[k] == stamps[k - 1]:
            raise ToolError(f"{path}:{lines[k]}: duplicate timestamp {stamps[k]}")
        if stamps[k] < stamps[k - 1]:
            raise ToolError(f"{path}:{lines[k]}: unsorted timestamp {stamps[k]} (previous row {stamps[k - 1]})")


def parse_floats(path: Path, number: int, fields: list[str]) -> list[float]:
    """Finite floats of one csv row's fields; ToolError naming the file and line otherwise."""
    try:
        values = [float(f) for f in fields]
    except ValueError:
        raise ToolError(f"{path}:{number}: not a number in {','.join(fields)!r}") from None
    if not all(math.isfinite(v) for v in values):
        raise ToolError(f"{path}:{number}: NaN or infinite value in {','.join(fields)!r}")
    return values


def read_camera(cam_dir: Path) -> tuple[list[Frame], int, list[int]]:
    """Frames with an existing PNG, the number of csv rows, and the stamps of rows whose PNG is missing."""
    csv = cam_dir / "data.csv"
    rows = _csv_rows(csv, 2, "timestamp [ns],filename")
    stamps = [_stamp(csv, n, f[0]) for n, f in rows]
    _check_order(csv, stamps, [n for n, _ in rows])
    frames, missing = [], []
    for stamp, (_, fields) in zip(stamps, rows):
        png = cam_dir / "data" / fields[1]
        if png.is_file():
            frames.append(Frame(stamp, png))
        else:
            missing.append(stamp)
    return frames, len(rows), missing


def read_imu(imu_dir: Path) -> ImuData:
    csv = imu_dir / "data.csv"
    rows = _csv_rows(csv, 7, "timestamp [ns], w_RS_S xyz, a_RS_S xyz")
    if not rows:
        raise ToolError(f"{csv}: no IMU rows")
    stamps = [_stamp(csv, n, f[0]) for n, f in rows]
    _check_order(csv, stamps, [n for n, _ in rows])
    values = np.array([parse_floats(csv, n, f[1:7]) for n, f in rows])
    return ImuData(np.array(stamps, dtype=np.int64), values[:, 0:3], values[:, 3:6])


def read_groundtruth(gt_dir: Path) -> GroundTruth | None:
    csv = gt_dir / "data.csv"
    if not csv.is_file():
        return None
    rows = _csv_rows(csv, 8, "timestamp, p_RS_R xyz, q_RS wxyz")
    if not rows:
        return None
    stamps = [_stamp(csv, n, f[0]) for n, f in rows]
    _check_order(csv, stamps, [n for n, _ in rows])
    values = np.array([parse_floats(csv, n, f[1:8]) for n, f in rows])
    norms = np.linalg.norm(values[:, 3:7], axis=1)
    bad = np.flatnonzero(np.abs(norms - 1.0) > 1e-2)
    if bad.size:
        raise ToolError(f"{csv}:{rows[int(bad[0])][0]}: quaternion norm {norms[bad[0]]:.4f} is not 1")
    quats = values[:, [4, 5, 6, 3]]  # as in the file (normalised by whoever uses them), so copies stay exact
    return GroundTruth(np.array(stamps, dtype=np.int64), values[:, 0:3], quats)


def pair_stereo(cam0: list[Frame], cam1: list[Frame], tolerance_ns: int = PAIR_TOLERANCE_NS
                ) -> tuple[list[StereoPair], list[Frame], list[Frame], int]:
    """Merge two sorted frame lists: pairs within the tolerance, unpaired left, unpaired right, inexact pairs."""
    pairs, lonely_left, lonely_right, inexact = [], [], [], 0
    i = j = 0
    while i < len(cam0) and j < len(cam1):
        dt = cam1[j].stamp_ns - cam0[i].stamp_ns
        if abs(dt) <= tolerance_ns:
            pairs.append(StereoPair(cam0[i], cam1[j]))
            inexact += dt != 0
            i += 1
            j += 1
        elif dt > 0:
            lonely_left.append(cam0[i])
            i += 1
        else:
            lonely_right.append(cam1[j])
            j += 1
    lonely_left.extend(cam0[i:])
    lonely_right.extend(cam1[j:])
    return pairs, lonely_left, lonely_right, inexact


def read_asl(root: str | Path, tolerance_ns: int = PAIR_TOLERANCE_NS) -> AslDataset:
    mav0 = mav0_dir(root)
    for name in ("cam1", "imu0"):
        if not (mav0 / name).is_dir():
            raise ToolError(f"{mav0}: missing folder {name}/")
    cam0, rows0, missing0 = read_camera(mav0 / "cam0")
    cam1, rows1, missing1 = read_camera(mav0 / "cam1")
    imu = read_imu(mav0 / "imu0")
    gt = read_groundtruth(mav0 / "state_groundtruth_estimate0")
    pairs, lonely_left, lonely_right, inexact = pair_stereo(cam0, cam1, tolerance_ns)
    if not pairs:
        raise ToolError(f"{mav0}: no stereo pair within {tolerance_ns / 1e6:g} ms between cam0 and cam1")

    quirks = {"cam0_rows": rows0, "cam1_rows": rows1, "cam0_missing_png": len(missing0),
              "cam1_missing_png": len(missing1), "unpaired_left": len(lonely_left),
              "unpaired_right": len(lonely_right), "paired_inexact": inexact}
    messages = []
    for cam, rows, missing in (("cam0", rows0, missing0), ("cam1", rows1, missing1)):
        if missing:
            messages.append(f"{cam}/data.csv lists {rows} rows but {len(missing)} PNGs are missing "
                            f"(first {missing[0]}); those rows are skipped")
    if lonely_left or lonely_right:
        messages.append(f"{len(lonely_left)} left and {len(lonely_right)} right frames have no partner within "
                        f"{tolerance_ns / 1e6:g} ms; dropped")
    if inexact:
        messages.append(f"{inexact} stereo pairs differ in stamp by <= {tolerance_ns / 1e6:g} ms; "
                        f"both images carry the left stamp")
    t0, t1 = pairs[0].stamp_ns, pairs[-1].stamp_ns
    imu_span = (imu.stamps_ns[-1] - imu.stamps_ns[0]) / 1e9
    quirks["imu_span_s"] = float(imu_span)
    quirks["image_span_s"] = (t1 - t0) / 1e9
    if imu.stamps_ns[0] > t0 or imu.stamps_ns[-1] < t1:
        messages.append(f"IMU ({imu.stamps_ns[0]} .. {imu.stamps_ns[-1]}) does not cover the images "
                        f"({t0} .. {t1})")
    if imu_span > (t1 - t0) / 1e9 + 2.0:
        messages.append(f"IMU covers {imu_span:.1f} s, images {(t1 - t0) / 1e9:.1f} s")
    if gt is not None:
        late = (int(gt.stamps_ns[0]) - t0) / 1e9
        quirks["gt_start_after_first_image_s"] = late
        quirks["gt_rows"] = len(gt)
        if late > 0:
            messages.append(f"ground truth starts {late:.2f} s after the first image")
    else:
        messages.append("no ground truth (state_groundtruth_estimate0/data.csv)")
    return AslDataset(mav0, cam0, cam1, pairs, imu, gt, quirks, messages)
