#!/usr/bin/python3
"""rostest checker of the estimator's ROS outputs (issue 5 "Outputs", paper 3.1), fed by a bag played into the
pipeline launch: every topic is published, and the topics agree with each other and with the config.

  /vins_estimator/odometry       window rate, frame ids ~world_frame / ~body_frame
  /vins_estimator/imu_propagate  IMU rate: more messages than odometry, stamps increasing
  /vins_estimator/path           grows by one pose per odometry message; its poses are the odometry poses
  /vins_estimator/point_cloud    the window's landmarks: non-empty, finite, within ~max_landmark_range [m]
  /vins_estimator/extrinsic      T_b_c0, T_b_c1 equal to body_T_cam of the config (estimate_extrinsic: false)
  /vins_estimator/bias           the biases the tracker reads: finite, within the config's failure bounds
  /vins_estimator/timing         8 values, the labelled layout, total >= each module, stamps of odometry
  tf ~world_frame -> ~body_frame the odometry pose at its stamp
  ~output_dir/trajectory.tum     one line per odometry message (same stamps and positions)

Debian's python3 with rospy, numpy and yaml only (Debian has no python tf: /tf is decoded from its bytes).
"""
import io
import math
import struct
import os
import sys
import threading
import time
import unittest

import numpy as np
import rospy
import rostest
import yaml
from geometry_msgs.msg import PoseArray, TransformStamped
from nav_msgs.msg import Odometry, Path
from sensor_msgs.msg import Imu, PointCloud
from std_msgs.msg import Float64MultiArray

PKG = "vins_estimator"
TIMING_LABEL = "stamp_sec,stamp_nsec,triangulation_ms,local_ba_ms,marginalization_ms,total_ms,keyframe,num_landmarks"


def quat_to_rot(x, y, z, w):
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


class OutputsTest(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.odom, self.prop, self.paths, self.clouds, self.ext, self.bias, self.timing = [], [], [], [], [], [], []
        self.tf = {}  # stamp (ns) -> (translation, quaternion) of world -> body from /tf
        self.last_wall = None
        self.world = rospy.get_param("~world_frame", "world")
        self.body = rospy.get_param("~body_frame", "body")
        sub = rospy.Subscriber
        self.subs = [
            sub("/vins_estimator/odometry", Odometry, self.odom_cb, queue_size=1000),
            sub("/vins_estimator/imu_propagate", Odometry, self.prop_cb, queue_size=5000),
            sub("/vins_estimator/path", Path, self.keep(self.paths), queue_size=100),
            sub("/vins_estimator/point_cloud", PointCloud, self.keep(self.clouds), queue_size=100),
            sub("/vins_estimator/extrinsic", PoseArray, self.keep(self.ext), queue_size=100),
            sub("/vins_estimator/bias", Imu, self.keep(self.bias), queue_size=1000),
            sub("/vins_estimator/timing", Float64MultiArray, self.keep(self.timing), queue_size=1000),
            sub("/tf", rospy.AnyMsg, self.tf_cb, queue_size=1000),
        ]

    def keep(self, store):
        def cb(m):
            with self.lock:
                store.append(m)
        return cb

    def odom_cb(self, m):
        with self.lock:
            self.odom.append(m)
            self.last_wall = time.time()

    def prop_cb(self, m):
        with self.lock:
            self.prop.append(m.header.stamp.to_sec())

    def tf_cb(self, raw):
        """tf2_msgs/TFMessage: uint32 count, then geometry_msgs/TransformStamped each."""
        data = raw._buff
        (count,) = struct.unpack_from("<I", data, 0)
        off = 4
        for _ in range(count):
            m = TransformStamped()
            m.deserialize(data[off:])
            out = io.BytesIO()
            m.serialize(out)
            off += len(out.getvalue())
            if m.header.frame_id == self.world and m.child_frame_id == self.body:
                t, q = m.transform.translation, m.transform.rotation
                with self.lock:
                    self.tf[m.header.stamp.to_nsec()] = (np.array([t.x, t.y, t.z]), np.array([q.x, q.y, q.z, q.w]))

    def collect(self):
        """Until ~min_odometry messages came and the estimate then stopped for ~idle s, or ~timeout."""
        timeout, idle = rospy.get_param("~timeout", 200.0), rospy.get_param("~idle", 8.0)
        t0 = time.time()
        while not rospy.is_shutdown() and time.time() - t0 < timeout:
            with self.lock:
                n, last = len(self.odom), self.last_wall
            if n > 0 and time.time() - last > idle:
                break
            time.sleep(0.2)

    def test_outputs(self):
        self.collect()
        for s in self.subs:
            s.unregister()
        with self.lock:
            odom, prop, paths, clouds = list(self.odom), list(self.prop), list(self.paths), list(self.clouds)
            ext, bias, timing, tfs = list(self.ext), list(self.bias), list(self.timing), dict(self.tf)
        n = len(odom)
        summary = ("odometry %d, imu_propagate %d, path %d, point_cloud %d, extrinsic %d, bias %d, timing %d, tf "
                   "%d" % (n, len(prop), len(paths), len(clouds), len(ext), len(bias), len(timing), len(tfs)))
        print(summary)
        rospy.loginfo(summary)
        self.assertGreaterEqual(n, rospy.get_param("~min_odometry", 50), summary)

        # Odometry: frames and stamps.
        stamps = np.array([m.header.stamp.to_sec() for m in odom])
        self.assertTrue(np.all(np.diff(stamps) > 0), "odometry stamps not increasing")
        for m in odom:
            self.assertEqual(m.header.frame_id, self.world)
            self.assertEqual(m.child_frame_id, self.body)
        pos = np.array([[m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z] for m in odom])
        self.assertTrue(np.all(np.isfinite(pos)))

        # IMU-rate output: many more messages than the window rate, increasing stamps, over the estimate's span.
        prop = np.array(prop)
        self.assertGreater(len(prop), 5 * n, summary)
        self.assertTrue(np.all(np.diff(prop) > 0), "imu_propagate stamps not increasing")
        self.assertLess(prop[0], stamps[-1])

        # Path: one pose more per odometry message, the odometry poses themselves.
        self.assertGreaterEqual(len(paths), n - 2, summary)
        last = paths[-1]
        self.assertEqual(last.header.frame_id, self.world)
        self.assertGreaterEqual(len(last.poses), n - 2)
        sizes = [len(p.poses) for p in paths]
        self.assertTrue(all(b == a + 1 for a, b in zip(sizes, sizes[1:])), "path does not grow one pose at a time")
        by_stamp = {m.header.stamp: m for m in odom}
        matched = 0
        for ps in last.poses:
            o = by_stamp.get(ps.header.stamp)
            if o is None:
                continue
            matched += 1
            a, b = ps.pose.position, o.pose.pose.position
            self.assertLess(math.dist((a.x, a.y, a.z), (b.x, b.y, b.z)), 1e-9)
        self.assertGreaterEqual(matched, n - 2)

        # Landmark cloud of the window.
        self.assertGreaterEqual(len(clouds), n - 2, summary)
        pts = np.array([[q.x, q.y, q.z] for q in clouds[-1].points])
        self.assertGreater(len(pts), 20, "point cloud of the last window has %d points" % len(pts))
        self.assertTrue(np.all(np.isfinite(pts)))
        rng = np.linalg.norm(pts - pos[-1], axis=1)
        self.assertLess(np.median(rng), rospy.get_param("~max_landmark_range", 40.0))

        # Extrinsics: the config's body_T_cam (not estimated).
        cfg = yaml.safe_load(open(rospy.get_param("~config")))
        self.assertFalse(cfg["estimator"]["estimate_extrinsic"])
        self.assertGreaterEqual(len(ext), n - 2, summary)
        self.assertEqual(len(ext[-1].poses), 2)
        self.assertEqual(ext[-1].header.frame_id, self.body)
        for c, pose in enumerate(ext[-1].poses):
            T = np.array(cfg["cam%d" % c]["body_T_cam"], dtype=float).reshape(4, 4)
            o = pose.orientation
            p = pose.position
            self.assertLess(np.abs(quat_to_rot(o.x, o.y, o.z, o.w) - T[:3, :3]).max(), 1e-6, "cam%d rotation" % c)
            self.assertLess(np.abs(np.array([p.x, p.y, p.z]) - T[:3, 3]).max(), 1e-9, "cam%d translation" % c)

        # Bias topic the tracker reads: one per odometry message, finite, within the failure bounds.
        self.assertGreaterEqual(len(bias), n - 2, summary)
        b_g = np.array([[m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z] for m in bias])
        b_a = np.array([[m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z] for m in bias])
        self.assertTrue(np.all(np.isfinite(b_g)) and np.all(np.isfinite(b_a)))
        self.assertLess(np.linalg.norm(b_g, axis=1).max(), cfg["estimator"]["max_bias_gyr"])
        self.assertLess(np.linalg.norm(b_a, axis=1).max(), cfg["estimator"]["max_bias_acc"])
        self.assertEqual(bias[-1].orientation_covariance[0], -1.0)  # no orientation in the message
        # The bias carries the frame's camera stamp (the tracker pairs it with its frames), the odometry the
        # state's time on the IMU clock (camera stamp + td): the last bias is the last update's, td apart.
        last = min(by_stamp, key=lambda t: abs((t - bias[-1].header.stamp).to_sec()))
        self.assertLess(abs((last - bias[-1].header.stamp).to_sec()), 0.005)

        # Timing per update (published for every frame, tracking or not).
        self.assertGreaterEqual(len(timing), n, summary)
        for m in timing:
            self.assertEqual(m.layout.dim[0].label, TIMING_LABEL)
            self.assertEqual(len(m.data), 8)
            tri, ba, marg, total = m.data[2:6]
            self.assertTrue(min(tri, ba, marg) >= 0.0 and total >= max(tri, ba, marg) - 1e-9, str(m.data))
        # timing carries the camera stamp, the odometry the IMU clock (camera stamp + td): one timing per odometry
        # message within 5 ms (td is well under that on this data).
        t_stamps = np.array(sorted(int(m.data[0]) * 10 ** 9 + int(m.data[1]) for m in timing))
        o_stamps = np.array([m.header.stamp.to_nsec() for m in odom])
        k = np.clip(np.searchsorted(t_stamps, o_stamps), 1, len(t_stamps) - 1)
        nearest = np.minimum(np.abs(t_stamps[k] - o_stamps), np.abs(t_stamps[k - 1] - o_stamps))
        self.assertLess(int(nearest.max()), 5000000, "odometry stamp without timing")
        self.assertGreater(max(m.data[3] for m in timing), 0.0, "local BA time never above zero")

        # tf world -> body: the odometry pose, at every odometry stamp.
        self.assertGreaterEqual(len(tfs), n - 2, summary)
        checked = 0
        for m in odom:
            got = tfs.get(m.header.stamp.to_nsec())
            if got is None:
                continue
            checked += 1
            p, o = m.pose.pose.position, m.pose.pose.orientation
            self.assertLess(np.abs(got[0] - np.array([p.x, p.y, p.z])).max(), 1e-6)
            self.assertGreater(abs(float(np.dot(got[1], [o.x, o.y, o.z, o.w]))), 1 - 1e-9)
        self.assertGreaterEqual(checked, n - 2, "tf %s -> %s missing at odometry stamps" % (self.world, self.body))

        # TUM trajectory written alongside (output_path / ~output_dir).
        tum = os.path.join(rospy.get_param("~output_dir"), "trajectory.tum")
        rows = np.loadtxt(tum, comments="#", ndmin=2)
        self.assertGreaterEqual(len(rows), n)
        k = np.searchsorted(rows[:, 0], stamps - 1e-7)
        self.assertTrue(np.all(k < len(rows)))
        self.assertLess(np.abs(rows[k, 0] - stamps).max(), 1e-6)
        self.assertLess(np.abs(rows[k, 1:4] - pos).max(), 1e-6)


if __name__ == "__main__":
    rospy.init_node("check_estimator_outputs")
    rostest.rosrun(PKG, "check_estimator_outputs", OutputsTest, sys.argv)
