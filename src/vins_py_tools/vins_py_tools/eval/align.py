"""Alignment of an estimate to the ground truth: gt ~ s * R * est + t.

se3 and sim3 use evo's Umeyama; posyaw (translation + rotation about gravity, the 4-DoF gauge of VIO) is written
here because evo has none. posyaw follows rpg_trajectory_evaluation (Zhang & Scaramuzza 2018): all associated
frames, centroids removed, the yaw that maximises trace(Rz(yaw) * sum_i e_i g_i^T), then t = mean_g - Rz mean_e.

The one alignment of the repository: `vins-tools eval` and the rostest checkers (nodes/check_pipeline.py, under
Debian's python3 with its numpy and no evo) use it, so evo is imported only for se3 and sim3.
"""
from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

from ..errors import ToolError


class Alignment(str, enum.Enum):
    SE3 = "se3"
    POSYAW = "posyaw"
    SIM3 = "sim3"
    NONE = "none"


@dataclass
class AlignResult:
    scale: float
    R: np.ndarray  # (3, 3), rotation of est into gt world
    t: np.ndarray  # (3,)

    def apply(self, positions: np.ndarray, rotations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Aligned positions (N,3) and rotation matrices (N,3,3)."""
        return (self.scale * positions @ self.R.T + self.t, np.einsum("ij,njk->nik", self.R, rotations))

    @property
    def yaw_deg(self) -> float:
        return float(np.degrees(np.arctan2(self.R[1, 0], self.R[0, 0])))


def rot_z(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def align_posyaw(p_est: np.ndarray, p_gt: np.ndarray) -> AlignResult:
    """Least-squares yaw and translation over all frames (position only, as rpg does)."""
    e = p_est - p_est.mean(axis=0)
    g = p_gt - p_gt.mean(axis=0)
    C = e.T @ g  # sum_i e_i g_i^T
    # trace(Rz(a) C) = cos(a) (C00 + C11) + sin(a) (C01 - C10): maximal at atan2(C01 - C10, C00 + C11)
    yaw = np.arctan2(C[0, 1] - C[1, 0], C[0, 0] + C[1, 1])
    R = rot_z(yaw)
    return AlignResult(1.0, R, p_gt.mean(axis=0) - R @ p_est.mean(axis=0))


def align(kind: Alignment | str, p_est: np.ndarray, p_gt: np.ndarray) -> AlignResult:
    kind = Alignment(kind)
    if kind is Alignment.NONE:
        return AlignResult(1.0, np.eye(3), np.zeros(3))
    if kind is Alignment.POSYAW:
        if len(p_est) < 1:
            raise ToolError("posyaw alignment needs at least 1 associated pose")
        return align_posyaw(p_est, p_gt)
    if len(p_est) < 3:
        raise ToolError(f"{kind.value} alignment needs at least 3 associated poses, got {len(p_est)}")
    from evo.core.geometry import GeometryException, umeyama_alignment  # not needed by posyaw (see above)

    try:
        R, t, s = umeyama_alignment(p_est.T, p_gt.T, with_scale=kind is Alignment.SIM3)
    except GeometryException as exc:
        raise ToolError(f"{kind.value} alignment impossible: {exc} (trajectory degenerate, e.g. static "
                        f"or on a line); try --align posyaw or none") from None
    return AlignResult(float(s), np.asarray(R), np.asarray(t).reshape(3))
