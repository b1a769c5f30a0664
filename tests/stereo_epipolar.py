"""Stereo matches of an image pair and their distance from the epipolar lines, shared by the simulator tests."""
from __future__ import annotations

import cv2
import numpy as np


def epipolar_distances_px(left: np.ndarray, right: np.ndarray, cam0, cam1) -> np.ndarray:
    """Distance [px] of each stereo match from its epipolar line under cam0/cam1's calibration (T_b_c, models of
    vins_py_tools.sim.render.load_cameras), as the front end's check (eq. 14) measures it. Matches: Shi-Tomasi in
    the left image, KLT into the right one, kept if the backward KLT returns within 0.5 px."""
    T = np.linalg.inv(cam1.T_b_c) @ cam0.T_b_c  # T_c1_c0
    t = T[:3, 3]
    E = np.array([[0, -t[2], t[1]], [t[2], 0, -t[0]], [-t[1], t[0], 0]]) @ T[:3, :3]
    pts = cv2.goodFeaturesToTrack(left, 300, 0.01, 20)
    if pts is None:
        return np.empty(0)
    nxt, st, _ = cv2.calcOpticalFlowPyrLK(left, right, pts, None, winSize=(21, 21), maxLevel=3)
    back, st2, _ = cv2.calcOpticalFlowPyrLK(right, left, nxt, None, winSize=(21, 21), maxLevel=3)
    good = (st.ravel() == 1) & (st2.ravel() == 1) & (np.linalg.norm(back - pts, axis=2).ravel() < 0.5)
    h0 = np.c_[cam0.undistort_pixels(pts.reshape(-1, 2)[good].astype(float)), np.ones(good.sum())]
    h1 = np.c_[cam1.undistort_pixels(nxt.reshape(-1, 2)[good].astype(float)), np.ones(good.sum())]
    lines = h0 @ E.T  # epipolar lines in cam1's normalized plane
    return np.abs(np.sum(lines * h1, axis=1)) / np.linalg.norm(lines[:, :2], axis=1) * cam1.fx
