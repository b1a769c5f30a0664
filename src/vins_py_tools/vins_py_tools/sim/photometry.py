"""Camera photometry of the realistic preset: auto-exposure, vignetting, dark stretches, shot noise.

Image formation per pixel (radiance I in [0, 1] from the ray-caster):
  gray = round(255 * g_cam * E(t) * L(t) * V(u, v) * I + offset_cam + n),  n ~ N(0, a^2 (sigma_r^2 + k^2 gray))
with E the auto-exposure factor (exposure time up to EXPOSURE_HEADROOM x the base, then analog gain a), L the
scene illumination (1, or dark_level inside a dark stretch), V the vignetting, clipped to 0..255 (8 bit).
The auto-exposure is a first-order controller on the previous frame's mean gray (the VI-Sensor's AE lags too).
"""
from __future__ import annotations

import numpy as np

AE_MIN, AE_MAX = 0.25, 2.5      # exposure factor range: dark stretches stay dark (MH_04/05)
EXPOSURE_HEADROOM = 2.0         # exposure time grows up to 2x the base; beyond, analog gain (noise grows)
DARK_LENGTH_S = (3.0, 6.0)      # length of one dark stretch
DARK_RAMP_S = 0.6               # lights dim and come back over this


def vignetting_map(width: int, height: int, cx: float, cy: float, strength: float) -> np.ndarray:
    """V = 1 - strength * (r / r_corner)^2, so the farthest corner keeps 1 - strength of the centre's light."""
    u, v = np.meshgrid(np.arange(width, dtype=np.float64), np.arange(height, dtype=np.float64))
    r2 = (u - cx) ** 2 + (v - cy) ** 2
    r2_corner = max((x - cx) ** 2 + (y - cy) ** 2 for x in (0, width - 1) for y in (0, height - 1))
    return (1.0 - strength * r2 / r2_corner).astype(np.float32)


def dark_schedule(t_span: float, fraction: float, rng: np.random.Generator) -> list[tuple[float, float]]:
    """Non-overlapping [start, end) stretches covering about `fraction` of [0, t_span] (none before 2 s)."""
    if fraction <= 0 or t_span < 2.0 + DARK_LENGTH_S[0]:
        return []
    n = max(1, int(round(fraction * t_span / np.mean(DARK_LENGTH_S))))
    out: list[tuple[float, float]] = []
    for _ in range(50 * n):
        if len(out) == n:
            break
        length = rng.uniform(*DARK_LENGTH_S)
        start = rng.uniform(2.0, max(2.0, t_span - length))
        if all(start > e + 1.0 or start + length < s - 1.0 for s, e in out):
            out.append((start, start + length))
    return sorted(out)


def illumination(t: float, stretches: list[tuple[float, float]], level: float) -> float:
    """Scene light at t: 1 outside stretches, `level` inside, smoothstep ramps of DARK_RAMP_S."""
    dim = 0.0
    for s, e in stretches:
        x = min((t - s) / DARK_RAMP_S, (e - t) / DARK_RAMP_S, 1.0)
        if x > 0:
            dim = max(dim, x * x * (3 - 2 * x))
    return 1.0 - (1.0 - level) * dim


class Photometry:
    """Per-frame exposure state of the stereo head (one auto-exposure for both cameras, as on the VI-Sensor)."""

    def __init__(self, opts, cams, t_span: float):
        self.opts = opts
        self.active = (opts.auto_exposure > 0 or opts.vignetting > 0 or opts.dark_stretches > 0
                       or opts.shot_noise > 0)
        self.vmaps = [vignetting_map(c.width, c.height, c.cx, c.cy, opts.vignetting) for c in cams]
        self.stretches = dark_schedule(t_span, opts.dark_stretches, np.random.default_rng([opts.seed, 51]))
        self.ae = None               # exposure factor E; set from the first frame (a converged start)
        self.t_last = None
        self.log: list[tuple[float, float, float]] = []   # (t, E, L) per frame, for the manifest

    def exposure_ms(self) -> float:
        e = 1.0 if self.ae is None else self.ae
        return self.opts.exposure_ms * min(e, EXPOSURE_HEADROOM)

    def frame_factors(self, t: float, mean_radiance: float) -> tuple[float, float, float]:
        """(exposure factor E, illumination L, analog gain a) for the frame at t; updates the AE state after."""
        o = self.opts
        light = illumination(t, self.stretches, o.dark_level)
        if o.auto_exposure <= 0:
            return 1.0, light, 1.0
        seen = max(mean_radiance * light * 255.0, 1e-3)
        wanted = float(np.clip(o.auto_exposure / seen, AE_MIN, AE_MAX))
        if self.ae is None:
            self.ae = wanted
        e = self.ae
        # first-order response to what this frame showed; applies from the next frame on
        alpha = 1.0 - np.exp(-(t - self.t_last) / o.ae_tau_s) if self.t_last is not None else 1.0
        self.ae = float(np.exp(np.log(e) + alpha * (np.log(wanted) - np.log(e))))
        self.t_last = t
        return e, light, max(1.0, e / EXPOSURE_HEADROOM)

    def summary(self) -> dict:
        return {"dark_stretches_s": [[round(s, 3), round(e, 3)] for s, e in self.stretches],
                "exposure_factor": ([round(min(x[1] for x in self.log), 4), round(max(x[1] for x in self.log), 4)]
                                    if self.log else None),
                "model": "gray = 255 g E L V I + offset + N(0, a^2 (sigma^2 + k^2 gray)), 8-bit"}
