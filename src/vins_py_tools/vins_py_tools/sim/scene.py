"""Procedural scene: a textured room (walls, floor, ceiling) with boxes and pillars, deterministic from the seed.

Every object is an axis-aligned box; object 0 is the room, seen from inside. Each of an object's 6 faces
(index 2 * axis + side, side 1 = the max face) has a texture, an offset and a shade. Textures are "dead leaves" of
axis-aligned rectangles, sizes log-uniform over 4..128 texels, so corners exist at every scale; they tile
(wrap around) and carry a full mip pyramid for trilinear filtering in the renderer.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numba
import numpy as np

TEX_SIZE = 1024            # texels per side (power of two: wrap addressing with a mask)
TEXEL_M = 0.003            # 3 mm texels: a 3.07 m period, about one pixel at 1.4 m
N_TEXTURES = 6
ROOM_MIN_SIZE = (8.0, 8.0, 3.0)
WALL_MARGIN_M = 1.2        # free space between the trajectory and the walls
OBJECT_CLEARANCE_M = 0.6   # free space between the trajectory and boxes/pillars
LIGHT_DIR = np.array([0.35, 0.55, 0.76])  # fixed "sun" for per-face shading


@numba.njit(cache=True)
def _paint_rects(img, x0, y0, w, h, gray):
    n = img.shape[0]
    mask = n - 1
    for k in range(x0.shape[0]):
        g = gray[k]
        for dy in range(h[k]):
            row = (y0[k] + dy) & mask
            for dx in range(w[k]):
                img[row, (x0[k] + dx) & mask] = g


def make_texture(rng: np.random.Generator, size: int = TEX_SIZE) -> np.ndarray:
    """Dead-leaves texture in [0.08, 0.92] with a little fine grain; float32 (size, size)."""
    img = np.full((size, size), rng.uniform(0.3, 0.7), np.float32)
    # dead leaves: random order, log-uniform sizes, so the visible patches span every scale
    n = 9000
    sizes = np.exp(rng.uniform(np.log(4), np.log(128), n))
    aspect = np.exp(rng.uniform(-0.9, 0.9, n))
    w = np.maximum(3, sizes * aspect).astype(np.int64)
    h = np.maximum(3, sizes / aspect).astype(np.int64)
    x0 = rng.integers(0, size, n)
    y0 = rng.integers(0, size, n)
    gray = rng.uniform(0.08, 0.92, n).astype(np.float32)
    _paint_rects(img, x0, y0, w, h, gray)
    grain = rng.normal(0.0, 0.025, (size, size)).astype(np.float32)
    # 3-tap binomial blur with wrap, twice: grain at ~2 texels, no aliasing at level 0
    for _ in range(2):
        grain = 0.25 * (np.roll(grain, 1, 0) + np.roll(grain, -1, 0)) + 0.5 * grain
        grain = 0.25 * (np.roll(grain, 1, 1) + np.roll(grain, -1, 1)) + 0.5 * grain
    return np.clip(img + grain, 0.0, 1.0)


def build_mips(tex: np.ndarray) -> list[np.ndarray]:
    levels = [tex.astype(np.float32)]
    while levels[-1].shape[0] > 1:
        a = levels[-1]
        levels.append(0.25 * (a[0::2, 0::2] + a[1::2, 0::2] + a[0::2, 1::2] + a[1::2, 1::2]))
    return levels


@dataclass
class Scene:
    boxes: np.ndarray            # (n_obj, 6) xmin ymin zmin xmax ymax zmax; row 0 = room
    face_tex: np.ndarray         # (n_obj, 6) int64 texture index
    face_params: np.ndarray      # (n_obj, 6, 4) u offset [texels], v offset [texels], 1/texel [1/m], shade
    mip_data: np.ndarray         # float32 flat, all levels of all textures
    mip_offset: np.ndarray       # (n_tex, n_levels) int64 start of each level in mip_data
    n_levels: int
    kinds: list = field(default_factory=list)   # "room" | "box" | "pillar" | "mat" | "poster" ... per object
    layout: str = "procedural"                  # procedural | euroc (scene_euroc.py)
    texture_source: str = "procedural"          # where the textures came from

    def summary(self) -> dict:
        return {
            "room_min_m": [round(float(x), 4) for x in self.boxes[0, :3]],
            "room_max_m": [round(float(x), 4) for x in self.boxes[0, 3:]],
            "boxes": int(sum(k == "box" for k in self.kinds)),
            "pillars": int(sum(k == "pillar" for k in self.kinds)),
            "textures": int(self.mip_offset.shape[0]),
            "texture_size": TEX_SIZE,
            "texel_m": TEXEL_M,
            "layout": self.layout,
            "objects": {k: int(sum(x == k for x in self.kinds)) for k in sorted(set(self.kinds))},
            "texture_source": self.texture_source,
        }


def pack_textures(textures: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray, int]:
    pyramids = [build_mips(t) for t in textures]
    n_levels = len(pyramids[0])
    offsets = np.zeros((len(textures), n_levels), np.int64)
    chunks, pos = [], 0
    for i, pyr in enumerate(pyramids):
        for lv, a in enumerate(pyr):
            offsets[i, lv] = pos
            chunks.append(a.ravel())
            pos += a.size
    return np.concatenate(chunks).astype(np.float32), offsets, n_levels


def _face_shade(axis: int, side: int, albedo: float) -> float:
    normal = np.zeros(3)
    normal[axis] = 1.0 if side == 1 else -1.0
    return float(albedo * (0.55 + 0.45 * abs(float(normal @ LIGHT_DIR))))


def _box_distance(box: np.ndarray, pts: np.ndarray) -> float:
    d = np.maximum(np.maximum(box[:3] - pts, pts - box[3:]), 0.0)
    return float(np.min(np.linalg.norm(d, axis=1)))


def room_bounds(positions: np.ndarray, floor_z: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Room corners enclosing `positions` with WALL_MARGIN_M to spare, at least ROOM_MIN_SIZE."""
    lo = positions.min(axis=0)
    hi = positions.max(axis=0)
    centre = 0.5 * (lo + hi)
    rmin = np.minimum(lo - WALL_MARGIN_M, centre - 0.5 * np.array(ROOM_MIN_SIZE))
    rmax = np.maximum(hi + WALL_MARGIN_M, centre + 0.5 * np.array(ROOM_MIN_SIZE))
    rmin[2] = lo[2] - 0.15 if floor_z is None else floor_z
    rmax[2] = max(rmin[2] + ROOM_MIN_SIZE[2], hi[2] + 1.0)
    return rmin, rmax


def build_scene(positions: np.ndarray, seed: int, floor_z: float | None = None) -> Scene:
    """A room enclosing `positions` (body positions along the trajectory) with boxes and pillars around it."""
    rng = np.random.default_rng([seed, 7])
    rmin, rmax = room_bounds(positions, floor_z)
    boxes = [np.r_[rmin, rmax]]
    kinds = ["room"]
    pts = positions[:: max(1, len(positions) // 4000)]
    size = rmax - rmin

    def try_place(kind: str, attempts: int) -> None:
        for _ in range(attempts):
            if kind == "pillar":
                w = rng.uniform(0.25, 0.5, 2)
                xy = rmin[:2] + w / 2 + rng.uniform(0, 1, 2) * (size[:2] - w)
                box = np.r_[xy - w / 2, rmin[2], xy + w / 2, rmax[2]]
            else:
                w = rng.uniform(0.3, 1.3, 3)
                w[2] = rng.uniform(0.25, min(1.6, size[2] - 0.2))
                xy = rmin[:2] + w[:2] / 2 + rng.uniform(0, 1, 2) * (size[:2] - w[:2])
                z0 = rmin[2] if rng.uniform() < 0.75 else rmin[2] + rng.uniform(0.3, size[2] - w[2] - 0.1)
                box = np.r_[xy - w[:2] / 2, z0, xy + w[:2] / 2, z0 + w[2]]
            if _box_distance(box, pts) > OBJECT_CLEARANCE_M:
                boxes.append(box)
                kinds.append(kind)
                return

    for _ in range(5):
        try_place("pillar", 40)
    for _ in range(18):
        try_place("box", 40)

    textures = [make_texture(np.random.default_rng([seed, 11, i])) for i in range(N_TEXTURES)]
    mip_data, mip_offset, n_levels = pack_textures(textures)
    n = len(boxes)
    face_tex = rng.integers(0, N_TEXTURES, (n, 6)).astype(np.int64)
    params = np.zeros((n, 6, 4))
    for i in range(n):
        albedo = 1.0 if i == 0 else rng.uniform(0.65, 1.0)
        for f in range(6):
            params[i, f, 0:2] = rng.uniform(0, TEX_SIZE, 2)
            # texel scale varies a little per face so no two faces repeat the same pattern size
            params[i, f, 2] = 1.0 / (TEXEL_M * rng.uniform(0.8, 1.25))
            if i == 0 and f == 4:
                params[i, f, 2] *= 2.0   # finer floor: seen from close by while resting on it
            params[i, f, 3] = _face_shade(f // 2, f % 2, albedo)
    return Scene(np.array(boxes), face_tex, params, mip_data, mip_offset, n_levels, kinds)
