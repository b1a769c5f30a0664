"""`vins-tools bench accuracy`: the offline runner over a suite of simulated sequences, ATE/RPE per sequence.

Suite: the simulator's built-ins, every EuRoC trajectory in $VINS_SHARED_DATA/euroc_groundtruth at full length with
synthetic IMU (one ground-truth file per sequence: the original ASL `.txt`; for V1_01 `V1_01_easy_original.txt`,
like the other five), and V1_01 with its real recorded IMU (euroc_micro/mav0/imu0, on the time base of the 20 Hz
vicon2gt `V1_01_easy.csv`, which starts at the first image). Simulated sequences are cached in results/sim_cache,
keyed by the options and kept within --cache-limit-gb (least recently used renders go first). Rendered with the
simulator's `realistic` preset and three seeds per sequence by default (mean, standard deviation and range per
sequence and for the suite mean: accuracy_seeds.py); `--preset ideal` renders the old exact-sensor sequences with
one seed and prints the old per-run table. `--write-docs` puts the rows into docs/benchmarks.md between
`<!-- accuracy:begin -->` and `<!-- accuracy:end -->` (ideal) or `<!-- accuracy-realistic:begin/end -->`.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import platform
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import run_io
from ..errors import ToolError
from ..paths import REPO_ROOT, default_config, offline_runner, shared_data_dir

BUILTINS = ("hover_then_fly", "pure_rotation", "fast")
QUICK_SECONDS = 30.0
SIM_CACHE = REPO_ROOT / "results" / "sim_cache"
DOCS = REPO_ROOT / "docs" / "benchmarks.md"
REAL_IMU_NAME = "V1_01_easy_real_imu"


@dataclass
class Sequence:
    name: str
    source: str                  # built-in name or ground-truth file
    kind: str                    # builtin | euroc | real_imu
    real_imu: Path | None = None

    @property
    def is_euroc(self) -> bool:
        return self.kind in ("euroc", "real_imu")


def suite(data: Path | None = None) -> list[Sequence]:
    data = data or shared_data_dir()
    seqs = [Sequence(b, b, "builtin") for b in BUILTINS]
    gt_dir = data / "euroc_groundtruth"
    if gt_dir.is_dir():
        by_seq: dict[str, Path] = {}
        for p in sorted(gt_dir.glob("*.txt")):
            name = p.stem.removesuffix("_original")
            # the original ASL ground truth where two files exist (V1_01: vicon2gt .txt and _original.txt)
            if name not in by_seq or p.stem.endswith("_original"):
                by_seq[name] = p
        seqs += [Sequence(n, str(p), "euroc") for n, p in sorted(by_seq.items())]
        v101 = gt_dir / "V1_01_easy.csv"
        imu = data / "euroc_micro" / "mav0" / "imu0"
        if v101.is_file() and (imu / "data.csv").is_file():
            seqs.append(Sequence(REAL_IMU_NAME, str(v101), "real_imu", imu))
    return seqs


# --- simulation (cached) ----------------------------------------------------------------------------------------
def simulate_command(seq: Sequence, out: Path, seed: int, duration: float | None, bag: bool = True,
                     preset: str = "ideal") -> list[str]:
    cmd = [sys.executable, "-m", "vins_py_tools.cli", "simulate", "--preset", preset]
    cmd += ["--builtin", seq.source] if seq.kind == "builtin" else ["--trajectory", seq.source]
    cmd += ["--seed", str(seed), "--out", str(out)]
    if duration:
        cmd += ["--duration", f"{duration:g}"]
    if seq.real_imu is not None:
        cmd += ["--imu", "real", "--real-imu", str(seq.real_imu / "data.csv")]
    if not bag:
        cmd.append("--no-bag")   # the offline runner reads the ASL folder; a bag doubles disk and time
    return cmd


def simulator_version() -> str:
    """Hash of the simulator's source: a changed renderer or IMU model never reuses an old cached sequence."""
    h = hashlib.sha1()
    for p in sorted((Path(__file__).resolve().parents[1] / "sim").glob("*.py")):
        if not p.name.startswith("_scratch"):
            h.update(p.name.encode() + p.read_bytes())
    return h.hexdigest()[:12]


def cache_ident(seq: Sequence, seed: int, duration: float | None, preset: str = "ideal") -> dict:
    src = Path(seq.source)
    return {"source": seq.source, "kind": seq.kind, "seed": seed, "duration": duration, "preset": preset,
            "real_imu": str(seq.real_imu) if seq.real_imu else None,
            "source_size": src.stat().st_size if src.is_file() else None}


def cache_key(seq: Sequence, seed: int, duration: float | None, preset: str = "ideal") -> str:
    ident = dict(cache_ident(seq, seed, duration, preset), simulator=simulator_version())
    return f"{seq.name}_" + hashlib.sha1(json.dumps(ident, sort_keys=True).encode()).hexdigest()[:10]


def trim_cache(cache: Path, limit_bytes: float, keep: Path) -> list[Path]:
    """Delete the least recently used complete renders (marker mtime) until the cache fits limit_bytes; `keep`
    (the render in use) stays. Returns what was removed."""
    def size(d: Path) -> int:
        return sum(f.stat().st_size for f in d.rglob("*") if f.is_file())

    entries = sorted((m.stat().st_mtime, m.parent) for m in cache.glob("*/.complete"))
    sizes = {d: size(d) for _, d in entries}
    total = sum(sizes.values())
    removed = []
    for _, d in entries:
        if total <= limit_bytes:
            break
        if d == keep:
            continue
        shutil.rmtree(d, ignore_errors=True)
        total -= sizes[d]
        removed.append(d)
    return removed


def _drop_stale(cache: Path, seq: Sequence, ident: dict, keep: Path) -> None:
    """Remove cached renders of the same options made by an older simulator (they are never read again)."""
    for marker in cache.glob(f"{seq.name}_*/.complete"):
        if marker.parent == keep:
            continue
        try:
            old = json.loads(marker.read_text())
        except (json.JSONDecodeError, OSError):
            continue
        if old.get("ident") == ident:
            shutil.rmtree(marker.parent, ignore_errors=True)


def ensure_sequence(seq: Sequence, seed: int, duration: float | None, cache: Path = SIM_CACHE,
                    quiet: bool = False, bag: bool = True, preset: str = "ideal") -> Path:
    """Simulated ASL folder of `seq` (rendered once per options, then reused). quiet: capture the simulator's
    output (shown only on failure) instead of letting its progress through. bag: also a ROS bag (for ROS runs)."""
    out = cache / cache_key(seq, seed, duration, preset)
    marker = out / ".complete"
    if marker.is_file() and (not bag or any(out.glob("*.bag"))):
        os.utime(marker)   # most recently used: trim_cache removes it last
        return out
    if out.exists():
        shutil.rmtree(out)  # interrupted earlier attempt, or rendered without the bag now needed
    cache.mkdir(parents=True, exist_ok=True)
    cmd = simulate_command(seq, out, seed, duration, bag, preset) + (["--quiet"] if quiet else [])
    print(f"  simulating {seq.name}: vins-tools {' '.join(cmd[3:])}", flush=True)
    r = subprocess.run(cmd, capture_output=quiet, text=True)
    if r.returncode != 0:
        tail = ((r.stderr or "") + (r.stdout or "")).strip().splitlines()[-3:] if quiet else ["see above"]
        raise ToolError(f"simulating {seq.name} failed (exit {r.returncode}): " + " | ".join(tail))
    ident = cache_ident(seq, seed, duration, preset)
    marker.write_text(json.dumps({"ident": ident, "command": cmd[3:]}) + "\n")
    _drop_stale(cache, seq, ident, out)
    return out


def asl_root(folder: Path) -> Path:
    for base in [folder] + sorted(p.parent for p in folder.rglob("mav0")):
        if (base / "mav0" / "cam0" / "data.csv").is_file():
            return base
    raise ToolError(f"{folder}: the simulator output has no mav0/cam0/data.csv")


def groundtruth_of(asl: Path) -> Path:
    p = asl / "mav0" / "state_groundtruth_estimate0" / "data.csv"
    if not p.is_file():
        raise ToolError(f"{p}: no such file (simulator output without ground truth)")
    return p


# --- one offline run ---------------------------------------------------------------------------------------------
@dataclass
class RunResult:
    exit_code: int
    wall_s: float
    cpu_s: float
    run_dir: Path
    log: Path


def run_offline(runner: Path, config: Path, asl: Path, run_dir: Path, extra: list[str] | None = None,
                source_flag: str = "--asl") -> RunResult:
    """Run vins_offline on an ASL folder (or, with source_flag="--features", a features folder); CPU seconds from
    the child's rusage (all its threads)."""
    if not runner.is_file():
        raise ToolError(f"the offline runner {runner} is not built yet (scripts/setup.sh builds it)")
    if run_dir.exists():
        shutil.rmtree(run_dir)
    run_dir.mkdir(parents=True)
    cmd = [str(runner), "--config", str(config), source_flag, str(asl), "--output", str(run_dir)] + (extra or [])
    log = run_dir / "runner.log"
    t0 = time.monotonic()
    with open(log, "wb") as fh:
        proc = subprocess.Popen(cmd, stdout=fh, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
        try:
            _, status, rusage = os.wait4(proc.pid, 0)
        except BaseException:
            proc.kill()
            proc.wait()
            raise
    proc.returncode = os.waitstatus_to_exitcode(status)
    return RunResult(proc.returncode, time.monotonic() - t0, rusage.ru_utime + rusage.ru_stime, run_dir, log)


# --- evaluation --------------------------------------------------------------------------------------------------
@dataclass
class Row:
    name: str
    kind: str
    data_s: float = math.nan
    ate_posyaw_m: float = math.nan
    ate_se3_m: float = math.nan
    rpe_trans_perc: float = math.nan
    rpe_rot_deg_per_m: float = math.nan
    init_s: float = math.nan
    resets: int | None = None
    rt_factor: float = math.nan      # seconds of data per wall second
    status: str = "ok"
    extra: dict = field(default_factory=dict)


def evaluate_run(row: Row, gt: Path, res: RunResult) -> Row:
    from ..eval.metrics import evaluate
    from ..report import rpe_means
    from ..init_report import load as load_init

    run_dir = res.run_dir
    if res.exit_code < 0:
        row.status = f"runner killed by {signal.Signals(-res.exit_code).name}"
    elif res.exit_code != 0:
        row.status = f"runner exit {res.exit_code}"
    traj = run_dir / run_io.TRAJECTORY
    if not traj.is_file() or traj.stat().st_size == 0:
        row.status = "no trajectory" if row.status == "ok" else row.status
        return row
    try:
        ev = evaluate(gt, traj, align="posyaw")
        row.ate_posyaw_m = ev["ate_trans_rmse_m"]
        row.rpe_trans_perc, row.rpe_rot_deg_per_m = rpe_means(ev)
    except ToolError as exc:
        row.status = f"eval error: {exc}"[:80]
    else:
        try:
            row.ate_se3_m = evaluate(gt, traj, align="se3")["ate_trans_rmse_m"]
        except ToolError:
            pass  # Umeyama needs motion (a static run has none); posyaw is the figure that counts for VIO
    if (run_dir / run_io.INIT_LOG).is_file():
        t = load_init(run_dir / run_io.INIT_LOG).time_to_init()
        row.init_s = t if t is not None else math.nan
        if t is None and row.status == "ok":
            row.status = "not initialized"
    if (run_dir / run_io.SUMMARY).is_file():
        s = run_io.read_summary(run_dir / run_io.SUMMARY)
        r = run_io.summary_value(s, "resets", "num_resets")
        row.resets = int(r) if r is not None else None
        if math.isnan(row.init_s):
            v = run_io.summary_value(s, "init_time_s", "init_time")
            row.init_s = float(v) if v is not None else math.nan
    if (run_dir / run_io.TIMING_FRONTEND).is_file():
        from ..timing import observed_seconds
        _, table = run_io.read_timing(run_dir / run_io.TIMING_FRONTEND)
        row.data_s = observed_seconds(table["stamp_ns"])
        row.rt_factor = row.data_s / res.wall_s if res.wall_s > 0 else math.nan
    return row


# --- table -------------------------------------------------------------------------------------------------------
COLUMNS = [("sequence", "name", "{}"), ("data [s]", "data_s", "{:.0f}"), ("ATE posyaw [m]", "ate_posyaw_m", "{:.3f}"),
           ("ATE se3 [m]", "ate_se3_m", "{:.3f}"), ("RPE [%]", "rpe_trans_perc", "{:.2f}"),
           ("RPE [deg/m]", "rpe_rot_deg_per_m", "{:.3f}"), ("init [s]", "init_s", "{:.2f}"),
           ("resets", "resets", "{}"), ("x real time", "rt_factor", "{:.1f}"), ("status", "status", "{}")]


def _cell(row: Row, attr: str, fmt: str) -> str:
    v = getattr(row, attr)
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return fmt.format(v)


def mean_row(name: str, rows: list[Row]) -> Row | None:
    ok = [r for r in rows if math.isfinite(r.ate_posyaw_m)]
    if not rows:
        return None
    m = Row(name, "mean")
    for attr in ("data_s", "ate_posyaw_m", "ate_se3_m", "rpe_trans_perc", "rpe_rot_deg_per_m", "init_s", "rt_factor"):
        vals = [getattr(r, attr) for r in ok if math.isfinite(getattr(r, attr))]
        setattr(m, attr, float(np.mean(vals)) if vals else math.nan)
    m.resets = sum(r.resets or 0 for r in rows)
    failed = len(rows) - len([r for r in rows if r.status == "ok"])
    m.status = f"{len(rows) - failed}/{len(rows)} ok"
    return m


def table_rows(rows: list[Row]) -> list[Row]:
    out = list(rows)
    euroc = [r for r in rows if r.kind in ("euroc", "real_imu")]
    for name, sel in (("mean EuRoC trajectories", euroc), ("mean all", rows)):
        m = mean_row(name, sel)
        if m is not None and sel:
            out.append(m)
    return out


def format_table(rows: list[Row], markdown: bool = False) -> str:
    head = [c[0] for c in COLUMNS]
    body = [[_cell(r, a, f) for _, a, f in COLUMNS] for r in table_rows(rows)]
    return render_table(head, body, markdown)


def render_table(head: list[str], body: list[list[str]], markdown: bool) -> str:
    """Markdown (first and last column left-aligned) or aligned plain text."""
    if markdown:
        lines = ["| " + " | ".join(head) + " |", "|---|" + "---:|" * (len(head) - 2) + "---|"]
        return "\n".join(lines + ["| " + " | ".join(b) + " |" for b in body])
    widths = [max(len(x[i]) for x in body + [head]) for i in range(len(head))]
    fmt = lambda r: "  ".join(c.ljust(widths[i]) if i in (0, len(r) - 1) else c.rjust(widths[i])
                              for i, c in enumerate(r))
    return "\n".join([fmt(head), "-" * (sum(widths) + 2 * len(widths))] + [fmt(b) for b in body])


def write_docs_block(marker: str, text: str, path: Path = DOCS) -> None:
    """Replace the text between <!-- marker:begin --> and <!-- marker:end --> (appended if absent)."""
    begin, end = f"<!-- {marker}:begin -->", f"<!-- {marker}:end -->"
    doc = path.read_text() if path.is_file() else "# Benchmarks\n"
    block = f"{begin}\n{text.rstrip()}\n{end}"
    if begin in doc and end in doc:
        if doc.index(begin) > doc.index(end):
            raise ToolError(f"{path}: {end} comes before {begin}")
        doc = doc[: doc.index(begin)] + block + doc[doc.index(end) + len(end):]
    elif begin in doc or end in doc:
        raise ToolError(f"{path}: only one of the markers {begin} / {end} is present")
    else:
        doc = doc.rstrip() + "\n\n" + block + "\n"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(doc)


def machine_line() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, {time.strftime('%Y-%m-%d', time.gmtime())}"


# --- command -----------------------------------------------------------------------------------------------------
def select(seqs: list[Sequence], names: list[str] | None) -> list[Sequence]:
    if not names:
        return seqs
    known = {s.name: s for s in seqs}
    unknown = [n for n in names if n not in known]
    if unknown:
        raise ToolError(f"unknown sequence(s) {', '.join(unknown)}; known: {', '.join(known)}")
    return [known[n] for n in names]


def _run_one(seq: Sequence, seed: int, duration: float | None, args, runner: Path, config: Path, out: Path) -> Row:
    row = Row(seq.name, seq.kind)
    try:
        cache = Path(args.cache)
        asl = asl_root(ensure_sequence(seq, seed, duration, cache, quiet=True, bag=False, preset=args.preset))
        for d in trim_cache(cache, args.cache_limit_gb * 1e9, keep=asl if asl.parent == cache else asl.parent):
            print(f"  cache over {args.cache_limit_gb:g} GB: removed {d.name}", flush=True)
        res = run_offline(runner, config, asl, out)
        evaluate_run(row, groundtruth_of(asl), res)
    except ToolError as exc:
        row.status = f"error: {exc}"[:100]
    print(f"  {seq.name} seed {seed}: ATE posyaw {_cell(row, 'ate_posyaw_m', '{:.3f}')} m, se3 "
          f"{_cell(row, 'ate_se3_m', '{:.3f}')} m, init {_cell(row, 'init_s', '{:.2f}')} s, {row.status}", flush=True)
    return row


def run(args: argparse.Namespace) -> int:
    from . import accuracy_seeds

    seqs = select(suite(), args.sequences)
    if args.list:
        for s in seqs:
            print(f"{s.name:24s} {s.kind:9s} {s.source}")
        return 0
    duration = args.duration if args.duration else (QUICK_SECONDS if args.quick else None)
    n_seeds = args.seeds if args.seeds is not None else (3 if args.preset == "realistic" else 1)
    if n_seeds < 1:
        raise ToolError(f"--seeds must be >= 1, got {n_seeds}")
    seeds = [args.seed + i for i in range(n_seeds)]
    runner, config = Path(args.runner), Path(args.config)
    if not runner.is_file():
        raise ToolError(f"the offline runner {runner} is not built yet (scripts/setup.sh builds it)")
    if not config.is_file():
        raise ToolError(f"{config}: no such config file")
    out = Path(args.out)
    print(f"bench accuracy: {len(seqs)} sequences, " + (f"{duration:g} s each" if duration else "full length")
          + f", preset {args.preset}, seed{'s' if n_seeds > 1 else ''} {', '.join(map(str, seeds))}, runner {runner}",
          flush=True)
    runs: list[tuple[int, Row]] = []
    for seq in seqs:
        for seed in seeds:
            run_dir = out / seq.name / f"seed{seed}" if n_seeds > 1 else out / seq.name
            runs.append((seed, _run_one(seq, seed, duration, args, runner, config, run_dir)))
    rows = [r for _, r in runs]
    multi = n_seeds > 1
    print()
    print(accuracy_seeds.format_table(runs) if multi else format_table(rows))
    (out / "results.json").parent.mkdir(parents=True, exist_ok=True)
    (out / "results.json").write_text(json.dumps([dict(r.__dict__, seed=k) for k, r in runs], indent=2,
                                                 default=str) + "\n")
    if args.write_docs:
        _write_docs(args, runs, duration, seeds)
    return 0 if all(r.status == "ok" for r in rows) else 1


def _write_docs(args, runs: list[tuple[int, Row]], duration: float | None, seeds: list[int]) -> None:
    from . import accuracy_seeds

    cmd = "vins-tools bench accuracy " + " ".join(sys.argv[3:]) if len(sys.argv) > 3 else "vins-tools bench accuracy"
    what = (f"{'%g s per sequence' % duration if duration else 'full length'}, preset {args.preset}, "
            f"seed{'s' if len(seeds) > 1 else ''} {', '.join(map(str, seeds))}; {machine_line()}")
    if len(seeds) > 1:
        text = f"Command: `{cmd}` ({what}).\n\n" + accuracy_seeds.format_table(runs, markdown=True)
    else:
        text = f"Command: `{cmd}` ({what}).\n\n" + format_table([r for _, r in runs], markdown=True)
    marker = "accuracy" if args.preset == "ideal" else f"accuracy-{args.preset}"
    write_docs_block(marker, text, Path(args.docs))
    print(f"wrote the rows into {args.docs} (block {marker})")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--sequences", nargs="+", metavar="NAME", help="subset of the suite (see --list)")
    p.add_argument("--list", action="store_true", help="list the suite and exit")
    p.add_argument("--quick", action="store_true", help=f"first {QUICK_SECONDS:g} s of each sequence")
    p.add_argument("--duration", type=float, help="seconds of each sequence (default: full length)")
    p.add_argument("--preset", choices=("realistic", "ideal"), default="realistic",
                   help="simulator preset (vins-tools simulate --preset) [realistic]")
    p.add_argument("--seed", type=int, default=1, help="first seed [1]")
    p.add_argument("--seeds", type=int, help="seeds per sequence: --seed, --seed + 1, ... [3 realistic, 1 ideal]")
    p.add_argument("--cache-limit-gb", type=float, default=10.0,
                   help="least recently used renders are removed beyond this [10 GB]")
    add_run_arguments(p, "bench_accuracy")


def add_run_arguments(p: argparse.ArgumentParser, out_name: str) -> None:
    """The options of a bench that renders sequences and runs vins_offline on them (accuracy, extrinsics)."""
    p.add_argument("--config", default=str(default_config()))
    p.add_argument("--runner", default=str(offline_runner()), help="vins_offline executable")
    p.add_argument("--out", default=str(REPO_ROOT / "results" / out_name))
    p.add_argument("--cache", default=str(SIM_CACHE), help="simulated sequences, reused when the options match")
    p.add_argument("--write-docs", action="store_true", help="write the table into docs/benchmarks.md")
    p.add_argument("--docs", default=str(DOCS), help=argparse.SUPPRESS)
