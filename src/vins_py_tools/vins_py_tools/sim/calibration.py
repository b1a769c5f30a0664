"""Calibration error of the realistic preset: the cameras the images are rendered with differ from the config's.

The written sensor.yaml files and the estimator keep the config's (nominal) calibration, as a user's calibration
file is only close to the truth; the manifest records the true values. Kalibr on EuRoC-like rigs is repeatable to
about 0.1-0.3 deg and 1-3 mm in T_b_c, and to a few tenths of a percent in focal length.
"""
from __future__ import annotations

import dataclasses

import numpy as np
from scipy.spatial.transform import Rotation

from .render import CameraModel


def perturb_camera(cam: CameraModel, rot_deg: float, trans_mm: float, focal_pct: float, center_px: float,
                   rng: np.random.Generator) -> CameraModel:
    """T_b_c rotated by exactly rot_deg about a random axis and moved by exactly trans_mm in a random direction;
    fx, fy scaled by 1 + N(0, focal_pct %), cx, cy moved by N(0, center_px)."""
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    T = cam.T_b_c.copy()
    T[:3, :3] = T[:3, :3] @ Rotation.from_rotvec(np.radians(rot_deg) * axis).as_matrix()
    T[:3, 3] = T[:3, 3] + 1e-3 * trans_mm * direction
    f = 1.0 + 0.01 * focal_pct * rng.normal(size=2)
    c = center_px * rng.normal(size=2)
    return dataclasses.replace(cam, fx=cam.fx * f[0], fy=cam.fy * f[1], cx=cam.cx + c[0], cy=cam.cy + c[1], T_b_c=T)


def calibration_summary(nominal: CameraModel, true: CameraModel) -> dict:
    dR = Rotation.from_matrix(nominal.T_b_c[:3, :3].T @ true.T_b_c[:3, :3])
    return {"intrinsics_true": [round(x, 4) for x in (true.fx, true.fy, true.cx, true.cy)],
            "body_T_cam_true": np.round(true.T_b_c, 7).tolist(),
            "rotation_error_deg": round(float(np.degrees(dR.magnitude())), 4),
            "translation_error_mm": round(float(1e3 * np.linalg.norm(true.T_b_c[:3, 3] - nominal.T_b_c[:3, 3])), 4),
            "focal_error_pct": [round(100 * (true.fx / nominal.fx - 1), 4), round(100 * (true.fy / nominal.fy - 1), 4)],
            "center_error_px": [round(true.cx - nominal.cx, 4), round(true.cy - nominal.cy, 4)]}
