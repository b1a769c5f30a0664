"""AprilGrid detections (EuRoC "imu_april", one csv per camera frame) -> vins_offline's "features as input" layout.

Input folder: `cam0/<stamp_ns>.csv`, `cam1/<stamp_ns>.csv` (header DETECTION_HEADER: distorted pixel kp of corner
`corner_idx` of tag `tag_id`, and its 3D point p on the grid, target frame) and `imu0.csv` (DETECTION_IMU_HEADER).
Output folder:
- `features.csv`: `#timestamp_ns,camera,id,u,v`, id = tag_id*4+corner_idx (the same id in cam0 and cam1 of one stamp
  is a stereo match), u, v the detected distorted pixels; sorted by timestamp, camera, id;
- `imu0/data.csv`: the IMU rows in the EuRoC ASL layout (gyro then acc, values copied as written);
- `groundtruth.tum`, `groundtruth_cam1.tum`: the pseudo ground truth T_grid_body from PnP of each cam0 (cam1) frame
  on the known grid points, mapped through the configuration's T_b_c0 (T_b_c1);
- `april2features.json`: counts, refused frames and why, reprojection medians, stereo matches, cam0-cam1 agreement.

PnP runs on the distorted pixels with K and the radtan coefficients (cv2.solvePnP with distCoeffs): the refinement
then minimises the reprojection error in the image, where the detector's noise is isotropic and where the refusal
threshold (--max-reproj-px) is measured. Undistorting first would minimise in the normalized plane instead, which
weights the corners near the image border (k1 = -0.28) differently from the pixels the threshold speaks of.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from scipy.spatial.transform import Rotation

from ..errors import ToolError
from ..eval.trajectory import write_tum_ns
from .asl import parse_floats
from .asl import PAIR_TOLERANCE_NS

DETECTION_HEADER = "#ts,tag_rows,tag_cols,tag_size,tag_spacing,kp_x,kp_y,p_x,p_y,p_z,tag_id,corner_idx"
DETECTION_IMU_HEADER = "#ts,wx,wy,wz,ax,ay,az"
FEATURES_HEADER = "#timestamp_ns,camera,id,u,v"
ASL_IMU_HEADER = ("#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
                  "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]")
MIN_CORNERS = 8                 # fewer corners: no ground-truth pose for the frame
DEFAULT_MAX_REPROJ_PX = 1.0     # median reprojection error above this: no ground-truth pose
CORNERS_PER_TAG = 4

REFUSE_FEW_CORNERS = "fewer_than_min_corners"
REFUSE_REPROJECTION = "median_reprojection_above_max"
REFUSE_PNP_FAILED = "pnp_failed"


@dataclass
class GridFrame:
    """Detections of one camera frame, sorted by corner id."""
    stamp_ns: int
    ids: np.ndarray      # (N,) int64, tag_id * 4 + corner_idx
    uv: np.ndarray       # (N, 2) distorted pixels
    points: np.ndarray   # (N, 3) grid points in the target frame [m]
    path: Path

    def __len__(self) -> int:
        return len(self.ids)


@dataclass
class Camera:
    """Pinhole-radtan intrinsics and T_b_c (EuRoC T_BS) of one camera."""
    K: np.ndarray        # (3, 3)
    dist: np.ndarray     # k1 k2 p1 p2 (OpenCV order)
    T_b_c: np.ndarray    # (4, 4)


@dataclass
class PoseResult:
    """PnP of one frame: T_c_grid when accepted, the reason when refused."""
    stamp_ns: int
    num_corners: int
    median_px: float            # nan when PnP was not run or failed
    T_c_grid: np.ndarray | None
    refused: str = ""           # "" when accepted, else one of REFUSE_*


# --- reading ----------------------------------------------------------------------------------------------------

def _header(path: Path, expected: str) -> list[str]:
    """Lines of `path` after checking that the first one is `expected`."""
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise ToolError(f"{path}: cannot read: {exc}") from None
    first = lines[0].strip() if lines else ""
    if first.replace(" ", "") != expected:
        raise ToolError(f"{path}:1: header {first!r} is not {expected!r}")
    return lines


def _int(path: Path, number: int, name: str, text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise ToolError(f"{path}:{number}: {name} {text!r} is not an integer") from None


def _stamp_of_name(path: Path) -> int:
    if not path.stem.isdigit():
        raise ToolError(f"{path}: file name is not <timestamp_ns>.csv")
    return int(path.stem)


def read_grid_frame(path: Path) -> GridFrame:
    """One detection csv; every row must carry the file name's stamp and a unique corner id."""
    stamp = _stamp_of_name(path)
    ncol = len(DETECTION_HEADER.split(","))
    ids, uv, points, lines_of = [], [], [], {}
    for number, line in enumerate(_header(path, DETECTION_HEADER)[1:], start=2):
        if not line.strip():
            continue
        fields = [f.strip() for f in line.split(",")]
        if len(fields) != ncol:
            raise ToolError(f"{path}:{number}: expected {ncol} comma-separated columns, got {len(fields)}")
        if _int(path, number, "ts", fields[0]) != stamp:
            raise ToolError(f"{path}:{number}: ts {fields[0]} differs from the file name's stamp {stamp}")
        values = parse_floats(path, number, fields[1:10])[4:]  # tag_rows .. tag_spacing checked, not kept
        tag_id = _int(path, number, "tag_id", fields[10])
        corner = _int(path, number, "corner_idx", fields[11])
        if tag_id < 0 or not 0 <= corner < CORNERS_PER_TAG:
            raise ToolError(f"{path}:{number}: tag_id {tag_id} / corner_idx {corner} out of range "
                            f"(tag_id >= 0, corner_idx 0..3)")
        cid = tag_id * CORNERS_PER_TAG + corner
        if cid in lines_of:
            raise ToolError(f"{path}:{number}: corner id {cid} (tag {tag_id}, corner {corner}) already on line "
                            f"{lines_of[cid]}")
        lines_of[cid] = number
        ids.append(cid)
        uv.append(values[0:2])
        points.append(values[2:5])
    order = np.argsort(np.array(ids, dtype=np.int64), kind="stable")
    return GridFrame(stamp, np.array(ids, dtype=np.int64)[order], np.array(uv, float).reshape(-1, 2)[order],
                     np.array(points, float).reshape(-1, 3)[order], path)


def read_camera_frames(cam_dir: Path) -> list[GridFrame]:
    """All `<stamp_ns>.csv` of one camera folder, in time order."""
    if not cam_dir.is_dir():
        raise ToolError(f"{cam_dir}: missing folder (AprilGrid detections, one <timestamp_ns>.csv per frame)")
    files = sorted(cam_dir.glob("*.csv"), key=_stamp_of_name)
    if not files:
        raise ToolError(f"{cam_dir}: no <timestamp_ns>.csv detection files")
    for a, b in zip(files, files[1:]):
        if _stamp_of_name(a) == _stamp_of_name(b):
            raise ToolError(f"{b}: same stamp as {a.name}")
    return [read_grid_frame(f) for f in files]


@dataclass
class ImuRows:
    """IMU rows kept as text (written unchanged) with their stamps."""
    stamps_ns: np.ndarray   # (N,) int64
    fields: list[list[str]]  # per row: wx, wy, wz, ax, ay, az as written


def read_april_imu(path: Path) -> ImuRows:
    if not path.is_file():
        raise ToolError(f"{path}: missing (IMU, {DETECTION_IMU_HEADER})")
    stamps, fields = [], []
    for number, line in enumerate(_header(path, DETECTION_IMU_HEADER)[1:], start=2):
        if not line.strip():
            continue
        row = [f.strip() for f in line.split(",")]
        if len(row) != 7:
            raise ToolError(f"{path}:{number}: expected 7 comma-separated columns, got {len(row)}")
        stamp = _int(path, number, "ts", row[0])
        if stamps and stamp <= stamps[-1]:
            what = "duplicate" if stamp == stamps[-1] else "unsorted"
            raise ToolError(f"{path}:{number}: {what} timestamp {stamp} (previous row {stamps[-1]})")
        parse_floats(path, number, row[1:])
        stamps.append(stamp)
        fields.append(row[1:])
    if not stamps:
        raise ToolError(f"{path}: no IMU rows")
    return ImuRows(np.array(stamps, dtype=np.int64), fields)


def load_cameras_config(config_path: Path) -> tuple[Camera, Camera]:
    """cam0 and cam1 of the project configuration, read by the simulator's loader (one reader of the file)."""
    from ..sim.render import load_cameras

    cams = load_cameras(config_path)[:2]
    return tuple(Camera(np.array([[c.fx, 0.0, c.cx], [0.0, c.fy, c.cy], [0.0, 0.0, 1.0]]),
                        np.asarray(c.dist, float), np.asarray(c.T_b_c, float)) for c in cams)


# --- pose from the grid -----------------------------------------------------------------------------------------

def _to_T(rvec: np.ndarray, tvec: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = cv2.Rodrigues(rvec)[0]
    T[:3, 3] = tvec.ravel()
    return T


def reprojection_errors_px(cam: Camera, frame: GridFrame, T_c_grid: np.ndarray) -> np.ndarray:
    """Distance [px] between each detected corner and the projection of its grid point."""
    rvec = cv2.Rodrigues(T_c_grid[:3, :3])[0]
    proj = cv2.projectPoints(frame.points, rvec, T_c_grid[:3, 3], cam.K, cam.dist)[0].reshape(-1, 2)
    return np.linalg.norm(proj - frame.uv, axis=1)


def _pnp(cam: Camera, frame: GridFrame) -> np.ndarray | None:
    """IPPE (planar target) for the start, then Levenberg-Marquardt on the pixel reprojection error."""
    obj, img = frame.points.astype(np.float64), frame.uv.astype(np.float64)
    try:
        ok, rvec, tvec = cv2.solvePnP(obj, img, cam.K, cam.dist, flags=cv2.SOLVEPNP_IPPE)
        if not ok:
            return None
        ok, rvec, tvec = cv2.solvePnP(obj, img, cam.K, cam.dist, rvec, tvec, useExtrinsicGuess=True,
                                      flags=cv2.SOLVEPNP_ITERATIVE)
    except cv2.error:  # IPPE refuses non-planar or degenerate (collinear) points
        return None
    if not ok or not np.all(np.isfinite(tvec)) or tvec.ravel()[2] <= 0:  # the grid must be in front
        return None
    return _to_T(rvec, tvec)


def solve_grid_pose(cam: Camera, frame: GridFrame, max_reproj_px: float = DEFAULT_MAX_REPROJ_PX) -> PoseResult:
    """T_c_grid of one frame, or the reason it is refused (too few corners, failed PnP, reprojection)."""
    n = len(frame)
    if n < MIN_CORNERS:
        return PoseResult(frame.stamp_ns, n, math.nan, None, REFUSE_FEW_CORNERS)
    T_c_grid = _pnp(cam, frame)
    if T_c_grid is None:
        return PoseResult(frame.stamp_ns, n, math.nan, None, REFUSE_PNP_FAILED)
    median = float(np.median(reprojection_errors_px(cam, frame, T_c_grid)))
    if median > max_reproj_px:
        return PoseResult(frame.stamp_ns, n, median, None, REFUSE_REPROJECTION)
    return PoseResult(frame.stamp_ns, n, median, T_c_grid)


def body_in_grid(T_c_grid: np.ndarray, T_b_c: np.ndarray) -> np.ndarray:
    """T_grid_body = T_grid_c * T_c_b = inv(T_c_grid) * inv(T_b_c)."""
    return np.linalg.inv(T_c_grid) @ np.linalg.inv(T_b_c)


def pose_difference(T_a: np.ndarray, T_b: np.ndarray) -> tuple[float, float]:
    """Translation distance [m] and rotation angle [deg] between two poses of the same frame."""
    d = np.linalg.inv(T_a) @ T_b
    angle = np.degrees(np.arccos(np.clip((np.trace(d[:3, :3]) - 1.0) / 2.0, -1.0, 1.0)))
    return float(np.linalg.norm(T_a[:3, 3] - T_b[:3, 3])), float(angle)


# --- writing ----------------------------------------------------------------------------------------------------

def write_features(path: Path, frames: list[tuple[int, GridFrame]]) -> int:
    """features.csv from (camera index, frame) pairs; rows sorted by stamp, camera, id. Returns the row count."""
    rows = 0
    with path.open("w") as out:
        out.write(FEATURES_HEADER + "\n")
        for cam, frame in sorted(frames, key=lambda cf: (cf[1].stamp_ns, cf[0])):
            for cid, (u, v) in zip(frame.ids, frame.uv):
                out.write(f"{frame.stamp_ns},{cam},{int(cid)},{float(u)!r},{float(v)!r}\n")
            rows += len(frame)
    return rows


def write_asl_imu(path: Path, imu: ImuRows) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w") as out:
        out.write(ASL_IMU_HEADER + "\n")
        for stamp, fields in zip(imu.stamps_ns, imu.fields):
            out.write(f"{int(stamp)}," + ",".join(fields) + "\n")


def write_body_tum(path: Path, results: list[PoseResult], T_b_c: np.ndarray) -> int:
    """TUM file of T_grid_body for the accepted frames; returns the pose count."""
    accepted = [r for r in results if r.T_c_grid is not None]
    poses = [body_in_grid(r.T_c_grid, T_b_c) for r in accepted]
    stamps = np.array([r.stamp_ns for r in accepted], dtype=np.int64)
    positions = np.array([T[:3, 3] for T in poses]).reshape(-1, 3)
    quats = Rotation.from_matrix(np.array([T[:3, :3] for T in poses])).as_quat() if poses else np.empty((0, 4))
    write_tum_ns(path, stamps, positions, quats)
    return len(accepted)


# --- summary ----------------------------------------------------------------------------------------------------

def stereo_matches(frames0: list[GridFrame], frames1: list[GridFrame]) -> dict[int, int]:
    """cam0 stamp -> number of corner ids seen by both cameras (frames paired within asl.PAIR_TOLERANCE_NS)."""
    by_stamp1 = {f.stamp_ns: f for f in frames1}
    stamps1 = np.array(sorted(by_stamp1), dtype=np.int64)
    matches = {}
    for f0 in frames0:
        k = int(np.argmin(np.abs(stamps1 - f0.stamp_ns)))
        if abs(int(stamps1[k]) - f0.stamp_ns) <= PAIR_TOLERANCE_NS:
            matches[f0.stamp_ns] = int(np.intersect1d(f0.ids, by_stamp1[int(stamps1[k])].ids).size)
    return matches


def camera_summary(frames: list[GridFrame], results: list[PoseResult]) -> dict:
    refused: dict[str, int] = {REFUSE_FEW_CORNERS: 0, REFUSE_PNP_FAILED: 0, REFUSE_REPROJECTION: 0}
    for r in results:
        if r.refused:
            refused[r.refused] += 1
    accepted = [r.median_px for r in results if r.T_c_grid is not None]
    solved = [r.median_px for r in results if math.isfinite(r.median_px)]
    return {"frames": len(frames), "observations": int(sum(len(f) for f in frames)),
            "frames_with_gt": len(accepted), "refused": refused,
            "median_reprojection_px_gt_frames": float(np.median(accepted)) if accepted else None,
            "max_frame_median_px_gt_frames": float(np.max(accepted)) if accepted else None,
            "median_reprojection_px_all_solved": float(np.median(solved)) if solved else None}


def stereo_agreement(res0: list[PoseResult], res1: list[PoseResult], cam0: Camera, cam1: Camera) -> dict:
    """Body pose from cam0 against body pose from cam1, same stamps, both accepted: medians in mm and deg."""
    by1 = {r.stamp_ns: r for r in res1 if r.T_c_grid is not None}
    diffs = [pose_difference(body_in_grid(r.T_c_grid, cam0.T_b_c), body_in_grid(by1[r.stamp_ns].T_c_grid,
                                                                                cam1.T_b_c))
             for r in res0 if r.T_c_grid is not None and r.stamp_ns in by1]
    if not diffs:
        return {"frames": 0}
    d = np.array(diffs)
    return {"frames": len(d), "median_mm": float(np.median(d[:, 0]) * 1e3), "median_deg": float(np.median(d[:, 1])),
            "p90_mm": float(np.percentile(d[:, 0], 90) * 1e3), "p90_deg": float(np.percentile(d[:, 1], 90))}


# --- the command ------------------------------------------------------------------------------------------------

def april_to_features(april_dir: str | Path, out_dir: str | Path, config_path: str | Path,
                      max_reproj_px: float = DEFAULT_MAX_REPROJ_PX) -> dict:
    """Convert one detection folder; returns the summary written to april2features.json."""
    april_dir, out_dir, config_path = Path(april_dir), Path(out_dir), Path(config_path)
    if not april_dir.is_dir():
        raise ToolError(f"{april_dir}: no such folder")
    if not max_reproj_px > 0:
        raise ToolError(f"--max-reproj-px must be positive, got {max_reproj_px}")
    cam0, cam1 = load_cameras_config(config_path)
    frames0 = read_camera_frames(april_dir / "cam0")
    frames1 = read_camera_frames(april_dir / "cam1")
    imu = read_april_imu(april_dir / "imu0.csv")

    out_dir.mkdir(parents=True, exist_ok=True)
    rows = write_features(out_dir / "features.csv", [(0, f) for f in frames0] + [(1, f) for f in frames1])
    write_asl_imu(out_dir / "imu0" / "data.csv", imu)
    res0 = [solve_grid_pose(cam0, f, max_reproj_px) for f in frames0]
    res1 = [solve_grid_pose(cam1, f, max_reproj_px) for f in frames1]
    write_body_tum(out_dir / "groundtruth.tum", res0, cam0.T_b_c)
    write_body_tum(out_dir / "groundtruth_cam1.tum", res1, cam1.T_b_c)

    stamps0, stamps1 = [f.stamp_ns for f in frames0], [f.stamp_ns for f in frames1]
    matches = stereo_matches(frames0, frames1)
    summary = {
        "april_dir": str(april_dir), "config": str(config_path), "max_reproj_px": max_reproj_px,
        "min_corners": MIN_CORNERS, "frames_total": len(set(stamps0) | set(stamps1)),
        "cam0_cam1_stamps_identical": stamps0 == stamps1, "feature_rows": rows, "imu_rows": len(imu.stamps_ns),
        "stereo_matches": int(sum(matches.values())), "stereo_frames": len(matches),
        "cam0": camera_summary(frames0, res0), "cam1": camera_summary(frames1, res1),
        "cam0_cam1_body_agreement": stereo_agreement(res0, res1, cam0, cam1),
        "frames": _per_frame(frames0, frames1, res0, res1, matches),
    }
    (out_dir / "april2features.json").write_text(json.dumps(summary, indent=1))
    return summary


def _per_frame(frames0, frames1, res0, res1, matches) -> list[dict]:
    rows: dict[int, dict] = {}
    for cam, frames, results in ((0, frames0, res0), (1, frames1, res1)):
        for f, r in zip(frames, results):
            row = rows.setdefault(f.stamp_ns, {"stamp_ns": f.stamp_ns})
            row[f"cam{cam}_corners"] = len(f)
            row[f"cam{cam}_median_px"] = r.median_px if math.isfinite(r.median_px) else None
            row[f"cam{cam}_gt"] = r.T_c_grid is not None
            if r.refused:
                row[f"cam{cam}_refused"] = r.refused
    for stamp, n in matches.items():
        rows[stamp]["stereo_matches"] = n
    return [rows[s] for s in sorted(rows)]
