"""Readers for the files one VINS-Stereo run writes (docs/architecture.md, "Outputs of one run").

Every reader raises ToolError naming the file and the 1-based line of the first bad row, so a truncated or
hand-edited file never crashes a report.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import ToolError

FRONTEND_COLUMNS = ("stamp_ns", "prediction_ms", "tracking_ms", "stereo_ms", "detection_ms", "ransac_ms",
                    "total_ms", "detected", "num_features", "num_stereo")
BACKEND_COLUMNS = ("stamp_ns", "triangulation_ms", "local_ba_ms", "marginalization_ms", "total_ms", "keyframe",
                   "num_landmarks")
# Since issue 15: wall time to the odometry publish from the arrival at the back end (latency_ms) and from the
# frame stamp (stamp_latency_ms, timing.py).
BACKEND_OPTIONAL = ("latency_ms", "stamp_latency_ms")

# file names inside a run folder (output_path)
TRAJECTORY = "trajectory.tum"
IMU_PROPAGATE = "imu_propagate.tum"
TIMING_FRONTEND = "timing_frontend.csv"
TIMING_BACKEND = "timing_backend.csv"
INIT_LOG = "init_log.jsonl"
EVENTS = "events.jsonl"
SUMMARY = "summary.json"
COVARIANCE = "covariance.csv"  # optional: absent in runs before issue 12 or with estimator.pose_covariance off
CPU_USAGE = "cpu_usage.csv"   # written by cpu_monitor, not by the estimator


@dataclass
class Table:
    """Columns of a CSV file by name; `stamp_ns` kept as int64, the rest float64."""
    path: Path
    columns: dict[str, np.ndarray]

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    def __len__(self) -> int:
        return len(self.columns["stamp_ns"]) if "stamp_ns" in self.columns else 0


def read_csv(path: str | Path, required: tuple[str, ...], optional: tuple[str, ...] = ()) -> Table:
    """Read a header + numeric rows CSV; every column of `required` must be in the header, those of `optional`
    are read when they are."""
    path = Path(path)
    if not path.is_file():
        raise ToolError(f"{path}: no such file")
    try:
        lines = path.read_text().splitlines()
    except UnicodeDecodeError:
        raise ToolError(f"{path}: not a text CSV file") from None
    numbered = [(n, line.strip()) for n, line in enumerate(lines, start=1) if line.strip()]
    if not numbered:
        raise ToolError(f"{path}: empty file (expected a header line {','.join(required)})")
    header_line, header = numbered[0]
    names = [h.strip().lstrip("#").strip() for h in header.split(",")]
    missing = [c for c in required if c not in names]
    required = tuple(required) + tuple(c for c in optional if c in names and c not in required)
    if missing:
        raise ToolError(f"{path}:{header_line}: header lacks column(s) {', '.join(missing)} "
                        f"(header: {header!r})")
    index = {c: names.index(c) for c in required}
    stamps: list[int] = []
    values = np.empty((len(numbered) - 1, len(required)))
    for k, (number, line) in enumerate(numbered[1:]):
        fields = [f.strip() for f in line.split(",")]
        if len(fields) != len(names):
            raise ToolError(f"{path}:{number}: {len(fields)} fields, header has {len(names)}")
        try:
            for j, c in enumerate(required):
                if c == "stamp_ns":
                    stamps.append(int(fields[index[c]]))
                    values[k, j] = 0.0
                else:
                    values[k, j] = float(fields[index[c]])
        except ValueError:
            raise ToolError(f"{path}:{number}: column {c!r}: not a number: {fields[index[c]]!r}") from None
        if not np.all(np.isfinite(values[k])):
            bad = required[int(np.flatnonzero(~np.isfinite(values[k]))[0])]
            raise ToolError(f"{path}:{number}: column {bad!r} is NaN or infinite")
    cols = {c: values[:, j] for j, c in enumerate(required) if c != "stamp_ns"}
    if "stamp_ns" in required:
        st = np.array(stamps, dtype=np.int64)
        if len(st) > 1 and np.any(np.diff(st) < 0):
            k = int(np.flatnonzero(np.diff(st) < 0)[0]) + 1
            raise ToolError(f"{path}:{numbered[k + 1][0]}: stamp_ns goes backwards ({st[k]} after {st[k - 1]})")
        cols["stamp_ns"] = st
    return Table(path, cols)


# covariance.csv (run_outputs.h): the gauge frame, then the upper triangle of the 9x9 covariance of the newest
# state's [p r v] (world frame; r: rotation about the world axes, R_est = Exp(r) R_true).
COVARIANCE_AXES = ("px", "py", "pz", "rx", "ry", "rz", "vx", "vy", "vz")
COVARIANCE_ANCHOR = ("anchor_stamp_ns", "anchor_px", "anchor_py", "anchor_pz", "anchor_qx", "anchor_qy",
                     "anchor_qz", "anchor_qw")
COVARIANCE_COLUMNS = ("stamp_ns",) + COVARIANCE_ANCHOR + tuple(
    f"cov_{a}_{b}" for i, a in enumerate(COVARIANCE_AXES) for b in COVARIANCE_AXES[i:])


@dataclass
class Covariance:
    """Rows of covariance.csv: stamps (N,) int64, the gauge frame's stamp (N,) and pose, P (N, 9, 9)."""
    stamp_ns: np.ndarray
    anchor_stamp_ns: np.ndarray
    anchor_p: np.ndarray      # (N, 3)
    anchor_q_xyzw: np.ndarray  # (N, 4)
    P: np.ndarray             # (N, 9, 9) over COVARIANCE_AXES


def read_covariance(run_dir: str | Path) -> Covariance | None:
    """The covariance column set of a run, or None when the run has none (older runs, pose_covariance off)."""
    path = Path(run_dir) / COVARIANCE
    if not path.is_file():
        return None
    table = read_csv(path, COVARIANCE_COLUMNS)
    n = len(table)
    P = np.zeros((n, 9, 9))
    for i, a in enumerate(COVARIANCE_AXES):
        for j in range(i, 9):
            P[:, i, j] = P[:, j, i] = table[f"cov_{a}_{COVARIANCE_AXES[j]}"]
    lines = _data_line_numbers(path)
    bad = np.flatnonzero(np.any(np.diagonal(P, axis1=1, axis2=2) <= 0.0, axis=1))
    if bad.size:
        raise ToolError(f"{path}:{lines[int(bad[0])]}: a variance is not positive")
    return Covariance(table["stamp_ns"], table["anchor_stamp_ns"].astype(np.int64),
                      np.stack([table[f"anchor_p{c}"] for c in "xyz"], axis=1),
                      np.stack([table[f"anchor_q{c}"] for c in "xyzw"], axis=1), P)


def csv_kind(path: str | Path) -> str:
    """'frontend' or 'backend' from the header line of a timing CSV."""
    path = Path(path)
    if not path.is_file():
        raise ToolError(f"{path}: no such file")
    with path.open() as fh:
        header = fh.readline()
    names = {h.strip().lstrip("#").strip() for h in header.split(",")}
    if set(FRONTEND_COLUMNS) <= names:
        return "frontend"
    if set(BACKEND_COLUMNS) <= names:
        return "backend"
    raise ToolError(f"{path}:1: not a timing CSV: the header must hold the front-end columns "
                    f"({','.join(FRONTEND_COLUMNS)}) or the back-end columns ({','.join(BACKEND_COLUMNS)}); "
                    f"got {header.strip()!r}")


def read_timing(path: str | Path) -> tuple[str, Table]:
    """A timing CSV, checked: times >= 0 and flags 0/1 (a shifted column shows up here, not as a silly table)."""
    kind = csv_kind(path)
    table = (read_csv(path, FRONTEND_COLUMNS) if kind == "frontend" else
             read_csv(path, BACKEND_COLUMNS, BACKEND_OPTIONAL))
    flag = "detected" if kind == "frontend" else "keyframe"
    lines = _data_line_numbers(Path(path))
    for name, values in table.columns.items():
        if name == "stamp_ns":
            continue
        bad = (values < 0) if name.endswith("_ms") else (~np.isin(values, (0.0, 1.0)) if name == flag else None)
        if bad is not None and bad.any():
            k = int(np.flatnonzero(bad)[0])
            what = "a negative time" if name.endswith("_ms") else "not 0 or 1"
            raise ToolError(f"{path}:{lines[k]}: column {name!r} is {what}: {values[k]:g}")
    return kind, table


def _data_line_numbers(path: Path) -> list[int]:
    """1-based line numbers of the data rows (non-blank lines after the header)."""
    numbers = [n for n, line in enumerate(path.read_text().splitlines(), start=1) if line.strip()]
    return numbers[1:]


def read_jsonl(path: str | Path, required: tuple[str, ...] = ()) -> list[dict]:
    """One JSON object per line; blank lines skipped."""
    path = Path(path)
    if not path.is_file():
        raise ToolError(f"{path}: no such file")
    out = []
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        if not line.strip():
            continue
        try:
            obj = json.loads(line)
        except json.JSONDecodeError as exc:
            raise ToolError(f"{path}:{number}: not valid JSON ({exc.msg} at column {exc.colno})") from None
        if not isinstance(obj, dict):
            raise ToolError(f"{path}:{number}: expected a JSON object, got {type(obj).__name__}")
        missing = [k for k in required if k not in obj]
        if missing:
            raise ToolError(f"{path}:{number}: missing field(s) {', '.join(missing)}")
        obj["_line"] = number
        out.append(obj)
    return out


def read_summary(path: str | Path) -> dict:
    path = Path(path)
    if not path.is_file():
        raise ToolError(f"{path}: no such file")
    try:
        obj = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ToolError(f"{path}:{exc.lineno}: not valid JSON ({exc.msg})") from None
    if not isinstance(obj, dict):
        raise ToolError(f"{path}: expected a JSON object")
    return obj


def number_or_nan(value) -> float:
    """JSON null / missing / non-numeric -> NaN (an attempt that never got that far)."""
    if isinstance(value, bool) or value is None:
        return math.nan
    try:
        v = float(value)
    except (TypeError, ValueError):
        return math.nan
    return v


def summary_value(summary: dict, *names: str, default=None):
    """First key of `names` present in summary.json (the runner's key spelling may vary: init_time_s, ...)."""
    for n in names:
        if n in summary and summary[n] is not None:
            return summary[n]
    return default
