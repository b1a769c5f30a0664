"""CPU use per process of a running pipeline, sampled with psutil (default 2 Hz), like the paper's Figure 2.

The monitor walks the process tree under one root pid on every sample, so nodes that roslaunch starts later (and in
their own sessions) are picked up. CPU is in percent of one core, as in the paper. It also remembers every process it
saw, which the demo uses to end whatever is still alive when it exits.
"""
from __future__ import annotations

import csv
import os
from collections import Counter
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import psutil

from .errors import ToolError

CSV_HEADER = ("t_s", "pid", "label", "cpu_percent", "rss_mb", "cpu_seconds")


ROS_INFRASTRUCTURE = {"roslaunch", "rosmaster", "rosout", "rosbag", "play", "record", "rosversion", "bash", "sh",
                      "rosparam"}


def cmdline(proc: psutil.Process) -> list[str]:
    """The command line, empty when unreadable (a zombie or an exiting process reads empty too)."""
    try:
        return proc.cmdline()
    except (psutil.Error, OSError):
        return []


def process_program(proc: psutil.Process, cmd: list[str] | None = None) -> str:
    """Program name: the script for python programs (rosmaster, rosbag, ...), else the executable."""
    cmd = cmdline(proc) if cmd is None else cmd
    if not cmd:
        return "?"
    prog = os.path.basename(cmd[0])
    if prog.startswith("python") and len(cmd) > 1:
        prog = os.path.basename(cmd[1])
    return prog


def process_label(proc: psutil.Process, cmd: list[str] | None = None) -> str:
    """A readable name: the ROS node name (`__name:=x`), else the program name."""
    cmd = cmdline(proc) if cmd is None else cmd
    for a in cmd:
        if a.startswith("__name:="):
            return a.split(":=", 1)[1]
    if cmd:
        prog = process_program(proc, cmd)  # rosmaster, roslaunch, rosout are python scripts
        if prog == "nodelet" and len(cmd) > 1 and cmd[1] == "manager":
            return "nodelet_manager"
        return prog
    try:
        return proc.name()
    except psutil.Error:
        return "?"


def has_ros_name(cmd: list[str]) -> bool:
    return any(a.startswith("__name:=") for a in cmd)


@dataclass
class Seen:
    pid: int
    create_time: float
    label: str
    program: str = "?"
    cpu_seconds: float = 0.0
    named: bool = False          # label taken from the node's `__name:=` argument: final

    @property
    def infrastructure(self) -> bool:
        """roscore, roslaunch, rosbag play/record: not part of VINS-Stereo's own cost."""
        return self.program in ROS_INFRASTRUCTURE


@dataclass
class CpuMonitor:
    root_pid: int
    out_csv: Path | None = None
    rate_hz: float = 2.0
    include_root: bool = True
    seen: dict[int, Seen] = field(default_factory=dict)
    rows: list[tuple] = field(default_factory=list)

    def __post_init__(self) -> None:
        self._procs: dict[int, psutil.Process] = {}
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._t0 = time.monotonic()
        self._lock = threading.Lock()

    # --- process tree -------------------------------------------------------------------------------
    def tree(self) -> list[psutil.Process]:
        try:
            root = psutil.Process(self.root_pid)
            procs = ([root] if self.include_root else []) + root.children(recursive=True)
        except psutil.Error:
            procs = []
        return procs

    def sample(self) -> None:
        """One sample of every process of the tree (first sight of a process only primes cpu_percent)."""
        now = time.monotonic() - self._t0
        with self._lock:
            for p in self.tree():
                try:
                    if p.pid not in self._procs or self._procs[p.pid].create_time() != p.create_time():
                        self._procs[p.pid] = p
                        p.cpu_percent(None)
                        cmd = cmdline(p)
                        self.seen[p.pid] = Seen(p.pid, p.create_time(), process_label(p, cmd), process_program(p, cmd))
                        continue
                    proc = self._procs[p.pid]
                    with proc.oneshot():
                        cpu = proc.cpu_percent(None)
                        rss = proc.memory_info().rss / 2**20
                        times = proc.cpu_times()
                    seen = self.seen[p.pid]
                    seen.cpu_seconds = times.user + times.system
                    # First sight may fall between fork and exec (the parent's command line): read it again each
                    # sample until named by `__name:=`; an empty read (exiting process) keeps what was seen.
                    if not seen.named:
                        cmd = cmdline(proc)
                        if cmd:
                            seen.label, seen.program = process_label(proc, cmd), process_program(proc, cmd)
                            seen.named = has_ros_name(cmd)
                    self.rows.append((round(now, 3), p.pid, seen.label, round(cpu, 1), round(rss, 1),
                                      round(seen.cpu_seconds, 3)))
                except psutil.Error:
                    continue

    # --- thread -------------------------------------------------------------------------------------
    def _loop(self) -> None:
        period = 1.0 / self.rate_hz
        next_t = time.monotonic()
        while not self._stop.is_set():
            self.sample()
            next_t += period
            self._stop.wait(max(0.0, next_t - time.monotonic()))

    def start(self) -> "CpuMonitor":
        self._t0 = time.monotonic()
        self._thread = threading.Thread(target=self._loop, name="cpu-monitor", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
        if self.out_csv is not None:
            write_csv(self.out_csv, self.rows)

    def total_cpu_seconds(self) -> float:
        """CPU seconds of every process seen (last sampled value of each; misses at most one period's worth)."""
        return sum(s.cpu_seconds for s in self.seen.values())

    def alive(self) -> list[psutil.Process]:
        """Processes seen that still run (same pid and start time, so a reused pid is never touched)."""
        out = []
        with self._lock:
            seen = list(self.seen.values())
        for s in seen:
            try:
                p = psutil.Process(s.pid)
                if abs(p.create_time() - s.create_time) < 1e-3 and p.status() != psutil.STATUS_ZOMBIE:
                    out.append(p)
            except psutil.Error:
                continue
        return out


def write_csv(path: str | Path, rows: list[tuple]) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(CSV_HEADER)
        w.writerows(rows)


@dataclass
class CpuSeries:
    """CPU samples grouped by process label: times [s], CPU [% of one core]."""
    t: dict[str, list[float]]
    cpu: dict[str, list[float]]
    cpu_seconds: dict[str, float]

    def mean_percent(self, label: str) -> float:
        v = self.cpu[label]
        return sum(v) / len(v) if v else float("nan")


def read_csv(path: str | Path) -> CpuSeries:
    """Read cpu_usage.csv; several processes with one label (e.g. two python nodes) are summed per sample time."""
    path = Path(path)
    if not path.is_file():
        raise ToolError(f"{path}: no such file")
    rows: list[tuple[float, int, str, float, float]] = []
    with path.open(newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader, None)
        if header is None or tuple(header) != CSV_HEADER:
            raise ToolError(f"{path}:1: expected header {','.join(CSV_HEADER)}, got {header}")
        for number, row in enumerate(reader, start=2):
            if not row:
                continue
            if len(row) != len(CSV_HEADER):
                raise ToolError(f"{path}:{number}: {len(row)} fields, expected {len(CSV_HEADER)}")
            try:
                t, pid, label, cpu, secs = float(row[0]), int(row[1]), row[2], float(row[3]), float(row[5])
            except ValueError:
                raise ToolError(f"{path}:{number}: not a number in {row}") from None
            rows.append((t, pid, label, cpu, secs))
    # one label per process, its most frequent one: a process relabelled mid-run is neither split nor counted twice
    counts: dict[int, Counter] = {}
    for _, pid, label, _, _ in rows:
        counts.setdefault(pid, Counter())[label] += 1
    label_of = {pid: c.most_common(1)[0][0] for pid, c in counts.items()}
    by_label: dict[str, dict[float, float]] = {}
    last_secs: dict[tuple[str, int], float] = {}
    for t, pid, _, cpu, secs in rows:
        series = by_label.setdefault(label_of[pid], {})
        series[t] = series.get(t, 0.0) + cpu
        last_secs[(label_of[pid], pid)] = secs
    t = {k: sorted(v) for k, v in by_label.items()}
    cpu = {k: [by_label[k][x] for x in t[k]] for k in by_label}
    secs: dict[str, float] = {}
    for (label, _), s in last_secs.items():
        secs[label] = secs.get(label, 0.0) + s
    return CpuSeries(t, cpu, secs)
