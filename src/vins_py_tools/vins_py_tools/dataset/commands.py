"""`vins-tools euroc2bag`, `vins-tools bag2tum` and `vins-tools april2features`."""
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

    p = sub.add_parser("april2features",
                       help="AprilGrid detections (EuRoC imu_april) to vins_offline --features input, "
                            "with a PnP ground truth")
    p.add_argument("april", type=Path, help="folder with cam0/<stamp_ns>.csv, cam1/<stamp_ns>.csv and imu0.csv")
    p.add_argument("out", type=Path, help="output folder (features.csv, imu0/data.csv, groundtruth.tum, ...)")
    p.add_argument("--config", type=Path, default=None,
                   help="calibration: cam0/cam1 intrinsics and body_T_cam [config/euroc/euroc_stereo_imu.yaml]")
    p.add_argument("--max-reproj-px", type=float, default=1.0,
                   help="refuse a frame's PnP pose when its median reprojection error exceeds this [px] (default 1)")
    p.set_defaults(func=run_april2features)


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


def run_april2features(args: argparse.Namespace) -> int:
    from ..paths import default_config
    from .april import april_to_features

    r = april_to_features(args.april, args.out, args.config or default_config(), args.max_reproj_px)
    print(f"wrote {args.out}: {r['feature_rows']} feature rows from {r['frames_total']} frames "
          f"(cam0/cam1 stamps {'identical' if r['cam0_cam1_stamps_identical'] else 'differ'}), "
          f"{r['imu_rows']} IMU rows, {r['stereo_matches']} stereo matches")
    for cam in ("cam0", "cam1"):
        c = r[cam]
        refused = ", ".join(f"{k} {v}" for k, v in c["refused"].items() if v) or "none"
        median = c["median_reprojection_px_gt_frames"]
        print(f"  {cam}: {c['frames_with_gt']} of {c['frames']} frames with a PnP pose "
              f"(median reprojection {median if median is None else round(median, 3)} px); refused: {refused}")
    a = r["cam0_cam1_body_agreement"]
    if a["frames"]:
        print(f"  cam0 vs cam1 body pose over {a['frames']} frames: median {a['median_mm']:.2f} mm, "
              f"{a['median_deg']:.3f} deg")
    return 0
