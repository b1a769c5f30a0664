#!/usr/bin/env python3
"""How close is EuRoC's own calibration to its data? (issue 13: the realistic preset renders the cameras off the
config's calibration; this measures by how much the real one is off.) On the real imu_april recording
($VINS_SHARED_DATA/euroc_imu_april_first36s, AprilGrid corners of both cameras and the raw IMU), with EuRoC's
sensor.yaml intrinsics and extrinsics ($VINS_SHARED_DATA/euroc_calib/...):

1. per-frame PnP of each camera on the grid (cv2.solvePnP); median reprojection error;
2. stereo: T_c0_c1 of the two PnP poses of each frame against EuRoC's, the mean over frames (systematic part; PnP
   noise averages out) and its standard error; the translation also carries the grid's scale;
3. camera-IMU rotation: the camera's angular rate from consecutive PnP rotations against the gyro averaged over the
   same interval, R_b_c0 and a constant gyro bias fitted by Kabsch; its angle to EuRoC's R_b_c0, with a bootstrap
   spread, for camera-IMU time offsets of -5..+5 ms.

Usage: .venv/bin/python scripts/euroc_calib_check.py   (prints the figures of docs/benchmarks.md "Realistic preset")
"""
import glob
import os
from pathlib import Path

import cv2
import numpy as np
import yaml
from scipy.spatial.transform import Rotation as R

DATA = Path(os.environ.get("VINS_SHARED_DATA", Path(__file__).resolve().parents[2] / "shared" / "data"))
APRIL = DATA / "euroc_imu_april_first36s"
CALIB = DATA / "euroc_calib" / "asl_V1_01_easy_from_chutsu_prototype" / "mav0"
MIN_CORNERS, MAX_REPROJ_PX = 40, 0.5  # frames used for the stereo and rate comparisons


def camera(name):
    y = yaml.safe_load((CALIB / name / "sensor.yaml").read_text())
    fu, fv, cu, cv = y["intrinsics"]
    K = np.array([[fu, 0, cu], [0, fv, cv], [0, 0, 1.0]])
    return K, np.array(y["distortion_coefficients"]), np.array(y["T_BS"]["data"]).reshape(4, 4)


def pnp_poses(name, K, dist):
    """stamp -> (T_cam_target, median reprojection error [px], corners)."""
    out = {}
    for f in sorted(glob.glob(str(APRIL / name / "*.csv"))):
        a = np.loadtxt(f, delimiter=",", comments="#", ndmin=2)
        if a.shape[0] < 12:
            continue
        obj, img = np.ascontiguousarray(a[:, 7:10]), np.ascontiguousarray(a[:, 5:7])
        ok, rv, tv = cv2.solvePnP(obj, img, K, dist, flags=cv2.SOLVEPNP_ITERATIVE)
        if not ok:
            continue
        proj, _ = cv2.projectPoints(obj, rv, tv, K, dist)
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = cv2.Rodrigues(rv)[0], tv[:, 0]
        out[int(Path(f).stem)] = (T, float(np.median(np.linalg.norm(proj[:, 0] - img, axis=1))), a.shape[0])
    return out


def good(p, t):
    return p[t][2] >= MIN_CORNERS and p[t][1] <= MAX_REPROJ_PX


def kabsch(wb, wc):
    H = (wb - wb.mean(0)).T @ (wc - wc.mean(0))
    U, _, Vt = np.linalg.svd(H)
    return U @ np.diag([1, 1, np.linalg.det(U @ Vt)]) @ Vt


def main():
    K0, d0, T_b_c0 = camera("cam0")
    K1, d1, T_b_c1 = camera("cam1")
    p0, p1 = pnp_poses("cam0", K0, d0), pnp_poses("cam1", K1, d1)
    print(f"PnP median reprojection error: cam0 {np.median([v[1] for v in p0.values()]):.3f} px, cam1 "
          f"{np.median([v[1] for v in p1.values()]):.3f} px ({len(p0)} / {len(p1)} frames)")
    T01 = np.linalg.inv(T_b_c0) @ T_b_c1
    rv, tr = [], []
    for t in sorted(set(p0) & set(p1)):
        if good(p0, t) and good(p1, t):
            dT = np.linalg.inv(T01) @ (p0[t][0] @ np.linalg.inv(p1[t][0]))
            rv.append(R.from_matrix(dT[:3, :3]).as_rotvec() * 180 / np.pi)
            tr.append(dT[:3, 3] * 1000)
    rv, tr = np.array(rv), np.array(tr)
    n = len(rv)
    print(f"stereo T_c0_c1, PnP vs EuRoC over {n} frames (mean = systematic): rotation {np.linalg.norm(rv.mean(0)):.3f} "
          f"deg (standard error {np.linalg.norm(rv.std(0)) / np.sqrt(n):.3f}), translation "
          f"{np.linalg.norm(tr.mean(0)):.2f} mm (standard error {np.linalg.norm(tr.std(0)) / np.sqrt(n):.2f}; "
          f"includes the grid's scale)")
    imu = np.loadtxt(APRIL / "imu0.csv", delimiter=",", comments="#")
    ts = sorted(p0)
    rng = np.random.default_rng(0)
    for td_ms in (-5, -2, 0, 2, 5):
        wc, wb = [], []
        for a, b in zip(ts[:-1], ts[1:]):
            if b - a > 60e6 or not (p0[a][1] <= MAX_REPROJ_PX and p0[b][1] <= MAX_REPROJ_PX):
                continue
            sel = (imu[:, 0] >= a + td_ms * 1e6) & (imu[:, 0] <= b + td_ms * 1e6)
            if sel.sum() < 2:
                continue
            Ra, Rb = p0[a][0][:3, :3].T, p0[b][0][:3, :3].T  # R_target_cam
            wc.append(R.from_matrix(Ra.T @ Rb).as_rotvec() / ((b - a) * 1e-9))
            wb.append(imu[sel, 1:4].mean(0))
        wc, wb = np.array(wc), np.array(wb)
        Rbc = kabsch(wb, wc)
        res = wb - (wb.mean(0) - Rbc @ wc.mean(0)) - wc @ Rbc.T
        boot = []
        for _ in range(200):
            i = rng.integers(0, len(wc), len(wc))
            boot.append(R.from_matrix(T_b_c0[:3, :3].T @ kabsch(wb[i], wc[i])).magnitude() * 180 / np.pi)
        angle = R.from_matrix(T_b_c0[:3, :3].T @ Rbc).magnitude() * 180 / np.pi
        print(f"camera-IMU rotation, td {td_ms:+d} ms: gyro-fitted R_b_c0 is {angle:.3f} deg (bootstrap "
              f"{np.mean(boot):.3f} +- {np.std(boot):.3f}) from EuRoC's, {len(wc)} rate pairs, residual rms "
              f"{np.sqrt(np.mean(np.sum(res ** 2, axis=1))):.4f} rad/s")


if __name__ == "__main__":
    main()
