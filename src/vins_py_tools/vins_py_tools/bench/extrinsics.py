"""`vins-tools bench extrinsics`: online extrinsics (issue 12.3) over several seeds of one rendered sequence.

Per seed, the sequence is rendered with the config's (true) extrinsics and run twice by the offline runner: with
the true extrinsics held (the config as it is) and with `estimate_extrinsic: true` from extrinsics off by the stereo
rig's mounting error (`--rot-deg`, `--trans-mm`: one body-side transform dT for both cameras, T_b_c' = dT T_b_c, so
the stereo calibration T_c0_c1 stays exact, as for a user with a Kalibr stereo calibration and a rough camera-IMU
one). It prints each run's posyaw ATE, the estimated extrinsics' worst error from `--settle` s after the first
estimate on, and the ratio of the mean ATEs.

Why several seeds: one run's ATE is chaotic in its inputs. On rendered V1_02 (seed 4) the true extrinsics held but
moved by 0.01, 0.05, 0.2 and 1 mm gave 0.362, 0.428, 0.485 and 0.380 cm; the single-seed ratio estimated/held
ranged 0.83-1.74x over seeds 2-10. Only a mean over seeds says what estimating costs.
"""
from __future__ import annotations

import argparse
import json
import re
import sys
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from ..errors import ToolError
from ..eval.metrics import evaluate
from .accuracy import (add_run_arguments, asl_root, ensure_sequence, groundtruth_of, machine_line, run_offline,
                       select, suite, write_docs_block)

# Direction of the mounting error's rotation vector (body frame; its angle is an option) and the default
# translation [mm] (|dp| = 2.0 cm).
ROT_AXIS = np.array([1.0, 2.0, -1.0])
TRANS_MM = (12.0, -12.0, 10.7)


def body_T_cam(text: str, cam: int) -> tuple[np.ndarray, tuple[int, int]]:
    """The 4x4 body_T_cam of camera `cam` in the config text and the character span of its list."""
    sec = re.search(rf"(?m)^cam{cam}:\s*$", text)
    if not sec:
        raise ToolError(f"config: no cam{cam} section")
    m = re.compile(r"body_T_cam:\s*\[([^\]]*)\]").search(text, sec.end())
    if not m:
        raise ToolError(f"config: no cam{cam}.body_T_cam")
    return np.array([float(v) for v in m.group(1).split(",")]).reshape(4, 4), m.span(1)


def mounting_error(rot_deg: float, trans_mm) -> np.ndarray:
    """dT: the rig's mounting error, rot_deg about ROT_AXIS and the translation trans_mm (3 values, body side)."""
    dT = np.eye(4)
    dT[:3, :3] = Rotation.from_rotvec(np.deg2rad(rot_deg) * ROT_AXIS / np.linalg.norm(ROT_AXIS)).as_matrix()
    dT[:3, 3] = 1e-3 * np.asarray(trans_mm, dtype=float)
    return dT


def perturbed_config_text(text: str, rot_deg: float, trans_mm=TRANS_MM,
                          estimate: bool = True) -> tuple[str, dict[int, np.ndarray]]:
    """The config text with both body_T_cam moved by the mounting error (and estimate_extrinsic set), and the
    original (true) T_b_c per camera."""
    dT = mounting_error(rot_deg, trans_mm)
    truth = {}
    for cam in (0, 1):
        T, (a, b) = body_T_cam(text, cam)
        truth[cam] = T
        text = text[:a] + ", ".join(f"{v:.12g}" for v in (dT @ T).ravel()) + text[b:]
    text, n = re.subn(r"(?m)^(\s+estimate_extrinsic:)\s*\S+", rf"\g<1> {'true' if estimate else 'false'}", text)
    if n != 1:
        raise ToolError("config: no (single) estimator.estimate_extrinsic key")
    return text, truth


def extrinsic_errors(csv: Path, truth: dict[int, np.ndarray]) -> tuple[np.ndarray, dict[int, np.ndarray]]:
    """Stamps [s] and per camera the (rotation [deg], translation [m]) error of each row of extrinsics.csv."""
    rows = np.loadtxt(csv, delimiter=",", skiprows=1, ndmin=2)
    if rows.shape[1] != 9:
        raise ToolError(f"{csv}: expected stamp_ns,camera,px,py,pz,qx,qy,qz,qw")
    errs = {}
    t = np.empty(0)
    for cam in (0, 1):
        r = rows[rows[:, 1] == cam]
        t = r[:, 0] * 1e-9
        rot = np.rad2deg((Rotation.from_matrix(truth[cam][:3, :3]).inv() * Rotation.from_quat(r[:, 5:9])).magnitude())
        errs[cam] = np.stack([rot, np.linalg.norm(r[:, 2:5] - truth[cam][:3, 3], axis=1)], axis=1)
    return t, errs


@dataclass
class SeedResult:
    seed: int
    held_m: float
    estimated_m: float
    worst_rot_deg: float    # over both cameras, from the settle time on
    worst_trans_m: float
    ok: bool

    @property
    def ratio(self) -> float:
        return self.estimated_m / self.held_m


def _one_seed(seed: int, args, seq, truth, cfg_est: Path, out: Path) -> SeedResult:
    asl = asl_root(ensure_sequence(seq, seed, args.duration, Path(args.cache), quiet=True, bag=False,
                                   preset=args.preset))
    gt = groundtruth_of(asl)
    runner = Path(args.runner)
    held = run_offline(runner, Path(args.config), asl, out / f"seed{seed}" / "held")
    est = run_offline(runner, cfg_est, asl, out / f"seed{seed}" / "estimated")
    if held.exit_code or est.exit_code:
        bad = held if held.exit_code else est
        raise ToolError(f"seed {seed}: vins_offline exit {bad.exit_code}, see {bad.log}")
    ate = [evaluate(gt, r.run_dir / "trajectory.tum", align="posyaw")["ate_trans_rmse_m"] for r in (held, est)]
    t, errs = extrinsic_errors(est.run_dir / "extrinsics.csv", truth)
    settled = t >= t[0] + args.settle
    worst = np.max([errs[c][settled].max(axis=0) for c in (0, 1)], axis=0) if settled.any() else [np.nan, np.nan]
    ok = bool(worst[0] <= args.max_rot_deg and worst[1] <= args.max_trans_m)
    r = SeedResult(seed, ate[0], ate[1], float(worst[0]), float(worst[1]), ok)
    print(f"  seed {seed}: held {100 * r.held_m:.3f} cm, estimated {100 * r.estimated_m:.3f} cm ({r.ratio:.2f}x); "
          f"worst from {args.settle:g} s: {r.worst_rot_deg:.3f} deg / {1000 * r.worst_trans_m:.1f} mm", flush=True)
    return r


def format_table(results: list[SeedResult], markdown: bool = False) -> str:
    held = np.array([r.held_m for r in results])
    est = np.array([r.estimated_m for r in results])
    ratios = np.array([r.ratio for r in results])
    head = ["seed", "held ATE [cm]", "estimated ATE [cm]", "ratio", "worst rot [deg]", "worst trans [mm]"]
    body = [[str(r.seed), f"{100 * r.held_m:.3f}", f"{100 * r.estimated_m:.3f}", f"{r.ratio:.2f}",
             f"{r.worst_rot_deg:.3f}", f"{1000 * r.worst_trans_m:.1f}"] for r in results]
    body.append(["mean", f"{100 * held.mean():.3f}", f"{100 * est.mean():.3f}", f"{est.mean() / held.mean():.3f}",
                 f"{max(r.worst_rot_deg for r in results):.3f}", f"{1000 * max(r.worst_trans_m for r in results):.1f}"])
    sep = " | " if markdown else "  "
    lines = [sep.join(head), sep.join(["---"] * len(head))] if markdown else [sep.join(f"{h:>18s}" for h in head)]
    lines += [sep.join(row) if markdown else sep.join(f"{c:>18s}" for c in row) for row in body]
    if markdown:
        lines = [f"| {ln} |" for ln in lines]
    lines.append("")
    lines.append(f"ratio of the mean ATEs {est.mean() / held.mean():.3f}x (the issue's bound 1.2x); per-seed ratios "
                 f"median {np.median(ratios):.2f}x, range {ratios.min():.2f}-{ratios.max():.2f}x; worst (last row): "
                 f"the largest extrinsic error over the seeds from the settle time on")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    if args.seeds < 2:
        raise ToolError(f"--seeds must be >= 2 (a single run's ratio is chaotic), got {args.seeds}")
    if not Path(args.runner).is_file():
        raise ToolError(f"the offline runner {args.runner} is not built yet (scripts/setup.sh builds it)")
    config = Path(args.config)
    if not config.is_file():
        raise ToolError(f"{config}: no such config file")
    seq = select(suite(), [args.sequence])[0]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cfg_text, truth = perturbed_config_text(config.read_text(), args.rot_deg, args.trans_mm)
    cfg_est = out / "config_estimated.yaml"
    cfg_est.write_text(cfg_text)
    seeds = [args.seed + i for i in range(args.seeds)]
    print(f"bench extrinsics: {seq.name}, {args.duration:g} s, preset {args.preset}, seeds {seeds[0]}-{seeds[-1]}; "
          f"estimated from the rig {args.rot_deg:g} deg / {np.linalg.norm(args.trans_mm):.1f} mm off ({cfg_est})", flush=True)
    # Renders first, one at a time (the renderer is multi-threaded), then the runs two seeds at a time.
    for s in seeds:
        ensure_sequence(seq, s, args.duration, Path(args.cache), quiet=True, bag=False, preset=args.preset)
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        results = list(pool.map(lambda s: _one_seed(s, args, seq, truth, cfg_est, out), seeds))
    print()
    print(format_table(results))
    (out / "results.json").write_text(json.dumps([dict(r.__dict__, ratio=r.ratio) for r in results], indent=2) + "\n")
    if args.write_docs:
        cmd = "vins-tools bench extrinsics " + " ".join(sys.argv[3:]) if len(sys.argv) > 3 else \
            "vins-tools bench extrinsics"
        what = f"{seq.name}, {args.duration:g} s, preset {args.preset}, seeds {seeds[0]}-{seeds[-1]}; {machine_line()}"
        write_docs_block("extrinsics", f"Command: `{cmd}` ({what}).\n\n" + format_table(results, markdown=True),
                         Path(args.docs))
        print(f"wrote the table into {args.docs} (block extrinsics)")
    return 0 if all(r.ok for r in results) else 1


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--sequence", default="V1_02_medium", help="suite sequence (vins-tools bench accuracy --list)")
    p.add_argument("--duration", type=float, default=40.0, help="seconds of it [40]")
    p.add_argument("--preset", choices=("ideal", "realistic"), default="ideal", help="simulator preset [ideal]")
    p.add_argument("--seed", type=int, default=2, help="first seed [2]")
    p.add_argument("--seeds", type=int, default=9, help="number of seeds [9]")
    p.add_argument("--rot-deg", type=float, default=1.0, help="mounting error of the rig, rotation [1 deg]")
    p.add_argument("--trans-mm", type=float, nargs=3, default=list(TRANS_MM), metavar=("X", "Y", "Z"),
                   help="mounting error of the rig, translation in the body frame [12 -12 10.7 mm: 2.0 cm]")
    p.add_argument("--settle", type=float, default=20.0, help="seconds after the first estimate to judge from [20]")
    p.add_argument("--max-rot-deg", type=float, default=0.2, help="allowed error after --settle [0.2 deg]")
    p.add_argument("--max-trans-m", type=float, default=0.005, help="allowed error after --settle [0.005 m]")
    p.add_argument("--jobs", type=int, default=2, help="seeds run at once [2]")
    add_run_arguments(p, "bench_extrinsics")
