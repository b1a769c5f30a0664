"""Stereo ray-caster: one ray per pixel through the radtan model, trilinear-filtered (mip-mapped) textures.

Each pixel centre (u, v) is undistorted once per camera into a unit ray in the camera frame, so the image is
rendered *through* the distortion model (the tracker must undistort). Per frame the rays are rotated into the world,
cast against the room (exit of its box) and the boxes (slab test; boxes culled per 32 x 32 tile against the tile's
frustum), and the hit face's texture is read at the mip level of the pixel footprint.
"""
from __future__ import annotations

from dataclasses import dataclass


import numba
import numpy as np
import yaml

from ..errors import ToolError
from .scene import TEX_SIZE, Scene

TILE = 32


@dataclass
class CameraModel:
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    dist: np.ndarray        # k1 k2 p1 p2 (radtan)
    T_b_c: np.ndarray       # 4x4 camera in body (EuRoC T_BS)

    def distort(self, xn: np.ndarray) -> np.ndarray:
        """Normalized (N, 2) -> distorted normalized (radtan, OpenCV's model)."""
        k1, k2, p1, p2 = self.dist
        x, y = xn[:, 0], xn[:, 1]
        r2 = x * x + y * y
        radial = 1 + k1 * r2 + k2 * r2 * r2
        xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
        yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
        return np.stack([xd, yd], axis=1)

    def project(self, p_c: np.ndarray) -> np.ndarray:
        """Points in the camera frame (N, 3) -> pixels (N, 2)."""
        xn = p_c[:, :2] / p_c[:, 2:3]
        d = self.distort(xn)
        return np.stack([self.fx * d[:, 0] + self.cx, self.fy * d[:, 1] + self.cy], axis=1)

    def undistort_pixels(self, uv: np.ndarray, iterations: int = 12) -> np.ndarray:
        """Pixels (N, 2) -> normalized undistorted points, fixed-point iteration refined by Newton steps."""
        m = np.stack([(uv[:, 0] - self.cx) / self.fx, (uv[:, 1] - self.cy) / self.fy], axis=1)
        x = m.copy()
        for _ in range(iterations):
            d = self.distort(x)
            x = x + (m - d)  # converges: the Jacobian of distort() is near identity for EuRoC
        for _ in range(4):   # Newton with a numerical Jacobian, to ~1e-12
            d = self.distort(x)
            e = 1e-7
            jx = (self.distort(x + [e, 0]) - d) / e
            jy = (self.distort(x + [0, e]) - d) / e
            r = m - d
            det = jx[:, 0] * jy[:, 1] - jy[:, 0] * jx[:, 1]
            x = x + np.stack([(jy[:, 1] * r[:, 0] - jy[:, 0] * r[:, 1]) / det,
                              (-jx[:, 1] * r[:, 0] + jx[:, 0] * r[:, 1]) / det], axis=1)
        return x


def load_cameras(config_path) -> tuple[CameraModel, CameraModel, dict]:
    """cam0, cam1 and the imu block of the project configuration (EuRoC calibration)."""
    try:
        with open(config_path) as fh:
            cfg = yaml.safe_load(fh)
    except OSError as exc:
        raise ToolError(f"{config_path}: cannot read configuration: {exc}") from None
    cams = []
    for name in ("cam0", "cam1"):
        try:
            c = cfg[name]
            if c["model"] != "pinhole_radtan":
                raise ToolError(f"{config_path}: {name}.model '{c['model']}' not supported (pinhole_radtan only)")
            fx, fy, cx, cy = (float(v) for v in c["intrinsics"])
            T = np.array(c["body_T_cam"], float).reshape(4, 4)
            cams.append(CameraModel(int(c["image_width"]), int(c["image_height"]), fx, fy, cx, cy,
                                    np.array(c["distortion"], float), T))
        except (KeyError, TypeError, ValueError) as exc:
            raise ToolError(f"{config_path}: bad or missing key in {name}: {exc}") from None
    try:
        imu = {k: float(cfg["imu"][k]) for k in ("acc_n", "gyr_n", "acc_w", "gyr_w", "rate_hz", "g_norm")}
    except (KeyError, TypeError, ValueError) as exc:
        raise ToolError(f"{config_path}: bad or missing key in imu: {exc}") from None
    return cams[0], cams[1], imu


class CameraRays:
    """Per-pixel unit rays, footprint and per-tile bounding cones of one camera (computed once)."""

    def __init__(self, cam: CameraModel):
        self.cam = cam
        u, v = np.meshgrid(np.arange(cam.width, dtype=float), np.arange(cam.height, dtype=float))
        xn = cam.undistort_pixels(np.stack([u.ravel(), v.ravel()], axis=1))
        rays = np.concatenate([xn, np.ones((xn.shape[0], 1))], axis=1)
        rays /= np.linalg.norm(rays, axis=1, keepdims=True)
        self.rays = rays.reshape(cam.height, cam.width, 3)
        # angular pixel size: larger of the steps to the right and downward neighbours
        du = np.linalg.norm(np.diff(self.rays, axis=1), axis=2)
        dv = np.linalg.norm(np.diff(self.rays, axis=0), axis=2)
        du = np.concatenate([du, du[:, -1:]], axis=1)
        dv = np.concatenate([dv, dv[-1:, :]], axis=0)
        self.foot = np.maximum(du, dv)
        # corner rays of each tile, 1 px outside it, for frustum culling (tile edges are straight to << 1 px)
        th = (cam.height + TILE - 1) // TILE
        tw = (cam.width + TILE - 1) // TILE
        corners = np.zeros((th, tw, 4, 3))
        for i in range(th):
            for j in range(tw):
                u0, v0 = j * TILE - 1.5, i * TILE - 1.5
                u1, v1 = min((j + 1) * TILE, cam.width) + 0.5, min((i + 1) * TILE, cam.height) + 0.5
                uv = np.array([[u0, v0], [u1, v0], [u1, v1], [u0, v1]])
                xn = cam.undistort_pixels(uv)
                corners[i, j] = np.concatenate([xn, np.ones((4, 1))], axis=1)
        self.tile_corners = corners


@numba.njit(cache=True, fastmath=True, error_model="numpy")
def _bilinear(mip, base, n, x, y):
    # shift by 2^24 texels (a multiple of every level size) so truncation is floor: np.floor is a libm call
    x += 16777216.0 - 0.5
    y += 16777216.0 - 0.5
    ix0 = np.int64(x)
    iy0 = np.int64(y)
    fx = x - ix0
    fy = y - iy0
    m = n - 1
    ix = ix0 & m
    iy = iy0 & m
    ix1 = (ix + 1) & m
    iy1 = (iy + 1) & m
    a = mip[base + iy * n + ix]
    b = mip[base + iy * n + ix1]
    c = mip[base + iy1 * n + ix]
    d = mip[base + iy1 * n + ix1]
    return (a * (1 - fx) + b * fx) * (1 - fy) + (c * (1 - fx) + d * fx) * fy


@numba.njit(cache=True, nogil=True, fastmath=True, error_model="numpy")
def _render_kernel(rays, foot, tile_corners, tile, R_wc, o, boxes, face_tex, face_params, mip, mip_off,
                   n_levels, tex_size, out):
    """One camera image; runs without the GIL so the two cameras render on two threads."""
    H, W = out.shape
    th, tw = tile_corners.shape[0], tile_corners.shape[1]
    n_obj = boxes.shape[0]
    r00, r01, r02 = R_wc[0, 0], R_wc[0, 1], R_wc[0, 2]
    r10, r11, r12 = R_wc[1, 0], R_wc[1, 1], R_wc[1, 2]
    r20, r21, r22 = R_wc[2, 0], R_wc[2, 1], R_wc[2, 2]
    o0, o1, o2 = o[0], o[1], o[2]
    # all bounds relative to the camera centre
    rel = np.empty((n_obj, 6))
    for b in range(n_obj):
        for a in range(3):
            rel[b, a] = boxes[b, a] - o[a]
            rel[b, a + 3] = boxes[b, a + 3] - o[a]
    rb0, rb1, rb2, rb3, rb4, rb5 = rel[0, 0], rel[0, 1], rel[0, 2], rel[0, 3], rel[0, 4], rel[0, 5]
    cw = np.empty((4, 3))
    nrm = np.empty((4, 3))
    cb = np.empty((n_obj, 6))
    cid = np.empty(n_obj, np.int64)
    max_l0 = n_levels - 1
    for it in range(th * tw):
        ti = it // tw
        tj = it % tw
        # tile frustum: 4 planes through the camera centre, normals pointing inwards (r_k x r_k+1)
        for k in range(4):
            for a in range(3):
                cw[k, a] = (R_wc[a, 0] * tile_corners[ti, tj, k, 0] + R_wc[a, 1] * tile_corners[ti, tj, k, 1]
                            + R_wc[a, 2] * tile_corners[ti, tj, k, 2])
        for k in range(4):
            k1 = (k + 1) % 4
            nrm[k, 0] = cw[k, 1] * cw[k1, 2] - cw[k, 2] * cw[k1, 1]
            nrm[k, 1] = cw[k, 2] * cw[k1, 0] - cw[k, 0] * cw[k1, 2]
            nrm[k, 2] = cw[k, 0] * cw[k1, 1] - cw[k, 1] * cw[k1, 0]
        nc = 0
        for b in range(1, n_obj):
            inside = True
            for k in range(4):
                # outside if all 8 corners are on the negative side of one plane
                all_out = True
                for c in range(8):
                    x = rel[b, 3 if (c & 1) else 0]
                    y = rel[b, 4 if (c & 2) else 1]
                    z = rel[b, 5 if (c & 4) else 2]
                    if nrm[k, 0] * x + nrm[k, 1] * y + nrm[k, 2] * z >= 0.0:
                        all_out = False
                        break
                if all_out:
                    inside = False
                    break
            if inside:
                for a in range(6):
                    cb[nc, a] = rel[b, a]
                cid[nc] = b
                nc += 1
        for v in range(ti * tile, min(H, ti * tile + tile)):
            for u in range(tj * tile, min(W, tj * tile + tile)):
                x = rays[v, u, 0]
                y = rays[v, u, 1]
                z = rays[v, u, 2]
                d0 = r00 * x + r01 * y + r02 * z
                d1 = r10 * x + r11 * y + r12 * z
                d2 = r20 * x + r21 * y + r22 * z
                i0 = 1.0 / d0 if d0 != 0.0 else 1e30
                i1 = 1.0 / d1 if d1 != 0.0 else 1e30
                i2 = 1.0 / d2 if d2 != 0.0 else 1e30
                # room: exit of the enclosing box (face = 2 * axis + side)
                if d0 > 0.0:
                    t_hit = rb3 * i0
                    face = 1
                else:
                    t_hit = rb0 * i0
                    face = 0
                if d1 > 0.0:
                    ta = rb4 * i1
                    fa = 3
                else:
                    ta = rb1 * i1
                    fa = 2
                if ta < t_hit:
                    t_hit = ta
                    face = fa
                if d2 > 0.0:
                    ta = rb5 * i2
                    fa = 5
                else:
                    ta = rb2 * i2
                    fa = 4
                if ta < t_hit:
                    t_hit = ta
                    face = fa
                obj = 0
                # boxes: slab test, nearest entry in front of the camera; entering through the max face
                # of an axis when moving towards -axis
                for k in range(nc):
                    t1 = cb[k, 0] * i0
                    t2 = cb[k, 3] * i0
                    fn = 0
                    if t1 > t2:
                        t1, t2 = t2, t1
                        fn = 1
                    tnear = t1
                    tfar = t2
                    t1 = cb[k, 1] * i1
                    t2 = cb[k, 4] * i1
                    fc = 2
                    if t1 > t2:
                        t1, t2 = t2, t1
                        fc = 3
                    if t1 > tnear:
                        tnear = t1
                        fn = fc
                    if t2 < tfar:
                        tfar = t2
                    t1 = cb[k, 2] * i2
                    t2 = cb[k, 5] * i2
                    fc = 4
                    if t1 > t2:
                        t1, t2 = t2, t1
                        fc = 5
                    if t1 > tnear:
                        tnear = t1
                        fn = fc
                    if t2 < tfar:
                        tfar = t2
                    if tnear <= tfar and tnear > 1e-6 and tnear < t_hit:
                        t_hit = tnear
                        obj = cid[k]
                        face = fn
                ax = face >> 1
                if ax == 0:
                    pa = o1 + t_hit * d1
                    pb = o2 + t_hit * d2
                    cosi = abs(d0)
                elif ax == 1:
                    pa = o2 + t_hit * d2
                    pb = o0 + t_hit * d0
                    cosi = abs(d1)
                else:
                    pa = o0 + t_hit * d0
                    pb = o1 + t_hit * d1
                    cosi = abs(d2)
                scale = face_params[obj, face, 2]
                pu = pa * scale + face_params[obj, face, 0]
                pv = pb * scale + face_params[obj, face, 1]
                # isotropic footprint in texels; grazing angles capped (slight blur instead of aliasing)
                wtex = t_hit * foot[v, u] / max(cosi, 0.08) * scale
                # log2 by halving plus a quadratic for the fraction (libm log2 cost half the frame time)
                l0 = 0
                while wtex >= 2.0 and l0 < max_l0:
                    wtex *= 0.5
                    l0 += 1
                if l0 >= max_l0:
                    l0 = max_l0 - 1
                    fl = 1.0
                else:
                    xf = max(wtex - 1.0, 0.0)
                    fl = xf * (1.3465 - 0.3465 * xf)
                tex = face_tex[obj, face]
                n0 = tex_size >> l0
                s = 1.0 / (1 << l0)
                # trilinear; a level whose weight is below 3 % is skipped (saves a quarter of the frame time)
                if fl < 0.03:
                    c = _bilinear(mip, mip_off[tex, l0], n0, pu * s, pv * s)
                elif fl > 0.97:
                    c = _bilinear(mip, mip_off[tex, l0 + 1], n0 >> 1, pu * s * 0.5, pv * s * 0.5)
                else:
                    c0 = _bilinear(mip, mip_off[tex, l0], n0, pu * s, pv * s)
                    c1 = _bilinear(mip, mip_off[tex, l0 + 1], n0 >> 1, pu * s * 0.5, pv * s * 0.5)
                    c = c0 * (1 - fl) + c1 * fl
                out[v, u] = c * face_params[obj, face, 3]


class StereoRenderer:
    def __init__(self, scene: Scene, cam0: CameraModel, cam1: CameraModel):
        self.scene = scene
        self.cams = [CameraRays(cam0), CameraRays(cam1)]

    def render(self, cam_index: int, R_w_c: np.ndarray, p_w_c: np.ndarray) -> np.ndarray:
        """Float32 radiance image in [0, 1] of camera cam_index at pose T_w_c."""
        cr = self.cams[cam_index]
        sc = self.scene
        out = np.empty((cr.cam.height, cr.cam.width), np.float32)
        _render_kernel(cr.rays, cr.foot, cr.tile_corners, TILE, np.ascontiguousarray(R_w_c, float),
                       np.ascontiguousarray(p_w_c, float), sc.boxes, sc.face_tex, sc.face_params, sc.mip_data,
                       sc.mip_offset, sc.n_levels, TEX_SIZE, out)
        return out
