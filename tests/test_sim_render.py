"""Simulator renderer: geometry against the camera model (sub-pixel), stereo epipolar consistency, corner density."""
from __future__ import annotations

import cv2
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from vins_py_tools.paths import default_config
from vins_py_tools.sim.pipeline import FrameSource, SimOptions, prepare
from vins_py_tools.sim.render import StereoRenderer, load_cameras
from vins_py_tools.sim.scene import TEX_SIZE, Scene, pack_textures

from stereo_epipolar import epipolar_distances_px

SQUARE = 64  # checker square [texels]


@pytest.fixture(scope="module")
def cameras():
    return load_cameras(default_config())


def _checker_scene() -> Scene:
    """A 20 m room whose every face is a checkerboard of 64-texel squares (5 mm texels: 0.32 m squares)."""
    i = np.arange(TEX_SIZE) // SQUARE
    tex = np.where((i[:, None] + i[None, :]) % 2 == 0, 0.85, 0.15).astype(np.float32)
    mip, off, n_levels = pack_textures([tex])
    boxes = np.array([[-10.0, -10.0, -10.0, 10.0, 10.0, 10.0]])
    params = np.zeros((1, 6, 4))
    params[:, :, 2] = 1.0 / 0.005     # 5 mm texels: squares of 0.32 m
    params[:, :, 3] = 1.0
    return Scene(boxes, np.zeros((1, 6), np.int64), params, mip, off, n_levels, ["room"])


def test_rendered_corners_sit_where_the_camera_model_projects_them(cameras):
    """Checker corners on the wall x = 10 m: world point -> radtan projection vs. cornerSubPix in the image."""
    cam0, cam1, _ = cameras
    scene = _checker_scene()
    renderer = StereoRenderer(scene, cam0, cam1)
    # camera 3.5 m from the wall, looking along +x, slightly rolled and yawed so corners land off the pixel grid
    R_w_c = (Rotation.from_euler("zyx", [4.0, -3.0, 2.0], degrees=True)
             * Rotation.from_matrix(np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]]))).as_matrix()
    p_w_c = np.array([6.5, 0.037, -0.021])
    errors = []
    for cam_index, cam in enumerate((cam0, cam1)):
        img = renderer.render(cam_index, R_w_c, p_w_c)
        step = SQUARE * 0.005
        ys, zs = np.meshgrid(np.arange(-8, 9) * step, np.arange(-6, 7) * step)
        pw = np.stack([np.full(ys.size, 10.0), ys.ravel(), zs.ravel()], axis=1)
        pc = (pw - p_w_c) @ R_w_c
        uv = cam.project(pc)
        inside = (uv[:, 0] > 12) & (uv[:, 0] < cam.width - 12) & (uv[:, 1] > 12) & (uv[:, 1] < cam.height - 12)
        uv = uv[inside]
        assert len(uv) > 40
        guess = (np.round(uv) + 1.0).astype(np.float32).reshape(-1, 1, 2)   # start off by ~1 px
        found = cv2.cornerSubPix(img, guess, (5, 5), (-1, -1),
                                 (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 100, 1e-4)).reshape(-1, 2)
        errors.append(np.linalg.norm(found - uv, axis=1))
        # the periphery is strongly distorted: corners there are included
        r = np.hypot(uv[:, 0] - cam.cx, uv[:, 1] - cam.cy)
        assert r.max() > 300
    err = np.concatenate(errors)
    assert err.max() < 0.2, f"max {err.max():.3f} px, median {np.median(err):.3f} px"


@pytest.fixture(scope="module")
def flight():
    opts = SimOptions(out_dir="/nonexistent", builtin="hover_then_fly", start=0.0, duration=65.0, seed=3,
                      pixel_noise=1.0)
    p = prepare(opts)
    src = FrameSource(p["traj"], p["renderer"], opts)
    yield p, src
    src.close()


def test_stereo_matches_satisfy_the_epipolar_constraint(flight, cameras):
    p, src = flight
    cam0, cam1, _ = cameras
    dists = []
    for k, ts in enumerate((12.0, 27.0, 44.0)):
        left, right = src.pair(k, ts)
        dists.append(epipolar_distances_px(left, right, cam0, cam1))
        assert len(dists[-1]) > 100
    d = np.concatenate(dists)
    assert np.median(d) < 0.3, f"median {np.median(d):.3f} px"


def test_shi_tomasi_finds_dense_well_spread_corners(flight):
    p, src = flight
    for k, ts in enumerate((2.0, 20.0, 35.0, 50.0, 62.0)):   # resting on the floor, then flying
        left, right = src.pair(10 + k, ts)
        for img in (left, right):
            pts = cv2.goodFeaturesToTrack(img, 1000, 0.01, 25).reshape(-1, 2)
            assert len(pts) >= 200, f"t={ts}: {len(pts)} corners"
            # well spread: corners in at least 80 % of the cells of a 4 x 4 grid
            cells = {(int(u * 4 // img.shape[1]), int(v * 4 // img.shape[0])) for u, v in pts}
            assert len(cells) >= 13, f"t={ts}: {len(cells)} of 16 cells"


def test_right_gain_offset_and_pixel_noise(flight):
    p, src = flight
    base = FrameSource(p["traj"], p["renderer"], SimOptions(out_dir="-", builtin="x", pixel_noise=0.0))
    bright = FrameSource(p["traj"], p["renderer"], SimOptions(out_dir="-", builtin="x", pixel_noise=0.0,
                                                              right_gain=0.8, right_offset=20.0))
    noisy = FrameSource(p["traj"], p["renderer"], SimOptions(out_dir="-", builtin="x", pixel_noise=2.0))
    try:
        l0, r0 = base.pair(0, 20.0)
        l1, r1 = bright.pair(0, 20.0)
        l2, _ = noisy.pair(0, 20.0)
    finally:
        for s in (base, bright, noisy):
            s.close()
    assert np.array_equal(l0, l1)
    mid = (r0 > 10) & (r0 < 200)
    np.testing.assert_allclose(np.median(r1[mid] - 0.8 * r0[mid].astype(float)), 20.0, atol=1.0)
    diff = l2.astype(float) - l0
    assert abs(diff[(l0 > 10) & (l0 < 245)].std() - 2.0) < 0.15


def test_motion_blur_smears_along_the_motion(flight):
    p, src = flight
    sharp_src = FrameSource(p["traj"], p["renderer"], SimOptions(out_dir="-", builtin="x", pixel_noise=0.0))
    blur_src = FrameSource(p["traj"], p["renderer"], SimOptions(out_dir="-", builtin="x", pixel_noise=0.0,
                                                                motion_blur=True, exposure_ms=30.0))
    try:
        t = 40.5                                            # inside the 360 deg yaw turn (~80 deg/s)
        sharp, _ = sharp_src.pair(0, t)
        blurred, _ = blur_src.pair(0, t)
    finally:
        sharp_src.close()
        blur_src.close()
    gx = lambda img: np.abs(np.diff(img.astype(float), axis=1)).mean()
    gy = lambda img: np.abs(np.diff(img.astype(float), axis=0)).mean()
    # yaw about the (vertical) body x axis moves the image horizontally: horizontal gradients drop most
    assert gx(blurred) < 0.8 * gx(sharp)
    assert gx(blurred) / gx(sharp) < gy(blurred) / gy(sharp)


def test_nearer_box_occludes_farther_box_and_wall(cameras):
    """Flat textures: wall 0.2, far box 0.5, near box 0.9; box outlines from the camera model."""
    cam0, cam1, _ = cameras
    texs = [np.full((TEX_SIZE, TEX_SIZE), g, np.float32) for g in (0.2, 0.5, 0.9)]
    mip, off, n_levels = pack_textures(texs)
    boxes = np.array([[-10.0, -10.0, -10.0, 10.0, 10.0, 10.0],
                      [4.0, -1.0, -0.8, 5.0, 0.6, 0.8],      # far box (front face x = 4)
                      [2.0, -0.2, -0.3, 2.5, 0.9, 0.4]])     # near box, overlapping it in the image
    face_tex = np.array([[0] * 6, [1] * 6, [2] * 6], np.int64)
    params = np.zeros((3, 6, 4))
    params[:, :, 2] = 1.0 / 0.003
    params[:, :, 3] = 1.0
    scene = Scene(boxes, face_tex, params, mip, off, n_levels, ["room", "box", "box"])
    renderer = StereoRenderer(scene, cam0, cam1)
    R_w_c = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])  # looking along +x, z up
    p_w_c = np.zeros(3)
    img = renderer.render(0, R_w_c, p_w_c)

    def px(p_w):
        return cam0.project(((np.atleast_2d(p_w) - p_w_c) @ R_w_c))[0]

    def at(uv):
        return float(img[int(round(uv[1])), int(round(uv[0]))])

    near_centre = px([2.0, 0.35, 0.05])
    far_only = px([4.0, -0.6, -0.5])
    overlap = px([4.0, 0.3, 0.0])                          # behind the near box's front face
    wall = px([10.0, 3.0, 2.0])
    assert at(near_centre) == pytest.approx(0.9, abs=1e-4)
    assert at(overlap) == pytest.approx(0.9, abs=1e-4)     # the near box hides the far one
    assert at(far_only) == pytest.approx(0.5, abs=1e-4)
    assert at(wall) == pytest.approx(0.2, abs=1e-4)
    # the near box's left edge (y = 0.9 at x = 2) lies where the camera model puts it: 1.5 px either side
    edge = px([2.0, 0.9, 0.05])
    left = img[int(round(edge[1])), int(np.floor(edge[0] - 1.5))]
    right = img[int(round(edge[1])), int(np.ceil(edge[0] + 1.5))]
    assert left != pytest.approx(0.9, abs=0.05) and right == pytest.approx(0.9, abs=1e-4)
