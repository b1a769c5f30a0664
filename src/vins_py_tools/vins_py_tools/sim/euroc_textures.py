"""Texture mosaics cut from the real EuRoC frames in $VINS_SHARED_DATA (never committed; read at run time).

Frames: euroc_micro/mav0/cam0/data/*.png (V1_01) and euroc_v101_moving10/cam0/*.jpg. Each frame is cut into
128 x 128 windows (stride 64); the textured quarter of them (mean squared gradient, so mats, tape, posters and
the checkerboard rather than mattresses or windows) are shuffled, flipped and tiled 8 x 8 into 1024-texel
mosaics. Returns None when the frames are absent (the scene then uses procedural textures).
"""
from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from ..paths import shared_data_dir
from .scene import TEX_SIZE

PATCH = 128
FRAME_GLOBS = (("euroc_micro/mav0/cam0/data", "*.png"), ("euroc_v101_moving10/cam0", "*.jpg"))


def frame_files(data: Path | None = None) -> list[Path]:
    data = data or shared_data_dir()
    return [f for d, pattern in FRAME_GLOBS for f in sorted((data / d).glob(pattern))]


def textured_patches(files: list[Path]) -> np.ndarray:
    patches, energy = [], []
    for f in files:
        img = cv2.imread(str(f), cv2.IMREAD_GRAYSCALE)
        if img is None:
            continue
        g = img.astype(np.float32) / 255.0
        gx, gy = np.diff(g, axis=1)[:-1], np.diff(g, axis=0)[:, :-1]
        e = gx * gx + gy * gy
        for y in range(0, g.shape[0] - PATCH + 1, 64):
            for x in range(0, g.shape[1] - PATCH + 1, 64):
                p = g[y:y + PATCH, x:x + PATCH]
                if p.max() > 0.97:   # a window or lamp in the patch: not a surface texture
                    continue
                patches.append(p)
                energy.append(float(e[y:y + PATCH - 1, x:x + PATCH - 1].mean()))
    if not patches:
        return np.zeros((0, PATCH, PATCH), np.float32)
    keep = np.argsort(energy)[::-1][: max(1, len(patches) // 4)]
    return np.stack([patches[i] for i in keep])


def frame_mosaics(n: int, seed: int, data: Path | None = None) -> tuple[list[np.ndarray] | None, str]:
    files = frame_files(data)
    patches = textured_patches(files) if files else np.zeros((0, PATCH, PATCH), np.float32)
    if len(patches) < 16:
        return None, "procedural (no EuRoC frames in the shared data)"
    rng = np.random.default_rng([seed, 19])
    k = TEX_SIZE // PATCH
    out = []
    for _ in range(n):
        tex = np.empty((TEX_SIZE, TEX_SIZE), np.float32)
        for i in range(k * k):
            p = patches[rng.integers(len(patches))]
            p = p[::-1] if rng.uniform() < 0.5 else p
            p = p[:, ::-1] if rng.uniform() < 0.5 else p
            tex[(i // k) * PATCH:(i // k + 1) * PATCH, (i % k) * PATCH:(i % k + 1) * PATCH] = p
        out.append(tex)
    names = [d.split("/")[0] for d, pattern in FRAME_GLOBS if any((data or shared_data_dir()).joinpath(d).glob(pattern))]
    return out, f"EuRoC frames ({len(files)} files from {', '.join(names)}, {len(patches)} textured patches)"
