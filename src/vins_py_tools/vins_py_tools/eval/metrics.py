"""Trajectory evaluation: evo association, alignment, ATE (evo APE) and rpg-style relative errors."""
from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np
from evo.core import metrics as evo_metrics
from evo.core import sync
from evo.core.trajectory import PoseTrajectory3D
from scipy.spatial.transform import Rotation

from ..errors import ToolError
from .align import Alignment, AlignResult, align as align_trajectory
from .relative import distances_along, relative_errors, truncate
from .trajectory import load_trajectory

DEFAULT_MAX_DIFF_S = 0.02           # rpg_trajectory_evaluation's association tolerance
DEFAULT_RPE_FRACTIONS = (0.1, 0.2, 0.3, 0.4, 0.5)


class NoOverlapError(ToolError):
    """The estimate shares no time span with its ground truth (`compare` reports such a run and goes on)."""


def _to_evo(stamps: np.ndarray, p: np.ndarray, q_xyzw: np.ndarray) -> PoseTrajectory3D:
    return PoseTrajectory3D(positions_xyz=p, orientations_quat_wxyz=q_xyzw[:, [3, 0, 1, 2]], timestamps=stamps)


def associate(gt_path: Path, gt: tuple, est_path: Path, est: tuple, max_diff: float,
              offset_s: float) -> tuple[PoseTrajectory3D, PoseTrajectory3D]:
    t_gt, t_est = gt[0], est[0] + offset_s
    if t_est[0] > t_gt[-1] + max_diff or t_est[-1] < t_gt[0] - max_diff:
        raise NoOverlapError(f"no time overlap: {est_path} covers {t_est[0]:.3f} .. {t_est[-1]:.3f} s, "
                        f"{gt_path} covers {t_gt[0]:.3f} .. {t_gt[-1]:.3f} s")
    try:
        traj_gt, traj_est = sync.associate_trajectories(_to_evo(*gt), _to_evo(*est), max_diff=max_diff,
                                                        offset_2=offset_s, first_name=str(gt_path),
                                                        snd_name=str(est_path))
    except sync.SyncException as exc:
        raise NoOverlapError(f"{est_path}: no time overlap within {max_diff} s: {exc}") from None
    return traj_gt, traj_est


def _ape_stats(traj_gt: PoseTrajectory3D, traj_est: PoseTrajectory3D, relation) -> tuple[dict, np.ndarray]:
    ape = evo_metrics.APE(relation)
    ape.process_data((traj_gt, traj_est))
    return ape.get_all_statistics(), np.asarray(ape.error)


def evaluate(gt_path: str | Path, est_path: str | Path, align: str = "posyaw",
             max_diff: float = DEFAULT_MAX_DIFF_S, offset_s: float = 0.0,
             rpe_fractions: Sequence[float] = DEFAULT_RPE_FRACTIONS,
             rpe_lengths_m: Sequence[float] = (), keep_arrays: bool = False) -> dict:
    """ATE and RPE of `est_path` against `gt_path`. Keys: ate_trans_rmse_m, ate_trans_mean_m, ... (see below).

    With keep_arrays the result also holds '_arrays' (aligned positions, per-pose errors) for plotting.
    """
    kind = Alignment(align)
    gt_path, est_path = Path(gt_path), Path(est_path)
    gt = load_trajectory(gt_path)
    est = load_trajectory(est_path)
    traj_gt, traj_est = associate(gt_path, gt, est_path, est, max_diff, offset_s)
    p_gt, p_est = traj_gt.positions_xyz, traj_est.positions_xyz
    R_gt = Rotation.from_quat(traj_gt.orientations_quat_wxyz[:, [1, 2, 3, 0]]).as_matrix()
    R_est = Rotation.from_quat(traj_est.orientations_quat_wxyz[:, [1, 2, 3, 0]]).as_matrix()

    al: AlignResult = _align_checked(kind, p_est, p_gt, est_path)
    # aligned in numpy: evo's per-pose transform() and rotation APE are slow on 10^4 poses
    p_al, R_al = al.apply(p_est, R_est)
    traj_aligned = PoseTrajectory3D(positions_xyz=p_al, timestamps=traj_est.timestamps,
                                    orientations_quat_wxyz=Rotation.from_matrix(R_al).as_quat()[:, [3, 0, 1, 2]])
    trans, trans_err = _ape_stats(traj_gt, traj_aligned, evo_metrics.PoseRelation.translation_part)
    rot_err = attitude_errors_deg(R_gt, R_al)
    rot = rotation_error_stats(rot_err)

    # rpg takes the sub-trajectory lengths from the whole ground-truth file, truncated to cm
    gt_length = float(distances_along(gt[1])[-1])
    lengths = [truncate(f * gt_length, 2) for f in rpe_fractions] + [float(x) for x in rpe_lengths_m]
    rpe = []
    for length in lengths:
        if length <= 0:
            continue
        rpe.append(relative_errors(p_est, R_est, p_gt, R_gt, length, al.scale))

    result = {
        "gt_file": str(gt_path), "est_file": str(est_path), "align": kind.value,
        "max_diff_s": max_diff, "offset_s": offset_s,
        "num_gt": int(len(gt[0])), "num_est": int(len(est[0])), "num_matched": int(len(p_gt)),
        "gt_length_m": gt_length, "matched_gt_length_m": float(distances_along(p_gt)[-1]),
        "alignment": {"scale": al.scale, "yaw_deg": al.yaw_deg, "R": al.R.tolist(), "t": al.t.tolist()},
        "ate_trans_rmse_m": float(trans["rmse"]), "ate_trans_mean_m": float(trans["mean"]),
        "ate_trans_median_m": float(trans["median"]), "ate_trans_max_m": float(trans["max"]),
        "ate_trans_std_m": float(trans["std"]),
        "ate_rot_rmse_deg": float(rot["rmse"]), "ate_rot_mean_deg": float(rot["mean"]),
        "ate_rot_max_deg": float(rot["max"]), "ate_rot_median_deg": rot["median"],
        "ate_rot_final_deg": rot["final"],
        "rpe": [{k: v for k, v in r.items() if not k.startswith("_")} for r in rpe],
    }
    if keep_arrays:
        result["_arrays"] = {"t": traj_gt.timestamps, "p_gt": p_gt, "p_est_aligned": traj_aligned.positions_xyz,
                             "trans_err": trans_err, "rot_err": rot_err,
                             "rpe_trans": [(r["length_m"], r.get("_trans_values", np.empty(0))) for r in rpe]}
    return result


def attitude_errors_deg(R_gt: np.ndarray, R_est_aligned: np.ndarray) -> np.ndarray:
    """Per-pose attitude error [deg]: the angle of R_gt^T * R_est_aligned (same angle as rpg's R_est R_gt^T).

    Both (N, 3, 3). atan2 of the skew part over the trace part, so that small angles keep their precision
    (arccos of the trace alone flattens below ~1e-6 deg).
    """
    R_gt, R_est_aligned = np.asarray(R_gt, float), np.asarray(R_est_aligned, float)
    if R_gt.ndim != 3 or R_gt.shape[1:] != (3, 3) or R_gt.shape != R_est_aligned.shape:
        raise ToolError(f"attitude error needs two (N, 3, 3) rotation stacks of one length, got "
                        f"{R_gt.shape} and {R_est_aligned.shape}")
    if not (np.isfinite(R_gt).all() and np.isfinite(R_est_aligned).all()):
        raise ToolError("attitude error: NaN or infinite value in a rotation matrix")
    E = np.einsum("nji,njk->nik", R_gt, R_est_aligned)
    sin = 0.5 * np.linalg.norm(np.stack([E[:, 2, 1] - E[:, 1, 2], E[:, 0, 2] - E[:, 2, 0],
                                         E[:, 1, 0] - E[:, 0, 1]], axis=1), axis=1)
    cos = 0.5 * (np.trace(E, axis1=1, axis2=2) - 1.0)
    return np.degrees(np.arctan2(sin, cos))


def rotation_error_stats(err_deg: np.ndarray) -> dict:
    """rmse, mean, median, max and final (last pose) of per-pose attitude errors [deg]."""
    err_deg = np.asarray(err_deg, float)
    if err_deg.ndim != 1 or err_deg.size == 0:
        raise ToolError(f"rotation error statistics need a non-empty 1-D series, got shape {err_deg.shape}")
    return {"rmse": float(np.sqrt(np.mean(err_deg ** 2))), "mean": float(np.mean(err_deg)),
            "median": float(np.median(err_deg)), "max": float(np.max(err_deg)), "final": float(err_deg[-1])}


def aligned_attitude_errors(p_gt: np.ndarray, R_gt: np.ndarray, p_est: np.ndarray, R_est: np.ndarray,
                            align: Alignment | str = Alignment.SE3) -> tuple[AlignResult, np.ndarray]:
    """Align associated poses (positions (N,3), rotations (N,3,3)) and return the per-pose attitude error [deg].

    The alignment is eval.align's (position-only Umeyama for se3/sim3); the rotation of the alignment is applied
    to the estimate's attitudes before comparing them with the ground truth's.
    """
    p_gt, p_est = np.asarray(p_gt, float), np.asarray(p_est, float)
    if p_gt.shape != p_est.shape or p_gt.ndim != 2 or p_gt.shape[1:] != (3,):
        raise ToolError(f"positions must be two (N, 3) arrays of one length, got {p_gt.shape} and {p_est.shape}")
    if len(R_gt) != len(p_gt) or len(R_est) != len(p_est):
        raise ToolError(f"{len(p_gt)} positions but {len(R_gt)} / {len(R_est)} rotations")
    if not (np.isfinite(p_gt).all() and np.isfinite(p_est).all()):
        raise ToolError("aligned attitude errors: NaN or infinite position")
    al = align_trajectory(align, p_est, p_gt)
    _, R_al = al.apply(p_est, np.asarray(R_est, float))
    return al, attitude_errors_deg(R_gt, R_al)


def write_attitude_series(path: str | Path, stamps_s: np.ndarray, err_deg: np.ndarray,
                          trans_err_m: np.ndarray | None = None) -> Path:
    """CSV of the error over time: `t_s,t_rel_s,attitude_error_deg[,position_error_m]`, one row per pose."""
    path = Path(path)
    stamps_s, err_deg = np.asarray(stamps_s, float), np.asarray(err_deg, float)
    if stamps_s.shape != err_deg.shape or (trans_err_m is not None and np.shape(trans_err_m) != err_deg.shape):
        raise ToolError(f"{path}: series of different lengths ({stamps_s.shape}, {err_deg.shape})")
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w") as out:
        out.write("t_s,t_rel_s,attitude_error_deg" + (",position_error_m" if trans_err_m is not None else "") + "\n")
        for k, (t, e) in enumerate(zip(stamps_s, err_deg)):
            extra = f",{trans_err_m[k]:.9f}" if trans_err_m is not None else ""
            out.write(f"{t:.6f},{t - stamps_s[0]:.6f},{e:.9f}{extra}\n")  # float seconds: us
    return path


def _align_checked(kind: Alignment, p_est: np.ndarray, p_gt: np.ndarray, est_path: Path) -> AlignResult:
    try:
        return align_trajectory(kind, p_est, p_gt)
    except ToolError as exc:
        raise ToolError(f"{est_path}: {exc}") from None
