"""euroc2bag on the real excerpt, ASL -> bag -> ASL round trip, clipping, bag2tum, bad input."""
from __future__ import annotations

import cv2
import numpy as np
import pytest
from rosbags.rosbag1 import Reader, Writer
from scipy.spatial.transform import Rotation as Rot
from test_dataset_asl import FRAME_NS, T0, write_asl

from vins_py_tools.cli import main
from vins_py_tools.dataset.asl import read_asl
from vins_py_tools.dataset.bag import TYPESTORE, asl_to_bag, bag_poses, bag_to_asl, sidecar_paths
from vins_py_tools.errors import ToolError
from vins_py_tools.eval.trajectory import load_trajectory


def _read_bag(path):
    """topic -> list of (bag time, message)."""
    out = {}
    with Reader(path) as reader:
        for conn, t, raw in reader.messages():
            out.setdefault(conn.topic, []).append((t, TYPESTORE.deserialize_ros1(raw, conn.msgtype)))
    return out


def _ns(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def _csv_stamps(path):
    return [int(line.split(",")[0]) for line in path.read_text().splitlines() if line and not line.startswith("#")]


@pytest.fixture(scope="module")
def micro_bag(euroc_micro, tmp_path_factory):
    bag = tmp_path_factory.mktemp("bag") / "micro.bag"
    report = asl_to_bag(euroc_micro, bag)
    return bag, report, _read_bag(bag)


def test_micro_pairs_imu_window_and_stamps(euroc_micro, micro_bag):
    bag, report, topics = micro_bag
    mav0 = euroc_micro / "mav0"
    assert report["pairs"] == 95
    assert report["quirks"]["cam1_rows"] == 99 and report["quirks"]["cam1_missing_png"] == 4
    cam0 = _csv_stamps(mav0 / "cam0" / "data.csv")
    t0, t1 = cam0[0], cam0[-1]
    imu_csv = np.loadtxt(mav0 / "imu0" / "data.csv", delimiter=",", comments="#", dtype=np.float64)
    imu_ns = np.array(_csv_stamps(mav0 / "imu0" / "data.csv"), dtype=np.int64)
    in_window = (imu_ns >= t0 - 1_000_000_000) & (imu_ns <= t1)
    assert in_window.sum() == 941 == report["imu_messages"] == len(topics["/imu0"])
    assert [_ns(m) for _, m in topics["/imu0"]] == imu_ns[in_window].tolist()
    got = np.array([[m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z, m.linear_acceleration.x,
                     m.linear_acceleration.y, m.linear_acceleration.z] for _, m in topics["/imu0"]])
    np.testing.assert_array_equal(got, imu_csv[in_window, 1:7])
    for topic, fid in (("/cam0/image_raw", "cam0"), ("/cam1/image_raw", "cam1")):
        assert [_ns(m) for _, m in topics[topic]] == cam0
        assert {m.header.frame_id for _, m in topics[topic]} == {fid}
    for msgs in topics.values():  # bag time is the header stamp
        assert all(t == _ns(m) for t, m in msgs)
    gt_ns = np.array(_csv_stamps(mav0 / "state_groundtruth_estimate0" / "data.csv"))
    assert len(topics["/gt/pose"]) == 733 == int(((gt_ns >= t0 - 1_000_000_000) & (gt_ns <= t1)).sum())
    assert _ns(topics["/gt/pose"][0][1]) - t0 == 1_040_000_000   # original GT starts 1.04 s late


def test_micro_image_bytes_equal_png_pixels(euroc_micro, micro_bag):
    _, _, topics = micro_bag
    for topic, cam in (("/cam0/image_raw", "cam0"), ("/cam1/image_raw", "cam1")):
        for _, msg in topics[topic]:
            png = cv2.imread(str(euroc_micro / "mav0" / cam / "data" / f"{_ns(msg)}.png"), cv2.IMREAD_UNCHANGED)
            assert (msg.encoding, msg.width, msg.height, msg.step) == ("mono8", 752, 480, 752)
            assert np.array_equal(np.asarray(msg.data).reshape(480, 752), png)


def test_micro_groundtruth_tum_beside_bag(micro_bag):
    bag, report, _ = micro_bag
    gt_tum, report_json = sidecar_paths(bag)
    assert report["gt_tum"] == str(gt_tum) and report_json.is_file()
    t, p, q = load_trajectory(gt_tum)
    assert len(t) == 733
    assert t[0] == pytest.approx(1403715274.302142976, abs=1e-6)
    assert p[0].tolist() == [0.878612, 2.14247, 0.947262]


def test_round_trip_is_lossless(tmp_path):
    src = write_asl(tmp_path / "src", n=8, right_offsets_ns={2: 1_000_000}, drop_right=(5,))
    report = asl_to_bag(src, tmp_path / "rt.bag", clip=False)
    assert report["pairs"] == 7
    back = bag_to_asl(tmp_path / "rt.bag", tmp_path / "back")
    assert back["counts"]["/cam0/image_raw"] == 7 and back["counts"]["/imu0"] == 600
    a, b = read_asl(src), read_asl(tmp_path / "back")
    assert [p.stamp_ns for p in b.pairs] == [p.stamp_ns for p in a.pairs]
    for pa, pb in zip(a.pairs, b.pairs):
        assert np.array_equal(cv2.imread(str(pa.left.path), 0), cv2.imread(str(pb.left.path), 0))
        assert np.array_equal(cv2.imread(str(pa.right.path), 0), cv2.imread(str(pb.right.path), 0))
    # the 1 ms-late right frame carries the left stamp in the bag (stereo messages must share a stamp)
    assert b.quirks["paired_inexact"] == 0 and a.quirks["paired_inexact"] == 1
    np.testing.assert_array_equal(a.imu.stamps_ns, b.imu.stamps_ns)
    np.testing.assert_array_equal(a.imu.gyro, b.imu.gyro)
    np.testing.assert_array_equal(a.imu.acc, b.imu.acc)
    np.testing.assert_array_equal(a.groundtruth.stamps_ns, b.groundtruth.stamps_ns)
    np.testing.assert_array_equal(a.groundtruth.positions, b.groundtruth.positions)
    np.testing.assert_array_equal(a.groundtruth.quats_xyzw, b.groundtruth.quats_xyzw)


def test_clip_start_end(tmp_path):
    src = write_asl(tmp_path / "src", n=6)   # images T0+1 s .. +1.25 s, IMU 200 Hz and GT 100 Hz from T0 for 3 s
    r = asl_to_bag(src, tmp_path / "clip.bag")
    assert r["imu_messages"] == 251 and r["gt_messages"] == 126   # [first image - 1 s, last image]
    r = asl_to_bag(src, tmp_path / "all.bag", clip=False)
    assert r["imu_messages"] == 600 and r["gt_messages"] == 300
    r = asl_to_bag(src, tmp_path / "cut.bag", start=0.1, end=0.2)
    assert r["pairs"] == 3 and r["first_image_ns"] == T0 + 1_000_000_000 + 2 * FRAME_NS
    assert r["imu_messages"] == 200 + 20 + 1
    with pytest.raises(ToolError, match="no stereo pair between --start 5.0"):
        asl_to_bag(src, tmp_path / "none.bag", start=5.0)


def test_cli_euroc2bag(tmp_path, capsys):
    src = write_asl(tmp_path / "src", n=5, extra_right_rows=2)
    assert main(["euroc2bag", str(src), str(tmp_path / "o.bag"), "--quiet"]) == 0
    out = capsys.readouterr()
    assert "5 stereo pairs" in out.out and "cam1 7 rows / 2 PNGs missing" in out.out
    assert "writing" not in out.err   # --quiet: no progress bar
    assert main(["euroc2bag", str(tmp_path / "missing"), str(tmp_path / "o.bag")]) == 2
    assert "missing: no such folder" in capsys.readouterr().err


def test_colour_png_is_refused_with_its_name(tmp_path):
    src = write_asl(tmp_path / "src", n=3)
    png = sorted((src / "mav0" / "cam1" / "data").glob("*.png"))[1]
    cv2.imwrite(str(png), np.zeros((24, 32, 3), np.uint8))
    with pytest.raises(ToolError, match=rf"{png}: expected an 8-bit single-channel PNG"):
        asl_to_bag(src, tmp_path / "o.bag")


def _pose_bag(path, stamps_ns, positions, quats):
    T = TYPESTORE.types
    with Writer(path) as w:
        c_odom = w.add_connection("/odom", "nav_msgs/msg/Odometry", typestore=TYPESTORE)
        c_pose = w.add_connection("/pose", "geometry_msgs/msg/PoseStamped", typestore=TYPESTORE)
        c_path = w.add_connection("/path", "nav_msgs/msg/Path", typestore=TYPESTORE)
        c_imu = w.add_connection("/imu", "sensor_msgs/msg/Imu", typestore=TYPESTORE)
        poses = []
        for k, (t, p, q) in enumerate(zip(stamps_ns, positions, quats)):
            header = T["std_msgs/msg/Header"](seq=k, stamp=T["builtin_interfaces/msg/Time"](
                sec=int(t // 10**9), nanosec=int(t % 10**9)), frame_id="world")
            pose = T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](x=p[0], y=p[1], z=p[2]),
                                               orientation=T["geometry_msgs/msg/Quaternion"](
                                                   x=q[0], y=q[1], z=q[2], w=q[3]))
            ps = T["geometry_msgs/msg/PoseStamped"](header=header, pose=pose)
            poses.append(ps)
            odom = T["nav_msgs/msg/Odometry"](
                header=header, child_frame_id="body",
                pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
                twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=T["geometry_msgs/msg/Twist"](
                    linear=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
                    angular=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)), covariance=np.zeros(36)))
            w.write(c_odom, int(t), TYPESTORE.serialize_ros1(odom, "nav_msgs/msg/Odometry"))
            w.write(c_pose, int(t), TYPESTORE.serialize_ros1(ps, "geometry_msgs/msg/PoseStamped"))
            path_msg = T["nav_msgs/msg/Path"](header=header, poses=list(poses))
            w.write(c_path, int(t), TYPESTORE.serialize_ros1(path_msg, "nav_msgs/msg/Path"))
        w.write(c_imu, int(stamps_ns[0]), b"")


def test_bag2tum_odometry_pose_and_path(tmp_path, capsys):
    rng = np.random.default_rng(1)
    stamps = T0 + np.arange(20, dtype=np.int64) * 33_333_333
    pos = rng.normal(size=(20, 3))
    quats = Rot.random(20, random_state=2).as_quat()
    _pose_bag(tmp_path / "p.bag", stamps, pos, quats)
    for topic in ("/odom", "/pose", "/path"):
        out = tmp_path / f"{topic[1:]}.tum"
        assert main(["bag2tum", str(tmp_path / "p.bag"), topic, str(out)]) == 0
        t, p, q = load_trajectory(out)
        assert len(t) == 20
        # stamps are written exactly (seconds.nanoseconds), floats at 1.5e9 s would lose ~100 ns
        text_ns = [int(line.split()[0].replace(".", "")) for line in out.read_text().splitlines()[1:]]
        assert text_ns == stamps.tolist()
        np.testing.assert_allclose(p, pos, atol=1e-9)
        np.testing.assert_allclose(np.abs(np.sum(q * quats, axis=1)), 1.0, atol=1e-9)
    capsys.readouterr()
    assert main(["bag2tum", str(tmp_path / "p.bag"), "/imu", str(tmp_path / "x.tum")]) == 2
    assert "topic /imu has type sensor_msgs/msg/Imu" in capsys.readouterr().err
    with pytest.raises(ToolError, match=r"p.bag: no topic /nope \(has \['/imu', '/odom', '/path', '/pose'\]\)"):
        bag_poses(tmp_path / "p.bag", "/nope")
    with pytest.raises(ToolError, match="no such bag file"):
        bag_poses(tmp_path / "missing.bag", "/odom")
    (tmp_path / "junk.bag").write_bytes(b"not a bag at all")
    with pytest.raises(ToolError, match="junk.bag: not a readable ROS 1 bag"):
        bag_poses(tmp_path / "junk.bag", "/odom")
    bad = stamps.copy()
    bad[7] = bad[6]
    _pose_bag(tmp_path / "dup.bag", bad, pos, quats)
    with pytest.raises(ToolError, match=r"dup.bag: topic /odom pose 8: duplicate stamp"):
        bag_poses(tmp_path / "dup.bag", "/odom")
