"""Calibration error of the realistic preset: the cameras the images are rendered with differ from the config's.

The written sensor.yaml files and the estimator keep the config's (nominal) calibration, as a user's calibration
file is only close to the truth; the manifest records the true values. The error has the structure of a Kalibr
calibration of a stereo rig:
- camera-IMU (the rig's mounting on the IMU, one transform for both cameras): repeatable to about 0.1-0.3 deg and
  1-3 mm, because the IMU sees the target only through motion (`calib_rot_deg`, `calib_trans_mm`);
- camera-camera (cam1 in cam0): both cameras see the same target corners, so the stereo geometry is far better
  determined (`calib_stereo_rot_deg`, `calib_stereo_trans_mm`). Real EuRoC frames put stereo matches 0.13-0.14 px
  (median) off the config's epipolar lines (tests/test_sim_realistic.py measures it); independent 0.2 deg per
  camera put a render 1.2 px off, with 39 % of the matches beyond the front end's 1.5 px check;
- intrinsics: focal lengths off by N(0, calib_focal_pct %) per camera, principal points by N(0, calib_center_px)
  per camera. A principal point error comes with the rotation that the calibration fits against it (camera-IMU
  for cam0, stereo for cam1: the far field still projects where the config says), so it acts only off-axis.
"""
from __future__ import annotations

import dataclasses

import numpy as np
from scipy.spatial.transform import Rotation

from .render import CameraModel


def _exact_rotation(deg: float, rng: np.random.Generator) -> np.ndarray:
    axis = rng.normal(size=3)
    return Rotation.from_rotvec(np.radians(deg) * axis / np.linalg.norm(axis)).as_matrix()


def _exact_shift(mm: float, rng: np.random.Generator) -> np.ndarray:
    direction = rng.normal(size=3)
    return 1e-3 * mm * direction / np.linalg.norm(direction)


def _intrinsics(cam: CameraModel, focal_pct: float, center_px: float, rng: np.random.Generator) -> CameraModel:
    f = 1.0 + 0.01 * focal_pct * rng.normal(size=2)
    c = center_px * rng.normal(size=2)
    return dataclasses.replace(cam, fx=cam.fx * f[0], fy=cam.fy * f[1], cx=cam.cx + c[0], cy=cam.cy + c[1])


def _fit_axis_to_center(nominal: CameraModel, true: CameraModel) -> CameraModel:
    """Rotate `true` so that the ray along the nominal optical axis lands on the nominal principal point again
    (what a stereo calibration does with a principal point error: it absorbs the far-field part in the rotation)."""
    b = np.array([(nominal.cx - true.cx) / true.fx, (nominal.cy - true.cy) / true.fy, 1.0])
    # R_corr b = e_z: the body ray R_b_c e_z (nominal axis) has camera coordinates b in the true camera.
    R_corr, _ = Rotation.align_vectors([[0.0, 0.0, 1.0]], [b / np.linalg.norm(b)])
    T = true.T_b_c.copy()
    T[:3, :3] = T[:3, :3] @ R_corr.as_matrix()
    return dataclasses.replace(true, T_b_c=T)


def perturb_rig(cam0: CameraModel, cam1: CameraModel, rot_deg: float, trans_mm: float, stereo_rot_deg: float,
                stereo_trans_mm: float, focal_pct: float, center_px: float,
                rng: np.random.Generator) -> tuple[CameraModel, CameraModel]:
    """The rendered (true) cameras: the whole rig moved on the IMU by exactly rot_deg about a random axis and
    trans_mm in a random direction (T_b_c' = dT T_b_c for both), cam1 moved in cam0 by exactly stereo_rot_deg /
    stereo_trans_mm (camera side), intrinsics as in the module docstring."""
    dT = np.eye(4)
    dT[:3, :3] = _exact_rotation(rot_deg, rng)
    dT[:3, 3] = _exact_shift(trans_mm, rng)
    dS = np.eye(4)
    dS[:3, :3] = _exact_rotation(stereo_rot_deg, rng)
    dS[:3, 3] = _exact_shift(stereo_trans_mm, rng)
    true0 = dataclasses.replace(cam0, T_b_c=dT @ cam0.T_b_c)
    true1 = dataclasses.replace(cam1, T_b_c=dT @ cam1.T_b_c @ dS)
    true0 = _fit_axis_to_center(cam0, _intrinsics(true0, focal_pct, center_px, rng))
    true1 = _fit_axis_to_center(cam1, _intrinsics(true1, focal_pct, center_px, rng))
    return true0, true1


def calibration_summary(nominal: CameraModel, true: CameraModel) -> dict:
    dR = Rotation.from_matrix(nominal.T_b_c[:3, :3].T @ true.T_b_c[:3, :3])
    return {"intrinsics_true": [round(x, 4) for x in (true.fx, true.fy, true.cx, true.cy)],
            "body_T_cam_true": np.round(true.T_b_c, 7).tolist(),
            "rotation_error_deg": round(float(np.degrees(dR.magnitude())), 4),
            "translation_error_mm": round(float(1e3 * np.linalg.norm(true.T_b_c[:3, 3] - nominal.T_b_c[:3, 3])), 4),
            "focal_error_pct": [round(100 * (true.fx / nominal.fx - 1), 4), round(100 * (true.fy / nominal.fy - 1), 4)],
            "center_error_px": [round(true.cx - nominal.cx, 4), round(true.cy - nominal.cy, 4)]}


def stereo_summary(nominal: tuple[CameraModel, CameraModel], true: tuple[CameraModel, CameraModel]) -> dict:
    """Error of the stereo extrinsics T_c0_c1 (what the epipolar check sees)."""
    rel = [np.linalg.inv(a.T_b_c) @ b.T_b_c for a, b in (nominal, true)]
    d = np.linalg.inv(rel[0]) @ rel[1]  # the true T_c0_c1 against the nominal one
    rot, trans = float(np.degrees(Rotation.from_matrix(d[:3, :3]).magnitude())), float(1e3 * np.linalg.norm(d[:3, 3]))
    return {"rotation_error_deg": round(rot, 4), "translation_error_mm": round(trans, 4)}
