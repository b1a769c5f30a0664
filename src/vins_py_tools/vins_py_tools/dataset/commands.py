"""`vins-tools euroc2bag` and `vins-tools bag2tum`."""
from __future__ import annotations

import argparse
from pathlib import Path


def register(sub) -> None:
    p = sub.add_parser("euroc2bag", help="EuRoC ASL folder to a ROS 1 bag (+ ground-truth TUM beside it)")
    p.add_argument("asl", type=Path, help="ASL folder (holding mav0/ or cam0/, cam1/, imu0/ directly)")
    p.add_argument("bag", type=Path, help="output .bag")
    p.add_argument("--start", type=float, default=None, help="first image, seconds after the first stereo pair")
    p.add_argument("--end", type=float, default=None, help="last image, seconds after the first stereo pair")
    p.add_argument("--no-clip", action="store_true",
                   help="keep all IMU and ground truth (default: image span plus 1 s before it)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run_euroc2bag)

    p = sub.add_parser("bag2tum", help="Odometry, PoseStamped or Path topic of a bag to a TUM file")
    p.add_argument("bag", type=Path)
    p.add_argument("topic")
    p.add_argument("out", type=Path, help="output TUM text 't tx ty tz qx qy qz qw'")
    p.set_defaults(func=run_bag2tum)


def run_euroc2bag(args: argparse.Namespace) -> int:
    from .bag import asl_to_bag

    r = asl_to_bag(args.asl, args.bag, start=args.start, end=args.end, clip=not args.no_clip,
                   progress=not args.quiet)
    q = r["quirks"]
    print(f"wrote {r['bag']}: {r['pairs']} stereo pairs, {r['imu_messages']} IMU messages "
          f"(of {r['imu_rows_in_file']} rows{', clipped to the image span + 1 s before' if r['clip'] else ''}), "
          f"{r['gt_messages']} ground-truth poses (of {r['gt_rows_in_file']})")
    print(f"quirks: cam0 {q['cam0_rows']} rows / {q['cam0_missing_png']} PNGs missing, "
          f"cam1 {q['cam1_rows']} rows / {q['cam1_missing_png']} PNGs missing, "
          f"unpaired left {q['unpaired_left']}, unpaired right {q['unpaired_right']}, "
          f"inexact pairs {q['paired_inexact']}")
    for line in r["messages"]:
        print(f"  - {line}")
    if r["gt_tum"]:
        print(f"ground truth TUM: {r['gt_tum']}")
    print(f"report: {r['report_json']}")
    return 0


def run_bag2tum(args: argparse.Namespace) -> int:
    from .bag import bag_to_tum

    n = bag_to_tum(args.bag, args.topic, args.out)
    print(f"wrote {args.out}: {n} poses from {args.bag} {args.topic}")
    return 0
