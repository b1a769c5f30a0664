"""`vins-tools bench timing`: Table 2 layout for one full sequence, and CPU seconds per second of data.

1. Offline runner on the sequence (as fast as the CPU allows): per-module mean, median, p95 and rate (timing.py),
   the whole process's CPU seconds (rusage, all threads) per second of data, and the speed as a multiple of real time;
   once from the ASL folder (PNG decoding included) and once from the bag (raw images: the figure without decoding).
   With the ROS pipeline also once from the bag paced at --rate (vins_offline --rate: each message at its stamp, as
   rosbag play sends it): the same work and results as the unpaced run, on input that arrives as it does live. On
   this machine (a KVM guest) that alone costs ~1.6x the unpaced CPU: a vCPU that idles between the 200 Hz IMU
   samples runs slower after each wake-up (docs/benchmarks.md "Timing"). It separates that cost from ROS's own.
2. ROS pipeline (launch/vins_stereo_bag.launch, rosbag play at --rate, private roscore port): the same table from the
   nodelets' CSVs and the CPU seconds of every process of the launch (psutil at 2 Hz, per process) per second of data.
Default sequence: the embedded default (hover_then_fly, 65 s); `--sequence NAME` takes one of the accuracy suite.
`--repeat N` runs all of it N times, round by round (so that each round's runs see the same phase of a machine whose
speed drifts: this VM's moves by up to 1.5x within an hour), prints the tables of the last round and the CPU figures
of every round with their medians, and judges the targets by the medians.
`--against CHECKOUT` also runs the ROS pipeline of another built checkout (a git worktree of an older commit) in every
round, alternating which of the two runs first, and prints the per-round ratio of the VINS-Stereo processes' CPU:
two runs minutes apart see the same phase, so the ratio holds where the absolute figure moves with the machine.
`--write-docs` puts the tables into docs/benchmarks.md between `<!-- timing:begin -->` and `<!-- timing:end -->`.
"""
from __future__ import annotations

import argparse
import json
import signal
import statistics
import sys
from pathlib import Path

from .. import run_io, timing
from ..errors import ToolError
from ..paths import REPO_ROOT, default_config
from . import accuracy


def table_for(run_dir: Path) -> tuple[str, str, float]:
    csvs = [p for p in (run_dir / run_io.TIMING_FRONTEND, run_dir / run_io.TIMING_BACKEND) if p.is_file()]
    if not csvs:
        raise ToolError(f"{run_dir}: the run wrote no timing_frontend.csv / timing_backend.csv")
    groups = timing.stats_for_files(csvs)
    data_s = float("nan")
    if (run_dir / run_io.TIMING_FRONTEND).is_file():
        _, t = run_io.read_timing(run_dir / run_io.TIMING_FRONTEND)
        data_s = timing.observed_seconds(t["stamp_ns"])
    return timing.format_table(groups), timing.format_table(groups, markdown=True), data_s


# CPU targets of issue 14 [CPU s per s of data]: the offline runner without image decoding (run from the bag, whose
# images are raw), and VINS-Stereo's own processes in the ROS pipeline. Printed as ratios.
OFFLINE_NO_DECODE_TARGET = 0.25
ROS_VINS_TARGET = 0.30


def bench_offline(args, source: Path, out: Path, from_bag: bool = False, paced: bool = False) -> dict:
    """The offline runner on the ASL folder (PNG decoding included), or on the bag (raw images: no decoding), or on
    the bag paced at args.rate (paced: source is the bag)."""
    run_dir = out / ("offline_bag_paced" if paced else "offline_bag" if from_bag else "offline")
    res = accuracy.run_offline(Path(args.runner), Path(args.config), source, run_dir,
                               extra=["--rate", f"{args.rate:g}"] if paced else None,
                               source_flag="--bag" if from_bag or paced else "--asl")
    status = "ok"
    if res.exit_code != 0:
        # still tabulate what it wrote (a crash at exit leaves complete CSVs), but say so and fail the command
        status = (f"runner killed by {signal.Signals(-res.exit_code).name}" if res.exit_code < 0
                  else f"runner exit {res.exit_code}") + f" (see {res.log})"
        print(f"WARNING: {status}", file=sys.stderr)
    text, md, data_s = table_for(res.run_dir)
    name = (f"offline runner from the bag paced at rate {args.rate:g} (input as rosbag play sends it, no ROS)" if paced
            else "offline runner from the bag (raw images, no decoding)" if from_bag else "offline runner")
    return {"pipeline": name, "status": status, "from_bag": from_bag, "paced": paced, "table": text, "markdown": md,
            "data_s": data_s, "wall_s": res.wall_s,
            "cpu_s": res.cpu_s, "cpu_per_data_s": res.cpu_s / data_s, "x_real_time": data_s / res.wall_s,
            "per_process": {"vins_offline": res.cpu_s}}


def bench_ros(args, bag: Path, out: Path, against: Path | None = None) -> dict:
    """The ROS pipeline of this checkout, or with `against` of another built checkout (its own install, launch file
    and default config, whose keys are those its C++ reads)."""
    from .. import demo

    root = against or REPO_ROOT
    launch = bag_launch(against) if against else Path(args.launch)
    config = root / "config" / "euroc" / "euroc_stereo_imu.yaml" if against else Path(args.config)
    demo.check_ros(launch, root)
    run_dir = out / ("ros_against" if against else "ros")
    if run_dir.exists():
        import shutil
        shutil.rmtree(run_dir)
    sup = demo.Supervisor()
    saved = demo.install_signal_handlers()
    port = demo.free_port()
    try:
        wall = demo.run_pipeline(sup, demo.ros_command(launch, bag, args.rate, config, run_dir, port, root),
                                 run_dir, demo.ros_env(out / "ros_home", port), args.timeout,
                                 f"roslaunch {launch.name} rate {args.rate:g}")
    finally:
        left = sup.shutdown()
        demo.restore_signal_handlers(saved)
        if left:
            print(f"warning: processes {left} did not exit", file=sys.stderr)
    per: dict[str, float] = {}
    vins = 0.0
    for mon in sup.monitors:
        for s in mon.seen.values():
            per[s.label] = per.get(s.label, 0.0) + s.cpu_seconds
            vins += 0.0 if s.infrastructure else s.cpu_seconds
    text, md, data_s = table_for(run_dir)
    total = sum(per.values())
    name = f"ROS pipeline (rate {args.rate:g})"
    if against:
        name += f" of {against} ({checkout_revision(against)})"
    return {"pipeline": name, "status": "ok", "table": text, "markdown": md, "data_s": data_s,
            "wall_s": wall, "cpu_s": total, "cpu_per_data_s": total / data_s, "x_real_time": data_s / wall,
            "vins_cpu_per_data_s": vins / data_s, "per_process": per, "against": bool(against)}


def bag_launch(root: Path) -> Path:
    """The bag launch file of a checkout (another one's for --against)."""
    return root / "launch" / "vins_stereo_bag.launch"


def checkout_revision(root: Path) -> str:
    """Short commit of a checkout ("unknown revision" when git cannot tell)."""
    import subprocess

    r = subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    return r.stdout.strip() if r.returncode == 0 and r.stdout.strip() else "unknown revision"


def pair_lines(rounds: list[list[dict]], markdown: bool) -> list[str]:
    """With --against: per round the ratio of this checkout's VINS-Stereo processes to the other's, and the median.
    The ratio of two runs minutes apart holds across this VM's phases, which move each figure by up to 1.5x."""
    ratios = []
    for rd in rounds:
        own = [r for r in rd if "vins_cpu_per_data_s" in r and not r.get("against")]
        other = [r for r in rd if r.get("against")]
        if own and other and other[0]["vins_cpu_per_data_s"] > 0:
            ratios.append(own[0]["vins_cpu_per_data_s"] / other[0]["vins_cpu_per_data_s"])
    if not ratios:
        return []
    b = "**" if markdown else ""
    lower = sum(1 for x in ratios if x < 1.0)
    return [f"VINS-Stereo processes, this checkout / the other, per round (alternating which runs first): "
            + ", ".join(f"{x:.3f}" for x in ratios) + f"; median {b}{statistics.median(ratios):.3f}{b}, "
            f"this checkout lower in {lower} of {len(ratios)}"]


def cpu_lines(r: dict, markdown: bool) -> str:
    s = (f"{r['pipeline']}: {r['cpu_s']:.1f} CPU s for {r['data_s']:.1f} s of data = "
         f"**{r['cpu_per_data_s']:.2f} CPU s per s of data** (wall {r['wall_s']:.1f} s, "
         f"{r['x_real_time']:.1f}x real time)")
    if r.get("from_bag"):
        s += (f"; {r['cpu_per_data_s'] / OFFLINE_NO_DECODE_TARGET:.2f}x the target of {OFFLINE_NO_DECODE_TARGET:g} "
              "without image decoding")
    if r.get("paced") and "unpaced_cpu_s" in r:
        s += f"; {r['cpu_s'] / r['unpaced_cpu_s']:.2f}x the CPU of the same run unpaced"
    if "vins_cpu_per_data_s" in r:
        s += f"; VINS-Stereo processes alone (no roscore, roslaunch, rosbag) {r['vins_cpu_per_data_s']:.2f} CPU s per s"
        if not r.get("against"):
            s += f" = {r['vins_cpu_per_data_s'] / ROS_VINS_TARGET:.2f}x the target of {ROS_VINS_TARGET:g}"
    if "paced_cpu_s" in r:
        s += (f" ({r['vins_cpu_per_data_s'] * r['data_s'] / r['paced_cpu_s']:.2f}x the paced offline runner's CPU, "
              f"{r['vins_cpu_per_data_s'] * r['data_s'] / r['unpaced_cpu_s']:.2f}x the unpaced one's)")
    s += "; per process: " + ", ".join(f"{k} {v:.1f} s" for k, v in sorted(r["per_process"].items(),
                                                                           key=lambda kv: -kv[1]))
    return s if markdown else s.replace("**", "")


def median_lines(rounds: list[list[dict]], markdown: bool) -> list[str]:
    """Per pipeline: the CPU per second of data of every round and its median, against its target if it has one."""
    b = "**" if markdown else ""
    lines = []
    for i, r in enumerate(rounds[-1]):
        key = "vins_cpu_per_data_s" if "vins_cpu_per_data_s" in r else "cpu_per_data_s"
        vals = [rd[i][key] for rd in rounds if i < len(rd) and key in rd[i]]
        med = statistics.median(vals)
        what = "VINS-Stereo processes" if key == "vins_cpu_per_data_s" else "CPU s per s of data"
        target = (None if r.get("against") else ROS_VINS_TARGET if key == "vins_cpu_per_data_s"
                  else OFFLINE_NO_DECODE_TARGET if r.get("from_bag") else None)
        s = (f"{r['pipeline']}, {what} over {len(vals)} rounds: " + ", ".join(f"{v:.3f}" for v in vals)
             + f"; median {b}{med:.3f}{b}")
        if target is not None:
            s += f" = {med / target:.3f}x the target of {target:g}"
        lines.append(s)
    return lines


def run(args: argparse.Namespace) -> int:
    if args.repeat < 1:
        raise ToolError(f"--repeat {args.repeat}: give at least 1 round")
    if args.against:
        args.against = Path(args.against).resolve()
        if args.no_ros:
            raise ToolError("--against compares ROS pipelines; it cannot go with --no-ros")
        if args.against == REPO_ROOT.resolve():
            raise ToolError(f"--against {args.against}: that is this checkout")
        from .. import demo

        try:  # what each of its runs checks again, refused before the first round
            demo.check_ros(bag_launch(args.against), args.against)
        except demo.Missing as exc:
            raise ToolError(f"--against {args.against}: no built ROS pipeline there ({exc})") from None
    base = Path(args.out)
    seqs = {s.name: s for s in accuracy.suite()}
    if args.sequence not in seqs:
        raise ToolError(f"unknown sequence {args.sequence}; known: {', '.join(seqs)}")
    seq = seqs[args.sequence]
    sim = accuracy.ensure_sequence(seq, args.seed, args.duration, Path(args.cache), bag=not args.no_ros)
    rounds: list[list[dict]] = []
    ros_failed = False
    for k in range(args.repeat):
        out = base / f"round{k + 1}" if args.repeat > 1 else base
        results, failed = run_round(args, sim, out, k)
        rounds.append(results)
        ros_failed = ros_failed or failed
    results = rounds[-1]
    for r in results:
        print(f"\n=== {r['pipeline']}, {seq.name} ({r['data_s']:.1f} s of data)")
        print(r["table"])
        print(cpu_lines(r, markdown=False))
        if r["status"] != "ok":
            print(f"status: {r['status']}")
    if args.repeat > 1:
        print(f"\n=== CPU over the {args.repeat} rounds (tables above: the last)")
        print("\n".join(median_lines(rounds, markdown=False)))
    for line in pair_lines(rounds, markdown=False):
        print(line)
    base.mkdir(parents=True, exist_ok=True)
    (base / "results.json").write_text(json.dumps(results, indent=2, default=str) + "\n")
    if args.repeat > 1:
        (base / "rounds.json").write_text(json.dumps(rounds, indent=2, default=str) + "\n")
    if args.write_docs:
        cmd = "vins-tools bench timing " + " ".join(sys.argv[3:])
        parts = [f"Command: `{cmd.strip()}` (sequence {seq.name}, seed {args.seed}; {accuracy.machine_line()})."]
        for r in results:
            parts += ["", f"**{r['pipeline']}**" + ("" if r["status"] == "ok" else f" ({r['status']})"), "",
                      r["markdown"], "", cpu_lines(r, markdown=True)]
        if args.repeat > 1:
            parts += ["", f"**CPU over the {args.repeat} rounds** (tables above: the last round)", ""]
            parts += [f"- {line}" for line in median_lines(rounds, markdown=True)]
        parts += [f"- {line}" for line in pair_lines(rounds, markdown=True)]
        accuracy.write_docs_block("timing", "\n".join(parts), Path(args.docs))
        print(f"wrote the tables into {args.docs}")
    ok = all(r["status"] == "ok" for rd in rounds for r in rd)
    return 0 if ok and not ros_failed else 1


def run_round(args: argparse.Namespace, sim: Path, out: Path, k: int = 0) -> tuple[list[dict], bool]:
    """One round (index k): the offline runs and the ROS pipeline, with --against also the other checkout's ROS
    pipeline (it runs first in odd rounds, so that a drift of the machine's speed favours neither); the results, in
    the same order every round, and whether a ROS pipeline failed."""
    asl = accuracy.asl_root(sim)
    results = []
    ros_failed = False
    bags = sorted(sim.rglob("*.bag"))
    if not args.no_offline:
        results.append(bench_offline(args, asl, out))
        if bags:
            results.append(bench_offline(args, bags[0], out, from_bag=True))
            if not args.no_ros:
                results.append(bench_offline(args, bags[0], out, paced=True))
    if not args.no_ros:
        if not bags:
            raise ToolError(f"{sim}: the simulator wrote no .bag for the ROS pipeline")
        try:
            if getattr(args, "against", None):
                order = [None, args.against] if k % 2 == 0 else [args.against, None]
                results += sorted((bench_ros(args, bags[0], out, a) for a in order), key=lambda r: r["against"])
            else:
                results.append(bench_ros(args, bags[0], out))
        except ToolError as exc:
            print(f"ROS pipeline not measured: {exc}", file=sys.stderr)
            if not results:
                raise
            ros_failed = True  # the offline table is still printed, but the command fails
    bag_runs = {("paced" if r.get("paced") else "bag"): r for r in results if r.get("paced") or r.get("from_bag")}
    if "bag" in bag_runs and "paced" in bag_runs:  # the references of the paced and the ROS rows' ratios
        for r in results:
            if r.get("against"):
                continue
            if r.get("paced") or "vins_cpu_per_data_s" in r:
                r["unpaced_cpu_s"] = bag_runs["bag"]["cpu_s"]
            if "vins_cpu_per_data_s" in r:
                r["paced_cpu_s"] = bag_runs["paced"]["cpu_s"]
    return results, ros_failed


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--sequence", default="hover_then_fly", help="a sequence of the accuracy suite "
                   "(`vins-tools bench accuracy --list`)")
    p.add_argument("--duration", type=float, help="seconds of the sequence (default: full length)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--rate", type=float, default=1.0, help="rosbag play rate for the ROS pipeline")
    p.add_argument("--repeat", type=int, default=1, help="rounds of all runs; the CPU figures' medians over them")
    p.add_argument("--no-ros", action="store_true", help="offline runner only")
    p.add_argument("--no-offline", action="store_true", help="ROS pipeline only")
    p.add_argument("--against", metavar="CHECKOUT", help="also run the ROS pipeline of another built checkout of "
                   "this project (e.g. a git worktree of an older commit) in every round, alternating which runs "
                   "first, and print the ratio of the VINS-Stereo processes' CPU per round and its median")
    p.add_argument("--config", default=str(default_config()))
    p.add_argument("--runner", default=str(accuracy.offline_runner()))
    p.add_argument("--launch", default=str(bag_launch(REPO_ROOT)), help=argparse.SUPPRESS)
    p.add_argument("--timeout", type=float, default=1800.0)
    p.add_argument("--out", default=str(REPO_ROOT / "results" / "bench_timing"))
    p.add_argument("--cache", default=str(accuracy.SIM_CACHE))
    p.add_argument("--write-docs", action="store_true", help="write the tables into docs/benchmarks.md")
    p.add_argument("--docs", default=str(accuracy.DOCS), help=argparse.SUPPRESS)
