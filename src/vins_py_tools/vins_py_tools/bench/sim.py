"""`vins-tools bench sim`: simulator rate in stereo pairs per second (median over repeats).

Each repeat runs the full frame loop of `vins-tools simulate` (render both cameras, noise, PNG writes; no bag)
on a built-in. Wall-clock rates depend on what else runs on the machine, so the CPU seconds per pair and the
load average are printed beside them.
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from ..sim.pipeline import SimOptions, simulate


def add_arguments(parser) -> None:
    parser.add_argument("--builtin", default="hover_then_fly")
    parser.add_argument("--start", type=float, default=10.0)
    parser.add_argument("--duration", type=float, default=10.0, help="seconds per repeat [10 = 201 pairs]")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--motion-blur", action="store_true")


def run(args) -> int:
    rates, render_rates, cpu_per_pair = [], [], []
    with tempfile.TemporaryDirectory(prefix="bench_sim_") as tmp:
        for r in range(args.repeats):
            opts = SimOptions(out_dir=str(Path(tmp) / f"run{r}"), builtin=args.builtin, start=args.start,
                              duration=args.duration, seed=r, bag=False, motion_blur=args.motion_blur,
                              quiet=True)
            m = simulate(opts)
            tm = m["timing"]
            rates.append(m["frames"] / tm["frames_wall_s"])
            render_rates.append(1.0 / tm["median_pair_render_s"])
            cpu_per_pair.append(tm["frames_cpu_s"] / m["frames"])
            print(f"repeat {r}: {m['frames']} pairs, {rates[-1]:.1f} pairs/s with PNG writes, "
                  f"{render_rates[-1]:.1f} pairs/s rendering (median pair), "
                  f"{1000 * cpu_per_pair[-1]:.1f} ms CPU per pair")
    load = os.getloadavg()
    print(f"bench sim ({args.builtin}, {args.duration:g} s x {args.repeats}, 752x480 stereo"
          f"{', motion blur' if args.motion_blur else ''}, {os.cpu_count()} CPUs, "
          f"load average {load[0]:.2f}):")
    print(f"  median rate           {np.median(rates):.1f} stereo pairs/s (render + noise + PNG writes)")
    print(f"  median render rate    {np.median(render_rates):.1f} stereo pairs/s")
    print(f"  median CPU per pair   {1000 * np.median(cpu_per_pair):.1f} ms")
    return 0
