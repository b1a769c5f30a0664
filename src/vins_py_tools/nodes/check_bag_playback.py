#!/usr/bin/env python3
"""rostest: the bag converted from an ASL folder plays back on the standard topics with the ASL stamps.

Reads the ASL csvs itself (not the converter's report) to build the expectation: stereo pairs = cam0 rows whose
left and right PNGs both exist and whose cam1 stamp is equal; IMU = rows within [first image - 1 s, last image].
Runs under Debian's python3 with rospy and the standard library only.
"""
import csv
import os
import sys
import threading
import time
import unittest

import rospy
import rostest
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import Image, Imu

CLIP_BEFORE_NS = 1000000000


def read_rows(path):
    with open(path) as f:
        return [row for row in csv.reader(f) if row and not row[0].startswith("#")]


def expected_from_asl(asl):
    mav0 = os.path.join(asl, "mav0")
    cams = {}
    for cam in ("cam0", "cam1"):
        rows = read_rows(os.path.join(mav0, cam, "data.csv"))
        cams[cam] = {int(r[0]) for r in rows if os.path.isfile(os.path.join(mav0, cam, "data", r[1].strip()))}
    pairs = sorted(cams["cam0"] & cams["cam1"])
    imu = [int(r[0]) for r in read_rows(os.path.join(mav0, "imu0", "data.csv"))]
    imu = [t for t in imu if pairs[0] - CLIP_BEFORE_NS <= t <= pairs[-1]]
    gt_csv = os.path.join(mav0, "state_groundtruth_estimate0", "data.csv")
    gt = [int(r[0]) for r in read_rows(gt_csv)] if os.path.isfile(gt_csv) else []
    gt = [t for t in gt if pairs[0] - CLIP_BEFORE_NS <= t <= pairs[-1]]
    return pairs, imu, gt


def stamp_ns(msg):
    return msg.header.stamp.secs * 1000000000 + msg.header.stamp.nsecs


class BagPlayback(unittest.TestCase):
    received = {"cam0": [], "cam1": [], "imu": [], "gt": []}
    frame_ids = {"cam0": set(), "cam1": set(), "imu": set(), "gt": set()}
    encodings = set()
    sizes = set()
    lock = threading.Lock()
    last_msg = [None]

    @classmethod
    def _cb(cls, key):
        def cb(msg):
            with cls.lock:
                cls.received[key].append(stamp_ns(msg))
                cls.frame_ids[key].add(msg.header.frame_id)
                if key in ("cam0", "cam1"):
                    cls.encodings.add(msg.encoding)
                    cls.sizes.add((msg.width, msg.height, len(msg.data)))
                cls.last_msg[0] = time.time()
        return cb

    @classmethod
    def setUpClass(cls):
        rospy.init_node("check_bag_playback")
        shared = os.environ.get("VINS_SHARED_DATA") or rospy.get_param("~shared_data_default")
        cls.asl = rospy.get_param("~asl", "") or os.path.join(shared, "euroc_micro")
        cls.expected_pairs, cls.expected_imu, cls.expected_gt = expected_from_asl(cls.asl)
        rospy.Subscriber("/cam0/image_raw", Image, cls._cb("cam0"), queue_size=500)
        rospy.Subscriber("/cam1/image_raw", Image, cls._cb("cam1"), queue_size=500)
        rospy.Subscriber("/imu0", Imu, cls._cb("imu"), queue_size=5000)
        # rosbag play --wait-for-subscribers waits for one subscriber on every topic of the bag
        rospy.Subscriber("/gt/pose", PoseStamped, cls._cb("gt"), queue_size=5000)
        timeout = rospy.get_param("~timeout", 90.0)
        start = time.time()
        while time.time() - start < timeout and not rospy.is_shutdown():
            with cls.lock:
                done = (len(cls.received["cam0"]) >= len(cls.expected_pairs)
                        and len(cls.received["cam1"]) >= len(cls.expected_pairs)
                        and len(cls.received["imu"]) >= len(cls.expected_imu)
                        and len(cls.received["gt"]) >= len(cls.expected_gt))
                quiet = cls.last_msg[0] is not None and time.time() - cls.last_msg[0] > 5.0
            if done:
                time.sleep(1.0)  # anything extra would still arrive now
                break
            if quiet:
                break
            time.sleep(0.1)

    def test_stereo_pairs(self):
        self.assertEqual(len(self.expected_pairs), rospy.get_param("~expected_pairs", len(self.expected_pairs)))
        self.assertEqual(self.received["cam0"], self.expected_pairs)
        self.assertEqual(self.received["cam1"], self.expected_pairs)

    def test_imu_clipped(self):
        self.assertEqual(len(self.received["imu"]), len(self.expected_imu))
        self.assertEqual(self.received["imu"], self.expected_imu)

    def test_groundtruth_clipped(self):
        self.assertEqual(self.received["gt"], self.expected_gt)

    def test_message_fields(self):
        self.assertEqual(self.frame_ids, {"cam0": {"cam0"}, "cam1": {"cam1"}, "imu": {"imu0"},
                                          "gt": {"world"} if self.expected_gt else set()})
        self.assertEqual(self.encodings, {"mono8"})
        self.assertEqual(self.sizes, {(752, 480, 752 * 480)})


if __name__ == "__main__":
    rostest.rosrun("vins_py_tools", "check_bag_playback", BagPlayback, sys.argv)
