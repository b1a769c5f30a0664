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
    p.add_argument("--preset", choices=("ideal", "realistic"), default="ideal",
                   help="scene and sensor effects: ideal (exact sensors, textured room) or realistic (EuRoC-like; "
                        "the options below override single values) [ideal]")
    _add_effect_arguments(p)
    p.add_argument("--no-bag", action="store_true", help="ASL folder and manifest only")
    p.add_argument("--overwrite", action="store_true", help="replace a non-empty output folder")
    p.add_argument("--config", help="calibration (cam0, cam1, imu) [config/euroc/euroc_stereo_imu.yaml]")
    p.add_argument("--quiet", action="store_true")


# (option, type, metavar, help); default None = the preset's value (presets.py)
EFFECTS = [
    ("--scene", str, "KIND", "procedural (dead-leaves room) or euroc (blank walls, mats, posters, clutter)"),
    ("--pixel-noise", float, "SIGMA", "read noise [gray levels]"),
    ("--shot-noise", float, "K", "photon noise, sigma^2 += K^2 gray [gray levels]"),
    ("--right-gain", float, "G", "right camera gain"),
    ("--right-offset", float, "O", "right camera offset [gray]"),
    ("--exposure-ms", float, "MS", "base exposure (motion-blur window) [ms]"),
    ("--auto-exposure", float, "GRAY", "auto-exposure target mean gray (0: fixed exposure)"),
    ("--ae-tau-s", float, "S", "auto-exposure time constant [s]"),
    ("--vignetting", float, "F", "brightness lost at the image corners [fraction]"),
    ("--dark-stretches", float, "F", "share of the time in dark stretches [fraction]"),
    ("--dark-level", float, "F", "illumination in a dark stretch [fraction]"),
    ("--time-offset", float, "S", "camera-IMU time offset td [s]: images taken at IMU time t are stamped t - S, "
     "so that camera stamp + td = IMU time holds with td = S (VINS-Fusion's convention)"),
    ("--stamp-jitter-ms", float, "MS", "camera stamp jitter sigma [ms]"),
    ("--drop-rate", float, "P", "probability that a stereo pair is dropped"),
    ("--imu-noise-scale", float, "X", "IMU white noise = X * the config's acc_n, gyr_n"),
    ("--imu-walk-scale", float, "X", "bias random walk = X * the config's acc_w, gyr_w"),
    ("--gyr-bias-instability", float, "RAD_S", "Gauss-Markov gyro bias sigma [rad/s]"),
    ("--acc-bias-instability", float, "M_S2", "Gauss-Markov accelerometer bias sigma [m/s^2]"),
    ("--bias-tau-s", float, "S", "Gauss-Markov bias correlation time [s]"),
    ("--imu-scale-ppm", float, "PPM", "IMU scale factor error sigma per axis [ppm]"),
    ("--imu-misalign-mrad", float, "MRAD", "IMU axis misalignment sigma [mrad]"),
    ("--vibration-acc", float, "M_S2", "rotor vibration amplitude while airborne [m/s^2]"),
    ("--vibration-gyr", float, "RAD_S", "rotor vibration amplitude while airborne [rad/s]"),
    ("--calib-rot-deg", float, "DEG", "rendered rig's rotation on the IMU (both cameras) differs by this [deg]"),
    ("--calib-trans-mm", float, "MM", "rendered rig's translation on the IMU (both cameras) differs by this [mm]"),
    ("--calib-stereo-rot-deg", float, "DEG", "rendered cam1-in-cam0 rotation differs by this [deg]"),
    ("--calib-stereo-trans-mm", float, "MM", "rendered cam1-in-cam0 translation differs by this [mm]"),
    ("--calib-focal-pct", float, "PCT", "rendered focal lengths differ by N(0, PCT percent)"),
    ("--calib-center-px", float, "PX", "rendered principal points differ by N(0, PX^2)"),
]


def _add_effect_arguments(p: argparse.ArgumentParser) -> None:
    from .presets import IDEAL, REALISTIC

    g = p.add_argument_group("effects (default: the preset's value, shown as ideal / realistic)")
    for flag, typ, metavar, text in EFFECTS:
        key = flag[2:].replace("-", "_")
        g.add_argument(flag, type=typ, metavar=metavar, default=None,
                       help=f"{text} [{IDEAL[key]:g} / {REALISTIC[key]:g}]" if typ is float else
                       f"{text} [{IDEAL[key]} / {REALISTIC[key]}]")
    g.add_argument("--motion-blur", action=argparse.BooleanOptionalAction, default=None,
                   help="average 5 renders over the exposure [off / on]")


def effect_values(args: argparse.Namespace) -> dict:
    """The preset's values, overridden by the options given."""
    from .presets import preset_values

    values = preset_values(args.preset)
    for key in values:
        given = getattr(args, key, None)
        if given is not None:
            values[key] = given
    return values


def options_from_args(args: argparse.Namespace):
    from .pipeline import SimOptions

    out = args.out_opt or args.out_dir
    if not out:
        raise ToolError("give the output folder (OUT_DIR or --out)")
    if args.out_opt and args.out_dir and args.out_opt != args.out_dir:
        raise ToolError("OUT_DIR and --out differ")
    return SimOptions(out_dir=out, builtin=args.builtin, trajectory=args.trajectory, start=args.start,
                      duration=args.duration, seed=args.seed, imu=args.imu, real_imu=args.real_imu,
                      noise_free_imu=args.noise_free_imu, bag=not args.no_bag, overwrite=args.overwrite,
                      config=args.config, quiet=args.quiet, preset=args.preset, **effect_values(args))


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
