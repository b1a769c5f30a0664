#!/usr/bin/python3
"""The recorder of vins_stereo_bag.launch: creates the output folder, then becomes `rosbag record`.

roslaunch starts every node at once, so `rosbag record -O DIR/vins_output.bag` alone dies at once when DIR does not
exist yet (the estimator creates it, but later). This wrapper creates DIR first, or exits 1 with a message naming
it (the launch marks the recorder required, so roslaunch then stops the run instead of going on without its bag).

Usage (from the launch file): record_outputs.py OUTPUT_DIR TOPIC [TOPIC ...] [roslaunch's __name:= ... args]
"""
import os
import sys


def main(argv: list) -> int:
    if len(argv) < 3:
        sys.stderr.write("record_outputs: usage: record_outputs.py OUTPUT_DIR TOPIC [TOPIC ...]\n")
        return 2
    out_dir = argv[1]
    try:
        os.makedirs(out_dir, exist_ok=True)
    except OSError as exc:
        sys.stderr.write(f"record_outputs: cannot create the output folder {out_dir}: {exc.strerror}\n")
        return 1
    if not os.access(out_dir, os.W_OK):
        sys.stderr.write(f"record_outputs: the output folder {out_dir} is not writable\n")
        return 1
    bag = os.path.join(out_dir, "vins_output.bag")
    # The topics and roslaunch's remapping arguments (__name:=, __log:=) go to rosbag unchanged.
    cmd = ["rosbag", "record", "-O", bag] + argv[2:]
    try:
        os.execvp(cmd[0], cmd)
    except OSError as exc:
        sys.stderr.write(f"record_outputs: cannot start rosbag record: {exc.strerror}\n")
        return 1
    return 0  # not reached


if __name__ == "__main__":
    sys.exit(main(sys.argv))
