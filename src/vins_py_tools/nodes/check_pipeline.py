#!/usr/bin/python3
"""rostest checker of the whole pipeline (issue 6 "rostest integration"), fed by a bag played into the launch.

mode "static" (real EuRoC excerpt, MAV resting on the floor):
  initialized within ~max_init_s of the first stereo frame, then every window-rate position within ~max_pos_dev [m]
  and orientation within ~max_rot_dev_deg of the first estimate; /vins_estimator/imu_propagate at >= ~min_imu_rate
  Hz (from its stamps).
mode "ate" (synthetic sequence with ground truth ~gt, TUM):
  posyaw-aligned (4-DoF) ATE RMSE of /vins_estimator/odometry below ~max_ate [m], with the estimate covering at
  least ~min_coverage of the bag's image span.

Debian's python3 with rospy, rosbag and numpy; the alignment comes from the repository's vins_py_tools sources
(posyaw needs numpy only), found from this file, installed or not.
"""
import math
import sys
import threading
import time
import unittest

import numpy as np
import rosbag
import rospy
import rostest
from nav_msgs.msg import Odometry

from _repo_tools import vins_py_tools_importable

vins_py_tools_importable()
from vins_py_tools.eval.align import align_posyaw  # noqa: E402 (needs the path above)

PKG = "vins_py_tools"


def image_span(bag_path, left_topic):
    """First and last left image stamps [s] of the bag."""
    with rosbag.Bag(bag_path) as bag:
        stamps = [m.header.stamp.to_sec() for _, m, _ in bag.read_messages(topics=[left_topic])]
    if not stamps:
        raise AssertionError("bag %s has no messages on %s" % (bag_path, left_topic))
    return min(stamps), max(stamps)


def read_tum(path):
    rows = []
    with open(path) as f:
        for n, line in enumerate(f, 1):
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            v = line.replace(",", " ").split()
            if len(v) != 8:
                raise AssertionError("%s:%d: expected 8 TUM columns, got %d" % (path, n, len(v)))
            rows.append([float(x) for x in v])
    if not rows:
        raise AssertionError("ground truth %s is empty" % path)
    return np.array(rows)


def quat_angle_deg(q0, q1):
    """Angle of the relative rotation between two unit quaternions (x, y, z, w)."""
    d = abs(float(np.dot(q0, q1)) / (np.linalg.norm(q0) * np.linalg.norm(q1)))
    return math.degrees(2.0 * math.acos(min(1.0, d)))


def posyaw_ate(t_est, p_est, gt):
    """RMSE [m] after the 4-DoF (yaw + translation) alignment of the estimate to the ground truth
    (vins_py_tools.eval.align.align_posyaw, the alignment of `vins-tools eval`).

    Ground-truth positions are interpolated linearly at the estimate stamps; estimates outside the ground-truth span
    are ignored. Returns (rmse, number of associated poses).
    """
    t_gt, p_gt = gt[:, 0], gt[:, 1:4]
    keep = (t_est >= t_gt[0]) & (t_est <= t_gt[-1])
    t, pe = t_est[keep], p_est[keep]
    if len(t) < 3:
        return float("nan"), len(t)
    pg = np.column_stack([np.interp(t, t_gt, p_gt[:, k]) for k in range(3)])
    a = align_posyaw(pe, pg)
    err = np.linalg.norm(pe @ a.R.T + a.t - pg, axis=1)
    return float(np.sqrt(np.mean(err ** 2))), len(t)


class PipelineTest(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.odom = []   # (t, px, py, pz, qx, qy, qz, qw)
        self.prop = []   # stamps [s]
        self.last_msg_wall = None
        rospy.Subscriber("/vins_estimator/odometry", Odometry, self.odom_cb, queue_size=1000)
        rospy.Subscriber("/vins_estimator/imu_propagate", Odometry, self.prop_cb, queue_size=5000)

    def odom_cb(self, m):
        p, q = m.pose.pose.position, m.pose.pose.orientation
        with self.lock:
            self.odom.append((m.header.stamp.to_sec(), p.x, p.y, p.z, q.x, q.y, q.z, q.w))
            self.last_msg_wall = time.time()

    def prop_cb(self, m):
        with self.lock:
            self.prop.append(m.header.stamp.to_sec())

    def collect(self, t_last_image):
        """Wait until the estimate reaches the last image or stops coming."""
        timeout = rospy.get_param("~timeout", 300.0)
        idle = rospy.get_param("~idle", 10.0)
        t0 = time.time()
        while not rospy.is_shutdown() and time.time() - t0 < timeout:
            with self.lock:
                last_t = self.odom[-1][0] if self.odom else None
                last_wall = self.last_msg_wall
            if last_t is not None and last_t >= t_last_image - 0.06:
                time.sleep(1.0)  # let the last IMU-rate messages arrive
                break
            if last_wall is not None and time.time() - last_wall > idle:
                break
            time.sleep(0.2)
        with self.lock:
            return np.array(self.odom), np.array(self.prop)

    def test_pipeline(self):
        mode = rospy.get_param("~mode")
        bag = rospy.get_param("~bag")
        t_first, t_last = image_span(bag, rospy.get_param("~left_topic", "/cam0/image_raw"))
        odom, prop = self.collect(t_last)
        self.assertGreater(len(odom), 0, "no /vins_estimator/odometry message: the estimator never initialized")
        if mode == "static":
            self.check_static(odom, prop, t_first)
        elif mode == "ate":
            self.check_ate(odom, t_first, t_last)
        else:
            self.fail("unknown ~mode %r" % mode)

    def check_static(self, odom, prop, t_first):
        init_s = odom[0, 0] - t_first
        dp = np.linalg.norm(odom[:, 1:4] - odom[0, 1:4], axis=1)
        dr = np.array([quat_angle_deg(odom[0, 4:8], q) for q in odom[:, 4:8]])
        rate = (len(prop) - 1) / (prop[-1] - prop[0]) if len(prop) > 1 and prop[-1] > prop[0] else 0.0
        span = prop[-1] - prop[0] if len(prop) > 1 else 0.0
        msg = ("static excerpt: init %.3f s after the first frame, %d estimates, max position deviation %.4f m, "
               "max rotation deviation %.3f deg, imu_propagate %d messages over %.2f s = %.1f Hz"
               % (init_s, len(odom), dp.max(), dr.max(), len(prop), span, rate))
        rospy.loginfo(msg)
        print(msg)
        self.assertLessEqual(init_s, rospy.get_param("~max_init_s", 2.0), msg)
        self.assertLessEqual(dp.max(), rospy.get_param("~max_pos_dev", 0.03), msg)
        self.assertLessEqual(dr.max(), rospy.get_param("~max_rot_dev_deg", 1.0), msg)
        self.assertGreaterEqual(span, 1.0, msg)
        self.assertGreaterEqual(rate, rospy.get_param("~min_imu_rate", 190.0), msg)

    def check_ate(self, odom, t_first, t_last):
        gt = read_tum(rospy.get_param("~gt"))
        ate, n = posyaw_ate(odom[:, 0], odom[:, 1:4], gt)
        coverage = (odom[-1, 0] - odom[0, 0]) / max(1e-9, t_last - t_first)
        msg = ("ATE posyaw %.4f m over %d poses, init %.2f s after the first frame, estimate covers %.0f %% of the "
               "image span" % (ate, n, odom[0, 0] - t_first, 100 * coverage))
        rospy.loginfo(msg)
        print(msg)
        self.assertGreaterEqual(coverage, rospy.get_param("~min_coverage", 0.8), msg)
        self.assertFalse(math.isnan(ate), msg)
        self.assertLess(ate, rospy.get_param("~max_ate"), msg)


if __name__ == "__main__":
    rospy.init_node("check_pipeline")
    rostest.rosrun(PKG, "check_pipeline", PipelineTest, sys.argv)
