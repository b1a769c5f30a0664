"""`vins-tools simulate`: synthetic EuRoC-like stereo-inertial sequences (ASL folder, ROS bag, manifest)."""
from __future__ import annotations

import argparse
import sys

from ..errors import ToolError


def add_simulate_arguments(p: argparse.ArgumentParser) -> None:
    from .builtins import BUILTINS

    p.add_argument("out_dir", nargs="?", help="output folder (ASL mav0/, sim.bag, manifest.json)")
    p.add_argument("--out", dest="out_opt", help="output folder (same as OUT_DIR)")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--builtin", metavar="NAME", help=f"built-in trajectory: {', '.join(BUILTINS)}")
    src.add_argument("--trajectory", metavar="FILE", help="ground truth: EuRoC csv (ns, q w-first) or TUM (s, w-last)")
    p.add_argument("--start", type=float, default=0.0, help="seconds after the file's first pose [0]")
    p.add_argument("--duration", type=float, help="seconds to simulate [whole file / built-in]")
    p.add_argument("--seed", type=int, default=0, help="seed for scene, noise and biases [0]")
    p.add_argument("--imu", choices=("synthetic", "real"), default="synthetic")
    p.add_argument("--real-imu", metavar="CSV", help="EuRoC imu0/data.csv for --imu real "
                   "[shared data: euroc_micro for V1_01, euroc_online_alignment_V1_02 for V1_02]")
    p.add_argument("--noise-free-imu", action="store_true", help="no IMU noise and zero biases")
    p.add_argument("--pixel-noise", type=float, default=1.0, metavar="SIGMA", help="image noise [gray levels, 1.0]")
    p.add_argument("--right-gain", type=float, default=1.0, metavar="G", help="right camera gain [1.0]")
    p.add_argument("--right-offset", type=float, default=0.0, metavar="O", help="right camera offset [gray, 0]")
    p.add_argument("--motion-blur", action="store_true", help="average 5 renders over the exposure")
    p.add_argument("--exposure-ms", type=float, default=8.0, help="motion-blur exposure [8 ms]")
    p.add_argument("--time-offset", type=float, default=0.0, metavar="S",
                   help="camera-IMU time offset td [s]: images taken at IMU time t are stamped t - S, so that "
                        "camera stamp + td = IMU time holds with td = S (VINS-Fusion's convention) [0]")
    p.add_argument("--no-bag", action="store_true", help="ASL folder and manifest only")
    p.add_argument("--overwrite", action="store_true", help="replace a non-empty output folder")
    p.add_argument("--config", help="calibration (cam0, cam1, imu) [config/euroc/euroc_stereo_imu.yaml]")
    p.add_argument("--quiet", action="store_true")


def options_from_args(args: argparse.Namespace):
    from .pipeline import SimOptions

    out = args.out_opt or args.out_dir
    if not out:
        raise ToolError("give the output folder (OUT_DIR or --out)")
    if args.out_opt and args.out_dir and args.out_opt != args.out_dir:
        raise ToolError("OUT_DIR and --out differ")
    return SimOptions(out_dir=out, builtin=args.builtin, trajectory=args.trajectory, start=args.start,
                      duration=args.duration, seed=args.seed, imu=args.imu, real_imu=args.real_imu,
                      noise_free_imu=args.noise_free_imu, pixel_noise=args.pixel_noise,
                      right_gain=args.right_gain, right_offset=args.right_offset, motion_blur=args.motion_blur,
                      exposure_ms=args.exposure_ms, time_offset=args.time_offset, bag=not args.no_bag, overwrite=args.overwrite,
                      config=args.config, quiet=args.quiet)


def run_simulate(args: argparse.Namespace) -> int:
    from .pipeline import simulate

    opts = options_from_args(args)
    progress = None
    if not opts.quiet:
        def progress(done: int, total: int) -> None:
            if done == total or done % 100 == 0:
                print(f"\rrendered {done}/{total} stereo pairs", end="\n" if done == total else "",
                      file=sys.stderr, flush=True)
    m = simulate(opts, progress)
    if not opts.quiet:
        tm = m["timing"]
        print(f"wrote {opts.out_dir}: {m['frames']} stereo pairs, {m['imu_samples']} IMU samples, "
              f"{m['frames'] / max(tm['frames_wall_s'], 1e-9):.1f} pairs/s"
              + (f", bag {m['bag']}" if m["bag"] else ""))
    return 0


def register(sub) -> None:
    p = sub.add_parser("simulate", help="render a synthetic stereo-inertial sequence (ASL folder + bag)",
                       description=__doc__)
    add_simulate_arguments(p)
    p.set_defaults(func=run_simulate)
