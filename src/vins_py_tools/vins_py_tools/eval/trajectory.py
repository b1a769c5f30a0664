"""Trajectory files: EuRoC ground-truth csv (ns, quaternion w first) and TUM (s, quaternion w last).

Every loader error is a ToolError naming the file and, where it applies, the 1-based line.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import ToolError

Trajectory = tuple[np.ndarray, np.ndarray, np.ndarray]  # stamps_s (N,), positions (N,3), quats xyzw (N,4)

QUAT_NORM_TOL = 1e-2  # files print 6 decimals; anything further off is not a rotation


def _data_lines(path: Path) -> list[tuple[int, str]]:
    """(line number, stripped text) of non-empty, non-comment lines."""
    if not path.is_file():
        raise ToolError(f"{path}: no such file")
    try:
        text = path.read_text()
    except UnicodeDecodeError as exc:
        raise ToolError(f"{path}: not a text trajectory file ({exc.reason})") from None
    rows = []
    for number, line in enumerate(text.splitlines(), start=1):
        line = line.strip()
        if line and not line.startswith("#"):
            rows.append((number, line))
    if not rows:
        raise ToolError(f"{path}: no data rows")
    return rows


def detect_format(path: Path, first_line: str) -> str:
    """'euroc' when comma separated, 'tum' when 8 whitespace-separated columns."""
    if "," in first_line:
        return "euroc"
    if len(first_line.split()) == 8:
        return "tum"
    raise ToolError(f"{path}: unknown trajectory format (expected EuRoC csv 'ns,px,py,pz,qw,qx,qy,qz,...' "
                    f"or TUM 't tx ty tz qx qy qz qw'; first data line has {len(first_line.split())} "
                    f"whitespace-separated fields)")


def load_trajectory(path: str | Path) -> Trajectory:
    """Load a EuRoC csv or TUM file; returns stamps in seconds, positions, unit quaternions x, y, z, w."""
    path = Path(path)
    rows = _data_lines(path)
    fmt = detect_format(path, rows[0][1])
    stamps_ns: list[int] = []
    stamps_s: list[float] = []
    values = np.empty((len(rows), 7))
    for k, (number, line) in enumerate(rows):
        fields = [f.strip() for f in line.split(",")] if fmt == "euroc" else line.split()
        if fmt == "euroc" and len(fields) < 8:
            raise ToolError(f"{path}:{number}: EuRoC row needs at least 8 columns (ns, p xyz, q wxyz), "
                            f"got {len(fields)}")
        if fmt == "tum" and len(fields) != 8:
            raise ToolError(f"{path}:{number}: TUM row needs 8 columns, got {len(fields)}")
        try:
            nums = [float(f) for f in fields[1:8]]
            if fmt == "euroc":
                stamps_ns.append(int(fields[0]))
            else:
                stamps_s.append(float(fields[0]))
        except ValueError:
            raise ToolError(f"{path}:{number}: not a number in {line!r}") from None
        if fmt == "euroc":  # w first -> x, y, z, w
            nums = nums[:3] + nums[4:7] + [nums[3]]
        values[k] = nums
    stamps_check = np.array(stamps_s) if fmt == "tum" else np.zeros(len(rows))
    bad = np.flatnonzero(~np.isfinite(values).all(axis=1) | ~np.isfinite(stamps_check))
    if bad.size:
        number, line = rows[int(bad[0])]
        raise ToolError(f"{path}:{number}: NaN or infinite value in {line!r}")
    norms = np.linalg.norm(values[:, 3:], axis=1)
    bad = np.flatnonzero(np.abs(norms - 1.0) > QUAT_NORM_TOL)
    if bad.size:
        raise ToolError(f"{path}:{rows[int(bad[0])][0]}: quaternion norm {norms[bad[0]]:.4f} is not 1")
    if fmt == "euroc":
        ns = np.array(stamps_ns, dtype=np.int64)
        _check_increasing(path, ns, rows)
        # split before converting so that 1.4e18 ns keeps its full precision in seconds
        stamps = (ns // 1_000_000_000).astype(np.float64) + (ns % 1_000_000_000).astype(np.float64) * 1e-9
    else:
        stamps = np.array(stamps_s)
        _check_increasing(path, stamps, rows)
    quats = values[:, 3:] / np.linalg.norm(values[:, 3:], axis=1, keepdims=True)
    return stamps, values[:, :3].copy(), quats


def _check_increasing(path: Path, stamps: np.ndarray, rows: list[tuple[int, str]]) -> None:
    bad = np.flatnonzero(np.diff(stamps) <= 0)
    if bad.size:
        k = int(bad[0]) + 1
        what = "duplicate" if stamps[k] == stamps[k - 1] else "unsorted (earlier than the previous row)"
        raise ToolError(f"{path}:{rows[k][0]}: {what} timestamp")


def _write_tum_rows(path: str | Path, stamp_texts, positions: np.ndarray, quats_xyzw: np.ndarray) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w") as out:
        out.write("# timestamp(s) tx ty tz qx qy qz qw\n")
        for t, p, q in zip(stamp_texts, positions, quats_xyzw):
            out.write(f"{t} {p[0]:.9f} {p[1]:.9f} {p[2]:.9f} {q[0]:.9f} {q[1]:.9f} {q[2]:.9f} {q[3]:.9f}\n")


def write_tum(path: str | Path, stamps_s: np.ndarray, positions: np.ndarray, quats_xyzw: np.ndarray) -> None:
    """TUM text: 't tx ty tz qx qy qz qw', stamps with 9 decimals (ns resolution)."""
    _write_tum_rows(path, (f"{t:.9f}" for t in stamps_s), positions, quats_xyzw)


def ns_to_tum_stamp(stamp_ns: int) -> str:
    """Exact decimal seconds of an int64 nanosecond stamp (no float rounding)."""
    return f"{stamp_ns // 1_000_000_000}.{stamp_ns % 1_000_000_000:09d}"


def write_tum_ns(path: str | Path, stamps_ns: np.ndarray, positions: np.ndarray, quats_xyzw: np.ndarray) -> None:
    """TUM text from nanosecond stamps, written exactly."""
    _write_tum_rows(path, (ns_to_tum_stamp(int(t)) for t in stamps_ns), positions, quats_xyzw)
