#!/usr/bin/python3
"""rostest checker: the tracker publishes exactly one /feature_tracker/feature message per stereo pair of the bag.

Expected pairs are read from the bag itself (left stamps with a right stamp within the tolerance), so the test
follows the fixture. Runs under Debian's python3 with rospy, rosbag and the standard library only.
"""
import os
import sys
import threading
import time
import unittest

import rosbag
import rospy
import rostest
from sensor_msgs.msg import PointCloud

PKG = "vins_py_tools"
CHANNELS = ["id", "u", "v", "velocity_x", "velocity_y", "has_right", "right_x", "right_y", "right_u", "right_v",
            "track_count"]


def stereo_pairs(bag_path, left, right, tol_ns):
    stamps = {left: [], right: []}
    with rosbag.Bag(bag_path) as bag:
        for topic, msg, _ in bag.read_messages(topics=[left, right]):
            stamps[topic].append(msg.header.stamp.to_nsec())
    rs = sorted(stamps[right])
    pairs, j = [], 0
    for t in sorted(stamps[left]):
        while j < len(rs) and rs[j] < t - tol_ns:
            j += 1
        if j < len(rs) and abs(rs[j] - t) <= tol_ns:
            pairs.append(t)
            j += 1
    return pairs


class FeatureStreamTest(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.msgs = []
        rospy.Subscriber("/feature_tracker/feature", PointCloud, self.cb, queue_size=1000)

    def cb(self, msg):
        with self.lock:
            self.msgs.append((msg.header.stamp.to_nsec(), len(msg.points), [c.name for c in msg.channels],
                              sum(1 for v in msg.channels[5].values if v > 0.5) if len(msg.channels) > 5 else 0))

    def test_one_message_per_stereo_pair(self):
        bag = rospy.get_param("~bag")
        self.assertTrue(os.path.isfile(bag), "fixture bag missing: %s" % bag)
        expected = stereo_pairs(bag, rospy.get_param("~left_topic", "/cam0/image_raw"),
                                rospy.get_param("~right_topic", "/cam1/image_raw"),
                                int(rospy.get_param("~tolerance_ms", 3.0) * 1e6))
        self.assertGreater(len(expected), 0, "no stereo pairs in %s" % bag)
        timeout = rospy.get_param("~timeout", 120.0)
        idle = rospy.get_param("~idle", 4.0)
        t0 = time.time()
        last_n, last_change = 0, time.time()
        while not rospy.is_shutdown() and time.time() - t0 < timeout:
            with self.lock:
                n = len(self.msgs)
            if n != last_n:
                last_n, last_change = n, time.time()
            if n >= len(expected) and time.time() - last_change > idle:
                break
            time.sleep(0.1)
        with self.lock:
            msgs = list(self.msgs)
        got = [m[0] for m in msgs]
        rospy.loginfo("check_feature_stream: %d feature messages for %d stereo pairs", len(got), len(expected))
        self.assertEqual(len(got), len(expected), "got %d feature messages for %d stereo pairs" %
                         (len(got), len(expected)))
        self.assertEqual(got, expected, "feature stamps differ from the left image stamps of the pairs")
        for stamp, npts, names, nright in msgs:
            self.assertEqual(names, CHANNELS, "channel layout of the message at %d" % stamp)
        # After the first frame the tracker has features and stereo matches on the real excerpt.
        mean_pts = sum(m[1] for m in msgs[1:]) / max(1, len(msgs) - 1)
        min_mean = rospy.get_param("~min_mean_features", 100)
        rospy.loginfo("check_feature_stream: mean %.1f features per frame, mean %.1f with right match", mean_pts,
                      sum(m[3] for m in msgs[1:]) / max(1, len(msgs) - 1))
        self.assertGreaterEqual(mean_pts, min_mean)


if __name__ == "__main__":
    rospy.init_node("check_feature_stream")
    rostest.rosrun(PKG, "check_feature_stream", FeatureStreamTest, sys.argv)
