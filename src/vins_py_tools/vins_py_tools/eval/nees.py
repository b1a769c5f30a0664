"""NEES of the estimator's own covariance (covariance.csv, issue 12 item 4) against the ground truth.

The covariance of each row is conditioned on the position and yaw of the window's oldest frame (the gauge the
estimator holds, pose_covariance.h); the row names that frame (anchor_*). The error it describes is therefore the
newest pose's error with the truth aligned in position and yaw AT THAT FRAME (not over the whole run: a posyaw
alignment of the run spreads the drift accumulated before the window, which no window covariance holds):

    Rz = yaw of R0_est R0_gt^T (as gauge_anchor.cpp takes it),  p_gt' = Rz (p_gt - p0_gt) + p0_est,  R_gt' = Rz R_gt
    e_p = p_est - p_gt',  e_r = Log(R_est R_gt'^T)  (world axes, R_est = Exp(e_r) R_gt')

NEES position = e_p^T P_pp^-1 e_p (ideal mean 3), yaw = e_r,z^2 / P_rz,rz (ideal mean 1).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from ..errors import ToolError
from ..run_io import Covariance
from .trajectory import Trajectory


@dataclass
class Nees:
    position: np.ndarray  # (N,) per row
    yaw: np.ndarray       # (N,)
    stamps_s: np.ndarray  # (N,)

    def summary(self) -> dict:
        return {"rows": int(len(self.position)), "position_mean": float(np.mean(self.position)),
                "yaw_mean": float(np.mean(self.yaw)), "position_median": float(np.median(self.position)),
                "yaw_median": float(np.median(self.yaw))}


def _truth_at(gt: Trajectory, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Truth positions (N,3) and rotation matrices (N,3,3) at t [s], interpolated (linear, slerp)."""
    stamps, p, q = gt
    if t.min() < stamps[0] - 1e-6 or t.max() > stamps[-1] + 1e-6:
        raise ToolError(f"ground truth spans {stamps[0]:.3f}..{stamps[-1]:.3f} s; the covariance rows need "
                        f"{t.min():.3f}..{t.max():.3f} s")
    t = np.clip(t, stamps[0], stamps[-1])
    pos = np.stack([np.interp(t, stamps, p[:, k]) for k in range(3)], axis=1)
    return pos, Slerp(stamps, Rotation.from_quat(q))(t).as_matrix()


def _est_at(est: Trajectory, t: np.ndarray, tol_s: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """The estimate's rows at exactly the stamps t (trajectory.tum holds every row of covariance.csv)."""
    stamps, p, q = est
    k = np.clip(np.searchsorted(stamps, t), 0, len(stamps) - 1)
    k = np.where(np.abs(stamps[np.maximum(k - 1, 0)] - t) < np.abs(stamps[k] - t), np.maximum(k - 1, 0), k)
    if np.any(np.abs(stamps[k] - t) > tol_s):
        raise ToolError("covariance.csv has a row at a stamp that trajectory.tum lacks")
    return p[k], Rotation.from_quat(q[k]).as_matrix()


def anchored_errors(cov: Covariance, est: Trajectory, gt: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """e_p (N,3) and e_r (N,3) of the module docstring."""
    t = cov.stamp_ns.astype(np.float64) * 1e-9
    t0 = cov.anchor_stamp_ns.astype(np.float64) * 1e-9
    p_e, R_e = _est_at(est, t)
    p_g, R_g = _truth_at(gt, t)
    p0_g, R0_g = _truth_at(gt, t0)
    R0_e = Rotation.from_quat(cov.anchor_q_xyzw).as_matrix()
    full = R0_e @ np.transpose(R0_g, (0, 2, 1))
    yaw = np.arctan2(full[:, 1, 0] - full[:, 0, 1], full[:, 0, 0] + full[:, 1, 1])
    c, s = np.cos(yaw), np.sin(yaw)
    Rz = np.zeros((len(t), 3, 3))
    Rz[:, 0, 0], Rz[:, 0, 1], Rz[:, 1, 0], Rz[:, 1, 1], Rz[:, 2, 2] = c, -s, s, c, 1.0
    p_g_al = np.einsum("nij,nj->ni", Rz, p_g - p0_g) + cov.anchor_p
    R_g_al = Rz @ R_g
    e_p = p_e - p_g_al
    e_r = Rotation.from_matrix(R_e @ np.transpose(R_g_al, (0, 2, 1))).as_rotvec()
    return e_p, e_r


def nees(cov: Covariance, est: Trajectory, gt: Trajectory) -> Nees:
    if len(cov.stamp_ns) == 0:
        raise ToolError("covariance.csv has no rows")
    e_p, e_r = anchored_errors(cov, est, gt)
    Ppp = cov.P[:, :3, :3]
    pos = np.einsum("ni,ni->n", e_p, np.linalg.solve(Ppp, e_p[:, :, None])[:, :, 0])
    yaw = e_r[:, 2] ** 2 / cov.P[:, 5, 5]
    return Nees(pos, yaw, cov.stamp_ns.astype(np.float64) * 1e-9)
