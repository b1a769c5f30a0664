"""EuRoC-like room (`--scene euroc`): mostly blank walls and floor, textured floor mats and tape, posters,
bright windows and low-texture clutter, laid out along the trajectory.

The Vicon rooms of EuRoC V1/V2 are lined with gray mattresses; the texture a tracker finds sits on the play mats
and tape on the floor, a few posters and the clutter along the walls. Mats, posters and some clutter faces use
mosaics cut from the real EuRoC frames in $VINS_SHARED_DATA (euroc_textures.py), read at run time; without the
data they fall back to procedural dead-leaves textures. Same box-only geometry as scene.py (renderer unchanged).
"""
from __future__ import annotations

import numpy as np

from .euroc_textures import frame_mosaics
from .scene import (OBJECT_CLEARANCE_M, TEX_SIZE, TEXEL_M, Scene, _box_distance, _face_shade, make_texture,
                    pack_textures, room_bounds)

WALL, FLOOR, BRIGHT, TAPE, PLAIN = 0, 1, 2, 3, 4   # texture indices; real-frame mosaics follow
N_MOSAICS = 4


def _smooth_grain(rng: np.random.Generator, size: int, sigma: float, passes: int) -> np.ndarray:
    g = rng.normal(0.0, sigma, (size, size)).astype(np.float32)
    for _ in range(passes):   # binomial blur with wrap: grain a few texels across
        g = 0.25 * (np.roll(g, 1, 0) + np.roll(g, -1, 0)) + 0.5 * g
        g = 0.25 * (np.roll(g, 1, 1) + np.roll(g, -1, 1)) + 0.5 * g
    return g


def mattress_texture(rng: np.random.Generator, size: int = TEX_SIZE) -> np.ndarray:
    """Gray panels 256 texels (0.77 m) wide with soft cushion shading, dim seams and faint grain."""
    x = (np.arange(size) % 256) / 256.0
    bump = 0.04 * np.cos(2 * np.pi * (x - 0.5))
    panel = rng.uniform(-0.03, 0.03, size // 256 + 1)[np.arange(size) // 256]
    img = 0.5 + (bump + panel)[None, :] + 0.5 * (bump + panel)[:, None]
    seam = (np.arange(size) % 256) < 3
    img[:, seam] -= 0.08
    img[seam, :] -= 0.05
    stripes = 0.03 * np.sin(2 * np.pi * np.arange(size) / 16.0)   # quilting, 5 cm
    img = img + stripes[:, None]
    return np.clip(img + _smooth_grain(rng, size, 0.16, 1), 0.0, 1.0).astype(np.float32)


def tape_texture(rng: np.random.Generator, size: int = TEX_SIZE) -> np.ndarray:
    """Black tape with white marks (the strips on the EuRoC floor)."""
    img = np.full((size, size), 0.08, np.float32)
    for _ in range(900):
        w, h = rng.integers(6, 20, 2)
        x, y = rng.integers(0, size, 2)
        img[y:y + h, x:x + w] = rng.uniform(0.75, 0.95)
    return img


def _textures(seed: int) -> tuple[list[np.ndarray], str]:
    rng = np.random.default_rng([seed, 13])
    base = [mattress_texture(rng),
            np.clip(0.42 + _smooth_grain(rng, TEX_SIZE, 0.14, 1), 0, 1),       # carpet
            np.clip(0.95 + _smooth_grain(rng, TEX_SIZE, 0.005, 2), 0, 1),      # ceiling lights / windows
            tape_texture(rng),
            np.clip(0.55 + _smooth_grain(rng, TEX_SIZE, 0.015, 2), 0, 1)]      # plain cabinet
    mosaics, source = frame_mosaics(N_MOSAICS, seed)
    if mosaics is None:
        mosaics = [make_texture(np.random.default_rng([seed, 11, i])) for i in range(N_MOSAICS)]
    return base + mosaics, source


def _density(rmin, rmax) -> float:
    """Item counts are per 8 x 8 m room (the EuRoC Vicon room); larger rooms get proportionally more."""
    return max(1.0, float(np.prod(rmax[:2] - rmin[:2])) / 64.0)


def _floor_items(rng, rmin, rmax, pts, floor_z):
    """Mats under the flown path (their centres on the path's floor projection) and tape strips across them."""
    items = []
    for _ in range(int(10 * _density(rmin, rmax))):
        c = pts[rng.integers(len(pts)), :2] + rng.normal(0.0, 0.6, 2)
        half = 0.5 * rng.uniform([0.9, 0.7], [1.8, 1.3])
        if rng.uniform() < 0.5:
            half = half[::-1]
        lo, hi = np.maximum(c - half, rmin[:2] + 0.05), np.minimum(c + half, rmax[:2] - 0.05)
        if np.all(hi > lo):
            items.append(("mat", np.r_[lo, floor_z, hi, floor_z + 0.008], 5 + rng.integers(N_MOSAICS)))
    for _ in range(int(8 * _density(rmin, rmax))):
        c = pts[rng.integers(len(pts)), :2] + rng.normal(0.0, 0.6, 2)
        half = np.array([rng.uniform(0.7, 1.6), 0.03])
        if rng.uniform() < 0.5:
            half = half[::-1]
        lo, hi = np.maximum(c - half, rmin[:2] + 0.05), np.minimum(c + half, rmax[:2] - 0.05)
        if np.all(hi > lo):
            items.append(("tape", np.r_[lo, floor_z, hi, floor_z + 0.012], TAPE))
    return items


def _wall_items(rng, rmin, rmax):
    """Posters (real-frame mosaics) and bright windows, 1 cm proud of the walls."""
    items = []
    for kind, n in (("poster", 10), ("window", 2)):
        for _ in range(int(n * np.sqrt(_density(rmin, rmax)))):   # wall length grows as the square root
            axis, side = rng.integers(2), rng.integers(2)
            along = 1 - axis
            w = rng.uniform(0.5, 1.1) if kind == "poster" else rng.uniform(1.0, 2.0)
            h = rng.uniform(0.5, 1.0) if kind == "poster" else rng.uniform(0.8, 1.2)
            c = rng.uniform(rmin[along] + w, rmax[along] - w)
            z0 = rmin[2] + (rng.uniform(0.6, 1.5) if kind == "poster" else rmax[2] - rmin[2] - h - 0.2)
            lo, hi = np.zeros(3), np.zeros(3)
            wall = rmax[axis] if side else rmin[axis]
            lo[axis], hi[axis] = sorted((wall, wall + (-0.01 if side else 0.01)))
            lo[along], hi[along] = c - w / 2, c + w / 2
            lo[2], hi[2] = z0, z0 + h
            items.append((kind, np.r_[lo, hi], 5 + rng.integers(N_MOSAICS) if kind == "poster" else BRIGHT))
    return items


def _clutter(rng, rmin, rmax, pts):
    """Cabinets and boxes along the walls, clear of the path; mostly plain, a quarter with a real texture."""
    items = []
    size = rmax - rmin
    for _ in range(int(10 * np.sqrt(_density(rmin, rmax)))):
        for _ in range(40):
            w = rng.uniform([0.4, 0.4, 0.3], [1.4, 1.0, 1.8])
            xy = rmin[:2] + w[:2] / 2 + rng.uniform(0, 1, 2) * (size[:2] - w[:2])
            box = np.r_[xy - w[:2] / 2, rmin[2], xy + w[:2] / 2, rmin[2] + w[2]]
            if _box_distance(box, pts) > OBJECT_CLEARANCE_M:
                tex = 5 + rng.integers(N_MOSAICS) if rng.uniform() < 0.5 else PLAIN
                items.append(("clutter", box, tex))
                break
    return items


def build_euroc_scene(positions: np.ndarray, seed: int, floor_z: float | None = None) -> Scene:
    rng = np.random.default_rng([seed, 17])
    rmin, rmax = room_bounds(positions, floor_z)
    pts = positions[:: max(1, len(positions) // 4000)]
    textures, source = _textures(seed)
    items = _floor_items(rng, rmin, rmax, pts, rmin[2]) + _wall_items(rng, rmin, rmax) + _clutter(rng, rmin, rmax, pts)
    boxes = [np.r_[rmin, rmax]] + [b for _, b, _ in items]
    kinds = ["room"] + [k for k, _, _ in items]
    face_tex = np.zeros((len(boxes), 6), np.int64)
    face_tex[0] = [WALL, WALL, WALL, WALL, FLOOR, BRIGHT]
    params = np.zeros((len(boxes), 6, 4))
    for i in range(len(boxes)):
        if i > 0:
            face_tex[i] = items[i - 1][2]
        albedo = {"room": 1.0, "window": 2.5}.get(kinds[i], rng.uniform(0.75, 1.0))
        for f in range(6):
            params[i, f, 0:2] = rng.uniform(0, TEX_SIZE, 2)
            params[i, f, 2] = 1.0 / (TEXEL_M * rng.uniform(0.8, 1.25))
            params[i, f, 3] = _face_shade(f // 2, f % 2, albedo)
        if i == 0:
            params[0, 5, 3] = 1.1    # ceiling lights: close to saturation, blank as in EuRoC
    mip_data, mip_offset, n_levels = pack_textures(textures)
    return Scene(np.array(boxes), face_tex, params, mip_data, mip_offset, n_levels, kinds, "euroc", source)
