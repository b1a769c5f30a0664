#!/usr/bin/python3
"""Player of `vins-tools soak`: an ASL folder of the `soak_loop` render published in real time for as long as
asked, and the latency of every odometry message measured against the wall time its frame was published.

The render is played once up to loop_start + period, then its [loop_start, loop_start + period) part again and
again with every stamp moved on by one period per pass: the built-in is exactly periodic there, so the stamps,
the flight and the IMU stay continuous at every seam (only the noise repeats). The messages are those of the
config's topics (mono8 images, sensor_msgs/Imu). The node exits when the time is played, which ends the launch
(it is required there).

Writes into --out: latency.csv (wall_s from the first message, frame stamp_ns, latency_ms = odometry received -
left image published, both on this host's clock) and player.json (frames, IMU samples, passes of the loop, frames sent late).

Debian's python3 with rospy, cv2 and numpy.
"""
import argparse
import csv
import json
import os
import sys
import threading
import time

import cv2
import rospy
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Image, Imu


def read_csv_rows(path):
    """Rows of an ASL data.csv without its '#' header; the file is named on a missing or empty file."""
    if not os.path.isfile(path):
        sys.exit("soak_player: %s: no such file" % path)
    with open(path) as fh:
        rows = [r for r in csv.reader(fh) if r and not r[0].startswith("#")]
    if not rows:
        sys.exit("soak_player: %s: no rows" % path)
    return rows


class Schedule:
    """Messages of the render in stamp order, passes after the first shifted by one period each."""

    def __init__(self, asl, loop_start_s, period_s):
        mav = os.path.join(asl, "mav0")
        self.images = {}
        for cam in ("cam0", "cam1"):
            rows = read_csv_rows(os.path.join(mav, cam, "data.csv"))
            self.images[cam] = {int(r[0]): os.path.join(mav, cam, "data", r[1].strip()) for r in rows}
        left = set(self.images["cam0"])
        if left != set(self.images["cam1"]):
            sys.exit("soak_player: %s: cam0 and cam1 stamps differ" % mav)
        self.imu = [(int(r[0]), [float(v) for v in r[1:7]]) for r in read_csv_rows(os.path.join(mav, "imu0", "data.csv"))]
        t0 = min(min(left), self.imu[0][0])
        self.period_ns = int(round(period_s * 1e9))
        self.loop_start_ns = t0 + int(round(loop_start_s * 1e9))
        loop_end = self.loop_start_ns + self.period_ns
        if max(left) < loop_end or self.imu[-1][0] < loop_end:
            sys.exit("soak_player: %s ends before loop_start + period (%.1f s): render the soak_loop built-in"
                     % (asl, (loop_end - t0) * 1e-9))
        # ("img" | "imu", stamp, payload), one pass: everything before the loop's end ...
        first = [("img", t, t) for t in left if t < loop_end] + [("imu", t, v) for t, v in self.imu if t < loop_end]
        # ... and the looped part
        loop = [e for e in first if e[1] >= self.loop_start_ns]
        self.first = sorted(first, key=lambda e: (e[1], e[0] != "imu"))  # IMU first at equal stamps
        self.loop = sorted(loop, key=lambda e: (e[1], e[0] != "imu"))
        self.t0 = t0

    def events(self):
        """(kind, stamp published, payload) forever; payload = original stamp (images) or the IMU values."""
        for kind, t, v in self.first:
            yield kind, t, v
        k = 1
        while True:
            for kind, t, v in self.loop:
                yield kind, t + k * self.period_ns, v
            k += 1


def stamp_of(ns):
    return rospy.Time(ns // 1000000000, ns % 1000000000)


def image_msg(path, ns, frame_id):
    img = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
    if img is None:
        rospy.logwarn("soak_player: cannot read %s; frame skipped", path)
        return None
    m = Image()
    m.header.stamp = stamp_of(ns)
    m.header.frame_id = frame_id
    m.height, m.width = img.shape
    m.encoding = "mono8"
    m.step = m.width
    m.data = img.tobytes()
    return m


def imu_msg(ns, v):
    m = Imu()
    m.header.stamp = stamp_of(ns)
    m.header.frame_id = "imu4"
    m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z = v[0:3]
    m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z = v[3:6]
    return m


MATCH_NS = 25_000_000  # half the 20 Hz frame period


class Latency:
    """Wall time each left frame went out, and the latency of each odometry message."""

    def __init__(self):
        self.published = {}
        self.rows = []
        self.lock = threading.Lock()
        self.wall0 = None

    def sent(self, ns, wall):
        with self.lock:
            self.published[ns] = wall

    def odometry(self, msg):
        now = time.time()
        ns = msg.header.stamp.secs * 1000000000 + msg.header.stamp.nsecs
        with self.lock:
            # The odometry is stamped on the IMU clock (camera stamp + td): its frame is the nearest one sent, within
            # half a frame period.
            near = min(self.published, key=lambda t: abs(t - ns), default=None)
            sent = self.published.pop(near) if near is not None and abs(near - ns) < MATCH_NS else None
            # frames answered or dropped long ago: keep the map small over a long run
            for old in [t for t in self.published if t < ns - 10 * 1000000000]:
                del self.published[old]
        if sent is not None:
            self.rows.append((round(sent - self.wall0, 3), ns, round(1e3 * (now - sent), 3)))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--asl", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--minutes", type=float, required=True)
    ap.add_argument("--loop-start", type=float, required=True)
    ap.add_argument("--period", type=float, required=True)
    ap.add_argument("--delay", type=float, default=3.0, help="seconds between advertising and the first message")
    ap.add_argument("--imu-topic", default="/imu0")
    ap.add_argument("--image0-topic", default="/cam0/image_raw")
    ap.add_argument("--image1-topic", default="/cam1/image_raw")
    ap.add_argument("--odometry-topic", default="/vins_estimator/odometry")
    args = ap.parse_args(rospy.myargv()[1:])

    sched = Schedule(args.asl, args.loop_start, args.period)
    rospy.init_node("soak_player", disable_signals=False)
    pubs = {"cam0": rospy.Publisher(args.image0_topic, Image, queue_size=20),
            "cam1": rospy.Publisher(args.image1_topic, Image, queue_size=20),
            "imu": rospy.Publisher(args.imu_topic, Imu, queue_size=2000)}
    lat = Latency()
    rospy.Subscriber(args.odometry_topic, Odometry, lat.odometry, queue_size=100, tcp_nodelay=True)
    time.sleep(args.delay)

    end_ns = sched.t0 + int(round(args.minutes * 60e9))
    counts = {"frames": 0, "imu": 0, "late_frames": 0, "unreadable": 0}
    wall0 = time.time()
    lat.wall0 = wall0
    for kind, ns, v in sched.events():
        if ns > end_ns or rospy.is_shutdown():
            break
        wait = wall0 + (ns - sched.t0) * 1e-9 - time.time()
        if wait > 0:
            time.sleep(wait)
        if kind == "imu":
            pubs["imu"].publish(imu_msg(ns, v))
            counts["imu"] += 1
            continue
        if wait < -0.05:
            counts["late_frames"] += 1  # the player itself fell behind real time by over one frame
        msgs = [image_msg(sched.images[c][v], ns, c) for c in ("cam0", "cam1")]
        if None in msgs:
            counts["unreadable"] += 1
            continue
        lat.sent(ns, time.time())
        pubs["cam0"].publish(msgs[0])
        pubs["cam1"].publish(msgs[1])
        counts["frames"] += 1
    time.sleep(1.0)  # the last frames' odometry
    counts["played_s"] = round(time.time() - wall0, 1)
    # passes of the loop played, the first included (seams crossed = passes - 1)
    counts["passes"] = -(-(min(end_ns, ns) - sched.loop_start_ns) // sched.period_ns)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "latency.csv"), "w") as fh:
        w = csv.writer(fh)
        w.writerow(("wall_s", "stamp_ns", "latency_ms"))
        w.writerows(lat.rows)
    with open(os.path.join(args.out, "player.json"), "w") as fh:
        json.dump(counts, fh)


if __name__ == "__main__":
    main()
