"""`vins-tools demo`: the main job. Input -> VINS-Stereo -> evaluation -> report folder -> one-screen summary.

Input: the embedded default (simulator built-in `hover_then_fly`, fixed seed, cached under results/sim_cache so a
second run reuses it), or the user's EuRoC data (`--bag FILE` or `--asl DIR`, optional `--gt FILE`; an ASL folder
is converted once to a bag under results/demo_input for the ROS pipeline).
Run: the ROS pipeline through launch/vins_stereo_bag.launch (Debian ROS, a private roscore port so that nothing else on
the machine is touched), or the offline runner with `--offline`. CPU per process is sampled at 2 Hz (cpu_monitor).
Every process started here runs in its own session; on any exit (end, error, Ctrl-C, SIGTERM, SIGHUP) the
Supervisor sends SIGINT, then SIGTERM, then SIGKILL to every process of those trees it has seen, by pid, and
verifies that none is left. Nothing is faked: a missing piece is named and the demo stops with exit code 3.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import psutil

from . import run_io
from .cpu_monitor import CpuMonitor
from .errors import ToolError
from .paths import REPO_ROOT, default_config, offline_runner

DEFAULT_BUILTIN = "hover_then_fly"
DEFAULT_SEED = 1
EXIT_MISSING = 3
ROS_ENV_DROP = ("VIRTUAL_ENV", "PYTHONPATH", "PYTHONHOME", "ROS_MASTER_URI", "ROS_HOSTNAME", "ROS_IP")


def log(msg: str) -> None:
    print(f"[demo] {msg}", flush=True)


class Missing(ToolError):
    """A piece of the pipeline that does not exist (yet): named, never worked around."""


# --- processes ---------------------------------------------------------------------------------------------------
class Interrupted(Exception):
    pass


def _raise_interrupted(signum, _frame):
    raise Interrupted(signal.Signals(signum).name)


LAUNCH_WATCH_S = 120.0  # Supervisor.wait reads roslaunch's log for nodes it could not start this long


@dataclass
class Supervisor:
    """Starts children in their own sessions and ends every process of their trees on shutdown()."""
    grace_s: float = float(os.environ.get("VINS_DEMO_GRACE_S", "10"))
    procs: list[subprocess.Popen] = field(default_factory=list)
    monitors: list[CpuMonitor] = field(default_factory=list)

    def start(self, cmd: list[str], log_path: Path, env: dict | None = None, cpu_csv: Path | None = None,
              cwd: Path | None = None) -> subprocess.Popen:
        log_path.parent.mkdir(parents=True, exist_ok=True)
        with open(log_path, "wb") as fh:
            proc = subprocess.Popen(cmd, stdout=fh, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                    env=env, cwd=cwd, start_new_session=True)
        self.procs.append(proc)
        mon = CpuMonitor(proc.pid, out_csv=cpu_csv)
        mon.sample()  # know the root at once, even if shut down before the first tick
        self.monitors.append(mon.start())
        return proc

    def wait(self, proc: subprocess.Popen, timeout_s: float, log_path: Path | None = None) -> int:
        """Exit code of `proc`; with log_path, stops early when roslaunch says it cannot launch a node (it would
        otherwise run on without it until the timeout)."""
        start = time.monotonic()
        deadline = start + timeout_s
        while True:
            try:
                return proc.wait(timeout=min(2.0, max(0.0, deadline - time.monotonic())))
            except subprocess.TimeoutExpired:
                pass
            # roslaunch starts every node within its first seconds: the log is read only then
            early = time.monotonic() - start < LAUNCH_WATCH_S
            failed = unlaunchable_node(log_path) if log_path is not None and early else None
            if failed is not None:
                raise ToolError(f"roslaunch could not start a node: {failed} (see {log_path})")
            if time.monotonic() >= deadline:
                raise ToolError(f"{' '.join(proc.args[:3])}... still running after {timeout_s:.0f} s; stopped")

    def _tree(self) -> list[psutil.Process]:
        found: dict[int, psutil.Process] = {}
        for mon in self.monitors:
            for p in mon.alive():
                found[p.pid] = p
            for p in mon.tree():
                found.setdefault(p.pid, p)
        return [p for p in found.values() if p.pid != os.getpid()]

    @staticmethod
    def _signal(procs: list[psutil.Process], sig: int) -> None:
        for p in procs:
            try:
                p.send_signal(sig)
            except psutil.Error:
                pass

    def alive(self) -> list[psutil.Process]:
        out = []
        for p in self._tree():
            try:
                if p.is_running() and p.status() != psutil.STATUS_ZOMBIE:
                    out.append(p)
            except psutil.Error:
                continue
        return out

    def shutdown(self) -> list[int]:
        """SIGINT (roslaunch's orderly shutdown) -> SIGTERM -> SIGKILL; returns pids that survived (should be [])."""
        with _SignalsHeld():
            return self._shutdown()

    def _shutdown(self) -> list[int]:
        for mon in self.monitors:
            mon.sample()  # pick up nodes started since the last tick
        left = self.alive()
        if left:
            # SIGINT first to the roots only: roslaunch then stops its nodes and roscore in order
            roots = [p for p in left if p.pid in {q.pid for q in self.procs}]
            self._signal(roots or left, signal.SIGINT)
            for sig, wait_s in ((None, self.grace_s), (signal.SIGTERM, 3.0), (signal.SIGKILL, 2.0)):
                if sig is not None:
                    self._signal(left, sig)
                _, left = psutil.wait_procs(left, timeout=wait_s)
                left = [p for p in left if p.is_running() and p.status() != psutil.STATUS_ZOMBIE]
                if not left:
                    break
        for proc in self.procs:
            try:
                proc.wait(timeout=1.0)  # reap
            except subprocess.TimeoutExpired:
                pass
        for mon in self.monitors:
            mon.stop()
        return [p.pid for p in left]


def install_signal_handlers() -> dict:
    """SIGTERM and SIGHUP end the demo like Ctrl-C does (through the finally that shuts children down).

    SIGINT is set explicitly: a background job of a non-interactive shell (scripts/run_demo.sh) starts with it
    ignored, and Python then would not raise KeyboardInterrupt.
    """
    saved = {signal.SIGINT: signal.signal(signal.SIGINT, signal.default_int_handler)}
    for sig in (signal.SIGTERM, signal.SIGHUP):
        saved[sig] = signal.signal(sig, _raise_interrupted)
    return saved


def restore_signal_handlers(saved: dict) -> None:
    for sig, handler in saved.items():
        signal.signal(sig, handler)


class _SignalsHeld:
    """Ignore INT/TERM/HUP while shutting down, so that a second Ctrl-C cannot cut the cleanup short."""
    SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)

    def __enter__(self):
        self.saved = {}
        if threading.current_thread() is threading.main_thread():
            for sig in self.SIGNALS:
                self.saved[sig] = signal.signal(sig, signal.SIG_IGN)
        return self

    def __exit__(self, *exc):
        for sig, handler in self.saved.items():
            signal.signal(sig, handler)
        return False


# --- inputs ------------------------------------------------------------------------------------------------------
@dataclass
class Inputs:
    name: str
    bag: Path | None
    asl: Path | None
    gt: Path | None
    description: str


def _tools_cmd(*args: str) -> list[str]:
    return [sys.executable, "-m", "vins_py_tools.cli", *args]


def _find_bag(folder: Path) -> Path | None:
    bags = sorted(folder.rglob("*.bag"))
    return bags[0] if bags else None


def _asl_gt(asl: Path) -> Path | None:
    for base in (asl / "mav0", asl):
        p = base / "state_groundtruth_estimate0" / "data.csv"
        if p.is_file():
            return p
    return None


def _asl_root(folder: Path) -> Path | None:
    for base in [folder] + sorted(p.parent for p in folder.rglob("mav0")):
        if (base / "mav0" / "cam0" / "data.csv").is_file() or (base / "cam0" / "data.csv").is_file():
            return base
    return None


def simulate_default(cache_root: Path, seed: int, duration: float | None, need_bag: bool) -> Inputs:
    """The embedded default, rendered once per (seed, duration) by `vins-tools simulate` and then reused."""
    from .bench.accuracy import Sequence, ensure_sequence

    seq = Sequence(DEFAULT_BUILTIN, DEFAULT_BUILTIN, "builtin")
    check = subprocess.run(_tools_cmd("simulate", "--help"), capture_output=True, text=True)
    if check.returncode != 0:
        raise Missing("`vins-tools simulate` is not available yet (the simulator command is not registered)")
    out = ensure_sequence(seq, seed, duration, cache_root, quiet=False, bag=need_bag)
    log(f"simulated sequence (cached): {out}")
    asl = _asl_root(out)
    bag = _find_bag(out)
    if need_bag and bag is None:
        raise ToolError(f"{out}: the simulator wrote no .bag file")
    gt = _asl_gt(asl) if asl else None
    if gt is None:
        raise ToolError(f"{out}: no state_groundtruth_estimate0/data.csv in the simulator output")
    return Inputs(DEFAULT_BUILTIN, bag, asl, gt, f"simulated built-in {DEFAULT_BUILTIN}, seed {seed}")


def user_inputs(args: argparse.Namespace, cache_root: Path, need_bag: bool) -> Inputs:
    gt = Path(args.gt) if args.gt else None
    if gt is not None and not gt.is_file():
        raise ToolError(f"{gt}: no such ground-truth file")
    if args.bag:
        bag = Path(args.bag)
        if not bag.is_file():
            raise ToolError(f"{bag}: no such bag file")
        if gt is None:
            side = Path(str(bag)[: -len(bag.suffix)] + ".gt.tum")
            gt = side if side.is_file() else None
        return Inputs(bag.stem, bag, None, gt, f"bag {bag}")
    asl = Path(args.asl)
    root = _asl_root(asl) if asl.is_dir() else None
    if root is None:
        raise ToolError(f"{asl}: not an ASL folder (no mav0/cam0/data.csv)")
    gt = gt or _asl_gt(root)
    bag = None
    if need_bag:  # the ROS pipeline plays a bag: convert once, cache beside the other inputs
        bag = cache_root / f"{root.resolve().name}.bag"
        data = root / "mav0" if (root / "mav0").is_dir() else root
        if not bag.is_file() or bag.stat().st_mtime < data.stat().st_mtime:
            log(f"converting {root} to {bag} (vins-tools euroc2bag)")
            cache_root.mkdir(parents=True, exist_ok=True)
            r = subprocess.run(_tools_cmd("euroc2bag", str(root), str(bag), "--quiet"))
            if r.returncode != 0:
                raise ToolError(f"euroc2bag of {root} failed (exit {r.returncode})")
    return Inputs(root.resolve().name, bag, root, gt, f"ASL folder {root}")


# --- running VINS-Stereo -----------------------------------------------------------------------------------------
def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def ros_env(ros_home: Path, port: int) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ROS_ENV_DROP}
    env["PATH"] = "/usr/bin:" + env.get("PATH", "")   # Debian's python3 and ROS, not the venv's
    env["ROS_MASTER_URI"] = f"http://127.0.0.1:{port}"
    env["ROS_HOSTNAME"] = "127.0.0.1"
    env["ROS_HOME"] = str(ros_home)                     # logs of this run stay in its folder
    return env


def check_ros(launch: Path, root: Path = REPO_ROOT) -> None:
    """root: the checkout whose install/ runs the launch (another one for `bench timing --against`)."""
    missing = []
    if not launch.is_file():
        missing.append(f"launch file {launch}")
    if not (root / "install" / "setup.bash").is_file():
        missing.append(f"{root / 'install' / 'setup.bash'} (run scripts/setup.sh in {root})")
    if not Path("/usr/bin/roslaunch").is_file():
        missing.append("/usr/bin/roslaunch (Debian ros-core; scripts/setup.sh installs it)")
    lib_dirs = [root / "install" / p / "lib" for p in ("feature_tracker", "vins_estimator")]
    for d in lib_dirs:
        if not any(d.glob("lib*nodelet*.so")) and not any(d.glob("lib*_ros*.so")):
            missing.append(f"the nodelet library in {d} (ROS part of {d.parent.name} not built yet)")
    if missing:
        raise Missing("cannot run the ROS pipeline, missing: " + "; ".join(missing))


def ros_command(launch: Path, bag: Path, rate: float, config: Path, run_dir: Path, port: int,
                root: Path = REPO_ROOT) -> list[str]:
    setup = root / "install" / "setup.bash"
    args = [f"bag:={bag.resolve()}", f"rate:={rate:g}", f"config:={config.resolve()}",
            f"output_dir:={run_dir.resolve()}"]
    # exec: roslaunch becomes the session leader the supervisor signals
    script = f'source "{setup}" && exec roslaunch -p {port} "{launch}" ' + " ".join(f'"{a}"' for a in args)
    return ["bash", "-c", script]


def offline_command(runner: Path, inputs: Inputs, config: Path, run_dir: Path) -> list[str]:
    if not runner.is_file():
        raise Missing(f"the offline runner {runner} is not built yet")
    src = ["--asl", str(inputs.asl)] if inputs.asl else ["--bag", str(inputs.bag)]
    return [str(runner), "--config", str(config), *src, "--output", str(run_dir)]


def check_input(runner: Path, config: Path, inputs: Inputs, use_bag: bool, timeout_s: float = 300.0) -> str:
    """`vins_offline --check`: the config and the input (topics, message counts, image size against the config)
    validated by the same C++ readers the runner uses, before roscore or any node starts."""
    if not runner.is_file():
        raise Missing(f"the offline runner {runner} (it also checks the input) is not built yet")
    src = ["--bag", str(inputs.bag)] if use_bag else ["--asl", str(inputs.asl)]
    r = subprocess.run([str(runner), "--config", str(config), *src, "--check"], capture_output=True, text=True,
                       stdin=subprocess.DEVNULL, timeout=timeout_s)
    if r.returncode != 0:
        msg = (r.stderr or r.stdout).strip().replace("vins_offline: error: ", "")
        raise ToolError(f"input refused, nothing was started: {msg or f'vins_offline --check exit {r.returncode}'}")
    return r.stdout.strip().replace("vins_offline: ", "")


def run_pipeline(sup: Supervisor, cmd: list[str], run_dir: Path, env: dict | None, timeout_s: float,
                 what: str) -> float:
    run_dir.mkdir(parents=True, exist_ok=True)
    log(f"running {what}: {' '.join(cmd) if cmd[0] != 'bash' else cmd[2]}")
    t0 = time.monotonic()
    proc = sup.start(cmd, run_dir / "pipeline.log", env=env, cpu_csv=run_dir / run_io.CPU_USAGE, cwd=REPO_ROOT)
    code = sup.wait(proc, timeout_s, run_dir / "pipeline.log" if cmd[0] == "bash" else None)
    wall = time.monotonic() - t0
    if code != 0:
        tail = (run_dir / "pipeline.log").read_text(errors="replace").splitlines()[-15:]
        raise ToolError(f"{what} exited with code {code} after {wall:.0f} s; last lines of "
                        f"{run_dir / 'pipeline.log'}:\n    " + "\n    ".join(tail))
    if cmd[0] == "bash":  # roslaunch exits 0 whichever required process ended it: the first one must be the player
        died = first_required_death(run_dir / "pipeline.log")
        if died is not None and not died[0].startswith("player"):
            raise ToolError(f"node {died[0]} died ({died[1]}) before the bag ended; see {run_dir / 'pipeline.log'}")
        if not (run_dir / run_io.SUMMARY).is_file():
            raise ToolError(f"the estimator wrote no {run_dir / run_io.SUMMARY}; see {run_dir / 'pipeline.log'}")
    log(f"{what} finished in {wall:.1f} s")
    return wall


def unlaunchable_node(log_path: Path) -> str | None:
    """roslaunch's "cannot launch node of type [...]" line, if the log has one."""
    if not log_path.is_file():
        return None
    m = re.search(r"cannot launch node of type \[[^\]]+\][^\n]*", log_path.read_text(errors="replace"))
    return m.group(0) if m else None


def first_required_death(log_path: Path) -> tuple[str, str] | None:
    """(node name, exit code text) of roslaunch's first "REQUIRED process [name] has died!" line."""
    lines = log_path.read_text(errors="replace").splitlines() if log_path.is_file() else []
    for k, line in enumerate(lines):
        m = re.search(r"REQUIRED process \[([^\]]+)\] has died!", line)
        if m:
            return m.group(1), (lines[k + 1].strip() if k + 1 < len(lines) else "")
    return None


# --- summary -----------------------------------------------------------------------------------------------------
def _f(x, fmt: str = ".3f", unit: str = "") -> str:
    return "n/a" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:{fmt}}{unit}"


def summary_text(s: dict, inputs: Inputs, mode: str, report_md: Path) -> str:
    lines = [f"=== VINS-Stereo on {inputs.description} ({mode})"]
    if "ate_posyaw_m" in s:
        rot = "rot n/a: static" if s.get("static") else f"rot {_f(s['ate_rot_posyaw_deg'], '.2f')} deg"
        lines.append(f"ATE RMSE     posyaw {_f(s['ate_posyaw_m'])} m   se3 {_f(s['ate_se3_m'])} m   "
                     f"({rot}; {s['num_matched']} poses, {s['gt_length_m']:.1f} m path)")
        if s.get("static"):
            lines.append(f"Static run   estimate drifts {_f(s['drift_pos_m'] * 1000, '.1f')} mm, "
                         f"{_f(s['drift_rot_deg'], '.2f')} deg from its first pose (ground truth moves "
                         f"{_f(s['gt_motion_m'] * 1000, '.1f')} mm)")
        lines.append(f"RPE          {_f(s['rpe_trans_perc_posyaw'], '.2f')} % of distance, "
                     f"{_f(s['rpe_rot_deg_per_m_posyaw'], '.3f')} deg/m")
    init = s.get("init_time_s")
    resets = s.get("events", {}).get("reset", s.get("run_summary", {}).get("resets", 0))
    lines.append(f"Init         {_f(init, '.2f', ' s after the first frame') if init is not None else 'NOT initialized'}"
                 f"   resets {resets}")
    lines.append(f"Output       window {_f(s.get('trajectory_hz'), '.1f')} Hz, IMU-propagated "
                 f"{_f(s.get('imu_propagate_hz'), '.1f')} Hz")
    from .timing import ModuleStats, format_table

    groups = [(kind, None, [ModuleStats(**r) for r in s.get("timing", {}).get(kind, [])])
              for kind in ("frontend", "backend") if s.get("timing", {}).get(kind)]
    if groups:
        lines.append("Timing (paper Table 2 layout):")
        lines += ["  " + line for line in format_table(groups).splitlines()]
    cpu = s.get("cpu", {})
    if cpu:
        top = sorted(cpu.items(), key=lambda kv: -kv[1]["mean_percent"])[:4]
        lines.append("CPU          " + ", ".join(f"{k} {v['mean_percent']:.0f} %" for k, v in top)
                     + (f"; {s['cpu_seconds_per_data_second']:.2f} CPU s per s of data"
                        if s.get("cpu_seconds_per_data_second") else ""))
    if s.get("warning"):
        lines.append(f"WARNING      {s['warning']}")
    lines.append(f"Report       {report_md}")
    return "\n".join(lines)


def clear_report(out: Path) -> None:
    import shutil
    for name in ("report.md", "report.json", "trajectory_top.png", "error_over_time.png", "cpu_usage.png"):
        (out / name).unlink(missing_ok=True)
    for d in ("init", "run"):
        if (out / d).is_dir():
            shutil.rmtree(out / d)


# --- command -----------------------------------------------------------------------------------------------------
def run(args: argparse.Namespace) -> int:
    saved = install_signal_handlers()
    try:
        return _run(args)
    finally:
        restore_signal_handlers(saved)


def _run(args: argparse.Namespace) -> int:
    out = Path(args.out)
    cache = Path(args.cache)
    config = Path(args.config)
    if not config.is_file():
        raise ToolError(f"{config}: no such config file")
    mode = "offline runner" if args.offline else f"ROS pipeline, {Path(args.launch).name} rate {args.rate:g}"
    clear_report(out)  # the folder shows the last run only, never a stale report beside a failed run
    sup = Supervisor()
    try:
        # check the pipeline first: no point rendering a sequence that nothing can run
        if not args.offline:
            check_ros(Path(args.launch))
        elif not Path(args.runner).is_file():
            raise Missing(f"the offline runner {args.runner} is not built yet")
        if args.bag or args.asl:
            inputs = user_inputs(args, cache, need_bag=not args.offline)
        else:
            log(f"input: the embedded default (simulator built-in {DEFAULT_BUILTIN}, seed {args.seed}); "
                f"rendered on the first run (about a minute), reused afterwards")
            inputs = simulate_default(Path(args.sim_cache), args.seed, args.duration, need_bag=not args.offline)
        log(f"input: {inputs.description}; ground truth: {inputs.gt or 'none'}")
        if not args.offline:  # the offline runner makes the same checks itself before writing anything
            log(check_input(Path(args.runner), config, inputs, use_bag=True))
        run_dir = out / "run"
        if args.offline:
            run_pipeline(sup, offline_command(Path(args.runner), inputs, config, run_dir), run_dir, dict(os.environ),
                         args.timeout, "offline runner")
        else:
            port = free_port()
            cmd = ros_command(Path(args.launch), inputs.bag, args.rate, config, run_dir, port)
            run_pipeline(sup, cmd, run_dir, ros_env(out / "ros_home", port), args.timeout,
                         f"roslaunch {Path(args.launch).name} (roscore on port {port})")
    except Missing as exc:
        print(f"vins-tools demo: cannot run: {exc}", file=sys.stderr)
        print("vins-tools demo: nothing was evaluated; no results were written.", file=sys.stderr)
        return EXIT_MISSING
    except (KeyboardInterrupt, Interrupted) as exc:
        log(f"interrupted ({str(exc) or 'Ctrl-C'}): stopping every process started")
        raise KeyboardInterrupt from None
    finally:
        left = sup.shutdown()
        if left:
            print(f"vins-tools demo: warning: processes {left} did not exit", file=sys.stderr)
    if inputs.gt is None:
        log("no ground truth given (--gt): the run's outputs are in " + str(run_dir) + ", no accuracy computed")
        return 0
    from .report import make_report

    context = {"input": inputs.description, "pipeline": mode, "config": str(config)}
    summary = make_report(run_dir, inputs.gt, out, title=f"VINS-Stereo: {inputs.name}", context=context)
    print(summary_text(summary, inputs, mode, out / "report.md"))
    return 0


def add_arguments(p: argparse.ArgumentParser) -> None:
    src = p.add_mutually_exclusive_group()
    src.add_argument("--bag", help="a EuRoC-style ROS bag (/cam0/image_raw, /cam1/image_raw, /imu0)")
    src.add_argument("--asl", help="a EuRoC ASL folder (mav0/cam0, cam1, imu0)")
    p.add_argument("--gt", help="ground truth (EuRoC csv or TUM); default: the ASL folder's or the bag's X.gt.tum")
    p.add_argument("--offline", action="store_true", help="use the offline runner instead of ROS")
    p.add_argument("--rate", type=float, default=1.0, help="rosbag play rate (ROS pipeline)")
    p.add_argument("--config", default=str(default_config()), help="VINS-Stereo YAML config")
    p.add_argument("--launch", default=str(REPO_ROOT / "launch" / "vins_stereo_bag.launch"), help=argparse.SUPPRESS)
    p.add_argument("--runner", default=str(offline_runner()), help=argparse.SUPPRESS)
    p.add_argument("--seed", type=int, default=DEFAULT_SEED, help="simulator seed of the embedded default")
    p.add_argument("--duration", type=float, default=None, help="seconds of the embedded default (default: all)")
    p.add_argument("--out", default=str(REPO_ROOT / "results" / "demo"), help="report folder")
    p.add_argument("--cache", default=str(REPO_ROOT / "results" / "demo_input"), help="bags converted from --asl")
    p.add_argument("--sim-cache", default=str(REPO_ROOT / "results" / "sim_cache"), help="simulated sequences")
    p.add_argument("--timeout", type=float, default=900.0, help="stop the pipeline after this many seconds")


def register(sub) -> None:
    p = sub.add_parser("demo", help="the main job: simulate (or take a bag/ASL), run VINS-Stereo, evaluate, report",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(p)
    p.set_defaults(func=run)
