"""ROS 1 bags written and read with rosbags (no ROS install): ASL -> bag, bag -> ASL, pose topics -> TUM.

Topics: /cam0/image_raw, /cam1/image_raw (sensor_msgs/Image mono8, frame ids cam0/cam1), /imu0 (sensor_msgs/Imu,
frame imu0, orientation unknown: covariance[0] = -1 as REP 145 asks), /gt/pose (geometry_msgs/PoseStamped, frame
world). Each message's bag time equals its header stamp, which equals the ASL nanoseconds.
"""
from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
from rosbags.rosbag1 import Reader, ReaderError, Writer
from rosbags.typesys import Stores, get_typestore

from ..errors import ToolError
from ..eval.trajectory import write_tum_ns
from .asl import AslDataset, GroundTruth, ImuData, read_asl

TOPIC_CAM0, TOPIC_CAM1, TOPIC_IMU, TOPIC_GT = "/cam0/image_raw", "/cam1/image_raw", "/imu0", "/gt/pose"
IMAGE, IMU, POSE = "sensor_msgs/msg/Image", "sensor_msgs/msg/Imu", "geometry_msgs/msg/PoseStamped"
ODOMETRY, PATH = "nav_msgs/msg/Odometry", "nav_msgs/msg/Path"
CLIP_BEFORE_NS = 1_000_000_000  # IMU and ground truth kept from 1 s before the first image

TYPESTORE = get_typestore(Stores.ROS1_NOETIC)
_T = TYPESTORE.types


def sidecar_paths(out_bag: Path) -> tuple[Path, Path]:
    """Ground-truth TUM and JSON report written beside the bag: X.bag -> X.gt.tum, X.report.json."""
    stem = out_bag.with_suffix("")
    return Path(f"{stem}.gt.tum"), Path(f"{stem}.report.json")


def _header(stamp_ns: int, frame_id: str, seq: int):
    stamp = _T["builtin_interfaces/msg/Time"](sec=int(stamp_ns // 1_000_000_000), nanosec=int(stamp_ns % 1_000_000_000))
    return _T["std_msgs/msg/Header"](seq=seq, stamp=stamp, frame_id=frame_id)


def _stamp_ns(header) -> int:
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def load_mono8(path: Path) -> np.ndarray:
    img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if img is None:
        raise ToolError(f"{path}: unreadable image")
    if img.ndim != 2 or img.dtype != np.uint8:
        raise ToolError(f"{path}: expected an 8-bit single-channel PNG, got shape {img.shape} {img.dtype}")
    return img


def _image_msg(img: np.ndarray, stamp_ns: int, frame_id: str, seq: int):
    h, w = img.shape
    return _T[IMAGE](header=_header(stamp_ns, frame_id, seq), height=h, width=w, encoding="mono8", is_bigendian=0,
                     step=w, data=np.ascontiguousarray(img).reshape(-1))


def _imu_msg(stamp_ns: int, gyro: np.ndarray, acc: np.ndarray, seq: int):
    v3, q = _T["geometry_msgs/msg/Vector3"], _T["geometry_msgs/msg/Quaternion"]
    unknown = np.zeros(9)
    unknown[0] = -1.0
    return _T[IMU](header=_header(stamp_ns, "imu0", seq), orientation=q(x=0.0, y=0.0, z=0.0, w=1.0),
                   orientation_covariance=unknown,
                   angular_velocity=v3(x=float(gyro[0]), y=float(gyro[1]), z=float(gyro[2])),
                   angular_velocity_covariance=np.zeros(9),
                   linear_acceleration=v3(x=float(acc[0]), y=float(acc[1]), z=float(acc[2])),
                   linear_acceleration_covariance=np.zeros(9))


def _pose_msg(stamp_ns: int, p: np.ndarray, q_xyzw: np.ndarray, seq: int):
    point, quat = _T["geometry_msgs/msg/Point"], _T["geometry_msgs/msg/Quaternion"]
    pose = _T["geometry_msgs/msg/Pose"](position=point(x=float(p[0]), y=float(p[1]), z=float(p[2])),
                                        orientation=quat(x=float(q_xyzw[0]), y=float(q_xyzw[1]),
                                                         z=float(q_xyzw[2]), w=float(q_xyzw[3])))
    return _T[POSE](header=_header(stamp_ns, "world", seq), pose=pose)


def select_pairs(ds: AslDataset, start: float | None, end: float | None) -> list:
    """Pairs within [start, end] seconds after the first stereo pair."""
    t_first = ds.pairs[0].stamp_ns
    # integer nanoseconds: a float64 near 1.4e18 resolves only 256 ns
    lo = None if start is None else t_first + int(round(start * 1e9))
    hi = None if end is None else t_first + int(round(end * 1e9))
    pairs = [p for p in ds.pairs if (lo is None or p.stamp_ns >= lo) and (hi is None or p.stamp_ns <= hi)]
    if not pairs:
        raise ToolError(f"{ds.root}: no stereo pair between --start {start} and --end {end} "
                        f"(images span {ds.quirks['image_span_s']:.2f} s)")
    return pairs


def asl_to_bag(asl_root: str | Path, out_bag: str | Path, start: float | None = None, end: float | None = None,
               clip: bool = True, progress: bool = False) -> dict:
    """Write the ASL folder as a ROS 1 bag; returns the report (pairs, quirks, counts, sidecar paths)."""
    ds = read_asl(asl_root)
    out_bag = Path(out_bag)
    pairs = select_pairs(ds, start, end)
    t0, t1 = pairs[0].stamp_ns, pairs[-1].stamp_ns
    imu: ImuData = ds.imu.window(t0 - CLIP_BEFORE_NS, t1) if clip else ds.imu
    gt: GroundTruth | None = ds.groundtruth
    if gt is not None and clip:
        gt = gt.window(t0 - CLIP_BEFORE_NS, t1)

    # one time-ordered stream of (stamp, kind, index); images before IMU at equal stamps
    events = [(p.stamp_ns, 0, k) for k, p in enumerate(pairs)]
    events += [(int(s), 1, k) for k, s in enumerate(imu.stamps_ns)]
    if gt is not None:
        events += [(int(s), 2, k) for k, s in enumerate(gt.stamps_ns)]
    events.sort()

    out_bag.parent.mkdir(parents=True, exist_ok=True)
    if out_bag.exists():
        out_bag.unlink()
    iterator = events
    if progress:
        from tqdm import tqdm

        iterator = tqdm(events, desc=f"writing {out_bag.name}", unit="msg")
    with Writer(out_bag) as writer:
        c0 = writer.add_connection(TOPIC_CAM0, IMAGE, typestore=TYPESTORE)
        c1 = writer.add_connection(TOPIC_CAM1, IMAGE, typestore=TYPESTORE)
        ci = writer.add_connection(TOPIC_IMU, IMU, typestore=TYPESTORE)
        cg = writer.add_connection(TOPIC_GT, POSE, typestore=TYPESTORE) if gt is not None and len(gt) else None
        for stamp, kind, k in iterator:
            if kind == 0:
                pair = pairs[k]
                for conn, frame, fid in ((c0, pair.left, "cam0"), (c1, pair.right, "cam1")):
                    msg = _image_msg(load_mono8(frame.path), stamp, fid, k)
                    writer.write(conn, stamp, TYPESTORE.serialize_ros1(msg, IMAGE))
            elif kind == 1:
                msg = _imu_msg(stamp, imu.gyro[k], imu.acc[k], k)
                writer.write(ci, stamp, TYPESTORE.serialize_ros1(msg, IMU))
            else:
                msg = _pose_msg(stamp, gt.positions[k], gt.quats_xyzw[k], k)
                writer.write(cg, stamp, TYPESTORE.serialize_ros1(msg, POSE))

    gt_tum, report_json = sidecar_paths(out_bag)
    if gt is not None and len(gt):
        unit = gt.quats_xyzw / np.linalg.norm(gt.quats_xyzw, axis=1, keepdims=True)
        write_tum_ns(gt_tum, gt.stamps_ns, gt.positions, unit)
    report = {
        "asl": str(ds.root), "bag": str(out_bag), "pairs": len(pairs), "clip": clip,
        "window_ns": [int(t0 - CLIP_BEFORE_NS) if clip else None, int(t1) if clip else None],
        "first_image_ns": int(t0), "last_image_ns": int(t1),
        "imu_messages": len(imu), "imu_rows_in_file": len(ds.imu),
        "gt_messages": 0 if gt is None else len(gt),
        "gt_rows_in_file": 0 if ds.groundtruth is None else len(ds.groundtruth),
        "gt_tum": str(gt_tum) if gt is not None and len(gt) else None,
        "quirks": ds.quirks, "messages": ds.messages,
        "cam0_stamps_ns": [p.left.stamp_ns for p in pairs],
        "cam1_asl_stamps_ns": [p.right.stamp_ns for p in pairs],
    }
    report_json.write_text(json.dumps(report, indent=1))
    report["report_json"] = str(report_json)
    return report


def _open_reader(bag: Path) -> Reader:
    if not bag.is_file():
        raise ToolError(f"{bag}: no such bag file")
    try:
        reader = Reader(bag)
        reader.open()
    except ReaderError as exc:
        raise ToolError(f"{bag}: not a readable ROS 1 bag ({exc})") from None
    return reader


def _csv_floats(*values) -> str:
    """Shortest text that reads back to the same float64 (lossless round trip)."""
    return ",".join(repr(float(v)) for v in values)


def bag_to_asl(bag: str | Path, out_root: str | Path) -> dict:
    """Write the standard topics of a bag as an ASL folder (PNG images, csv IMU and ground-truth poses)."""
    bag, out_root = Path(bag), Path(out_root)
    mav0 = out_root / "mav0"
    counts = {TOPIC_CAM0: 0, TOPIC_CAM1: 0, TOPIC_IMU: 0, TOPIC_GT: 0}
    reader = _open_reader(bag)
    try:
        conns = [c for c in reader.connections if c.topic in counts]
        topics = {c.topic for c in conns}
        for needed in (TOPIC_CAM0, TOPIC_CAM1, TOPIC_IMU):
            if needed not in topics:
                raise ToolError(f"{bag}: topic {needed} missing (has {sorted(c.topic for c in reader.connections)})")
        for name in ("cam0/data", "cam1/data", "imu0"):
            (mav0 / name).mkdir(parents=True, exist_ok=True)
        cam_csv = {TOPIC_CAM0: (mav0 / "cam0/data.csv").open("w"), TOPIC_CAM1: (mav0 / "cam1/data.csv").open("w")}
        imu_csv = (mav0 / "imu0/data.csv").open("w")
        gt_csv = None
        for f in cam_csv.values():
            f.write("#timestamp [ns],filename\n")
        imu_csv.write("#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
                      "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n")
        for conn, _, raw in reader.messages(connections=conns):
            msg = TYPESTORE.deserialize_ros1(raw, conn.msgtype)
            stamp = _stamp_ns(msg.header)
            counts[conn.topic] += 1
            if conn.topic in cam_csv:
                if msg.encoding != "mono8":
                    raise ToolError(f"{bag}: {conn.topic} message {counts[conn.topic]} has encoding "
                                    f"{msg.encoding!r}, expected mono8")
                img = np.asarray(msg.data, dtype=np.uint8).reshape(msg.height, msg.step)[:, :msg.width]
                cam = "cam0" if conn.topic == TOPIC_CAM0 else "cam1"
                cv2.imwrite(str(mav0 / cam / "data" / f"{stamp}.png"), img)
                cam_csv[conn.topic].write(f"{stamp},{stamp}.png\n")
            elif conn.topic == TOPIC_IMU:
                w, a = msg.angular_velocity, msg.linear_acceleration
                imu_csv.write(f"{stamp},{_csv_floats(w.x, w.y, w.z, a.x, a.y, a.z)}\n")
            else:
                if gt_csv is None:
                    (mav0 / "state_groundtruth_estimate0").mkdir(parents=True, exist_ok=True)
                    gt_csv = (mav0 / "state_groundtruth_estimate0/data.csv").open("w")
                    gt_csv.write("#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], "
                                 "q_RS_y [], q_RS_z []\n")
                p, q = msg.pose.position, msg.pose.orientation
                gt_csv.write(f"{stamp},{_csv_floats(p.x, p.y, p.z, q.w, q.x, q.y, q.z)}\n")
        for f in [*cam_csv.values(), imu_csv] + ([gt_csv] if gt_csv else []):
            f.close()
    finally:
        reader.close()
    return {"bag": str(bag), "asl": str(out_root), "counts": counts}


def bag_poses(bag: str | Path, topic: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Stamps [ns], positions and quaternions x, y, z, w of an Odometry, PoseStamped or Path topic.

    A Path topic is read from its last message (the whole path as finally published).
    """
    bag = Path(bag)
    reader = _open_reader(bag)
    stamps, pos, quat = [], [], []
    try:
        conns = [c for c in reader.connections if c.topic == topic]
        if not conns:
            raise ToolError(f"{bag}: no topic {topic} (has {sorted({c.topic for c in reader.connections})})")
        msgtype = conns[0].msgtype
        if msgtype not in (ODOMETRY, POSE, PATH):
            raise ToolError(f"{bag}: topic {topic} has type {msgtype}; expected nav_msgs/Odometry, "
                            f"geometry_msgs/PoseStamped or nav_msgs/Path")
        last_path = None
        for conn, _, raw in reader.messages(connections=conns):
            msg = TYPESTORE.deserialize_ros1(raw, conn.msgtype)
            if msgtype == PATH:
                last_path = msg
                continue
            pose = msg.pose.pose if msgtype == ODOMETRY else msg.pose
            stamps.append(_stamp_ns(msg.header))
            pos.append((pose.position.x, pose.position.y, pose.position.z))
            quat.append((pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w))
        if last_path is not None:
            for ps in last_path.poses:
                stamps.append(_stamp_ns(ps.header))
                pos.append((ps.pose.position.x, ps.pose.position.y, ps.pose.position.z))
                quat.append((ps.pose.orientation.x, ps.pose.orientation.y, ps.pose.orientation.z,
                             ps.pose.orientation.w))
    finally:
        reader.close()
    if not stamps:
        raise ToolError(f"{bag}: topic {topic} holds no poses")
    stamps = np.array(stamps, dtype=np.int64)
    pos, quat = np.array(pos, dtype=float), np.array(quat, dtype=float)
    bad = np.flatnonzero(np.diff(stamps) <= 0)
    if bad.size:
        k = int(bad[0]) + 1
        what = "duplicate" if stamps[k] == stamps[k - 1] else "unsorted"
        raise ToolError(f"{bag}: topic {topic} pose {k + 1}: {what} stamp {stamps[k]}")
    finite = np.isfinite(pos).all(axis=1) & np.isfinite(quat).all(axis=1)
    if not finite.all():
        raise ToolError(f"{bag}: topic {topic} pose {int(np.flatnonzero(~finite)[0]) + 1}: NaN value")
    norms = np.linalg.norm(quat, axis=1)
    if (np.abs(norms - 1.0) > 1e-2).any():
        k = int(np.flatnonzero(np.abs(norms - 1.0) > 1e-2)[0])
        raise ToolError(f"{bag}: topic {topic} pose {k + 1}: quaternion norm {norms[k]:.4f} is not 1")
    return stamps, pos, quat / norms[:, None]


def bag_to_tum(bag: str | Path, topic: str, out_txt: str | Path) -> int:
    stamps, pos, quat = bag_poses(bag, topic)
    write_tum_ns(out_txt, stamps, pos, quat)
    return len(stamps)
