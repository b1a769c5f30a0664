"""Relative (odometry) error over sub-trajectories of given lengths, as rpg_trajectory_evaluation computes it.

For every associated frame i the end frame j is the one whose distance travelled along the ground truth is closest
to d_i + L (and within 0.2 L). The error of the pair is E = inv(T_gt_i^-1 T_gt_j) (T_est_i^-1 T_est_j), expressed in
the world orientation of est frame j; the estimate is used unaligned (relative motion does not see the gauge), only
its translation is multiplied by the alignment scale (sim3).
"""
from __future__ import annotations

import math

import numpy as np

MAX_DIST_DIFF_FRACTION = 0.2  # rpg default: accept an end frame within 20 % of L


def distances_along(positions: np.ndarray) -> np.ndarray:
    """Cumulative path length from the first position, starting at 0."""
    steps = np.linalg.norm(np.diff(positions, axis=0), axis=1)
    return np.concatenate(([0.0], np.cumsum(steps)))


def truncate(value: float, decimals: int) -> float:
    factor = 10.0 ** decimals
    return math.trunc(value * factor) / factor


def comparison_pairs(distances: np.ndarray, length: float, max_diff: float) -> np.ndarray:
    """(start, end) index pairs; end >= start is the first index nearest to distances[start] + length.

    Same choice as a forward scan with strict improvement: of two equally near candidates the earlier wins.
    """
    n = len(distances)
    start = np.arange(n)
    target = distances + length
    hi = np.searchsorted(distances, target, side="left")
    best = np.full(n, -1)
    best_err = np.full(n, np.inf)
    for cand in (hi - 1, hi):  # the earlier candidate first, so a tie keeps it
        valid = (cand >= start) & (cand < n)
        c = np.clip(cand, 0, n - 1)
        # the first index holding that distance value (stationary stretches repeat it)
        first = np.maximum(start, np.searchsorted(distances, distances[c], side="left"))
        err = np.where(valid, np.abs(distances[first] - target), np.inf)
        better = err < best_err
        best = np.where(better, first, best)
        best_err = np.where(better, err, best_err)
    keep = best_err < max_diff
    return np.stack([start[keep], best[keep]], axis=1).astype(np.int64)


def _stats(values: np.ndarray) -> dict:
    if values.size == 0:
        return {"rmse": None, "mean": None, "median": None, "std": None, "min": None, "max": None}
    return {"rmse": float(np.sqrt(np.mean(values ** 2))), "mean": float(np.mean(values)),
            "median": float(np.median(values)), "std": float(np.std(values)),
            "min": float(np.min(values)), "max": float(np.max(values))}


def _rotation_angle_deg(R: np.ndarray) -> np.ndarray:
    cos = np.clip((np.trace(R, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0)
    return np.degrees(np.arccos(cos))


def relative_errors(p_est: np.ndarray, R_est: np.ndarray, p_gt: np.ndarray, R_gt: np.ndarray,
                    length: float, scale: float = 1.0) -> dict:
    """Statistics of the relative error at sub-trajectory length `length` [m]."""
    pairs = comparison_pairs(distances_along(p_gt), length, MAX_DIST_DIFF_FRACTION * length)
    result = {"length_m": float(length), "num_samples": 0}
    if len(pairs) < 2:  # rpg: "Too few samples! Will not compute."
        for key in ("trans_m", "trans_perc", "rot_deg", "yaw_deg", "gravity_deg", "rot_deg_per_m"):
            result[key] = _stats(np.empty(0))
        return result
    i, j = pairs[:, 0], pairs[:, 1]
    # relative motions i -> j in frame i
    R_est_ij = np.einsum("nji,njk->nik", R_est[i], R_est[j])
    t_est_ij = scale * np.einsum("nji,nj->ni", R_est[i], p_est[j] - p_est[i])
    R_gt_ij = np.einsum("nji,njk->nik", R_gt[i], R_gt[j])
    t_gt_ij = np.einsum("nji,nj->ni", R_gt[i], p_gt[j] - p_gt[i])
    # E = inv(T_gt_ij) T_est_ij
    R_err = np.einsum("nji,njk->nik", R_gt_ij, R_est_ij)
    t_err = np.einsum("nji,nj->ni", R_gt_ij, t_est_ij - t_gt_ij)
    # expressed with the world orientation of est frame j: R_j E R_j^T (the norm of t does not change)
    R_err_w = np.einsum("nij,njk,nlk->nil", R_est[j], R_err, R_est[j])
    trans = np.linalg.norm(t_err, axis=1)
    rot = _rotation_angle_deg(R_err)
    # z-y-x Euler angles of the world-frame error: yaw about gravity, pitch/roll = gravity direction error
    yaw = np.degrees(np.abs(np.arctan2(R_err_w[:, 1, 0], R_err_w[:, 0, 0])))
    pitch = np.arctan2(-R_err_w[:, 2, 0], np.hypot(R_err_w[:, 0, 0], R_err_w[:, 1, 0]))
    roll = np.arctan2(R_err_w[:, 2, 1], R_err_w[:, 2, 2])
    gravity = np.degrees(np.hypot(pitch, roll))
    result["num_samples"] = int(len(pairs))
    result["trans_m"] = _stats(trans)
    result["trans_perc"] = _stats(trans / length * 100.0)
    result["rot_deg"] = _stats(rot)
    result["yaw_deg"] = _stats(yaw)
    result["gravity_deg"] = _stats(gravity)
    result["rot_deg_per_m"] = _stats(rot / length)
    result["_trans_values"] = trans  # for the box plots; dropped from JSON
    return result
