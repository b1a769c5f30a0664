"""Built-in trajectories, so the simulator runs with no shared data at all.

Body axes follow the EuRoC VI-Sensor (body = IMU): body x points up when level, body z is the camera's forward
direction. A flying body's x axis follows the thrust direction (a_w - g_w), as a multicopter's does.
Rooms are about 8 x 8 x 3 m with the floor at z = 0; the built-ins stay >= 1.2 m from the walls.
"""
from __future__ import annotations

from typing import Callable

import numpy as np
from scipy.spatial.transform import Rotation

from ..errors import ToolError
from .trajectory import GRAVITY_W, PoseSamples

RATE_HZ = 200
FLOOR_HEIGHT_M = 0.15    # IMU height above the floor while resting on it


def _smoothstep(x):
    x = np.clip(x, 0.0, 1.0)
    return x ** 3 * (10 - 15 * x + 6 * x * x)


def _warp(tau, ramp_s):
    """Time warp s(tau): ds/dtau rises from 0 to 1 over ramp_s with a quintic smoothstep (C2 start from rest)."""
    tau = np.maximum(tau, 0.0)
    u = np.clip(tau / ramp_s, 0.0, 1.0)
    s_ramp = ramp_s * (u ** 6 - 3 * u ** 5 + 2.5 * u ** 4)
    return np.where(tau < ramp_s, s_ramp, 0.5 * ramp_s + (tau - ramp_s))


def _thrust_attitude(t, p, yaw) -> Rotation:
    """R_w_b with body x along the thrust (a_w - g_w) and body z towards the heading yaw."""
    dt = t[1] - t[0]
    a = np.gradient(np.gradient(p, dt, axis=0), dt, axis=0)
    x_b = a - GRAVITY_W
    x_b /= np.linalg.norm(x_b, axis=1, keepdims=True)
    h = np.stack([np.cos(yaw), np.sin(yaw), np.zeros_like(yaw)], axis=1)
    z_b = h - np.sum(h * x_b, axis=1, keepdims=True) * x_b
    z_b /= np.linalg.norm(z_b, axis=1, keepdims=True)
    y_b = np.cross(z_b, x_b)
    return Rotation.from_matrix(np.stack([x_b, y_b, z_b], axis=2))


# body axes -> world when level with heading 0: x_b up, z_b along world x, y_b = z_b x x_b
_LEVEL = np.array([[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]])


def hover_then_fly(t):
    """5 s resting on the floor, then 60 s of flight: figure-eights, climbs, a full yaw turn (<= 1.5 m/s)."""
    s = _warp(t - 5.0, 3.0)
    w = 2 * np.pi / 20.0
    x = 2.6 * np.sin(w * s)
    y = 1.75 * np.sin(2 * w * s)
    z = FLOOR_HEIGHT_M + 1.05 * _smoothstep(s / 4.0) + 0.55 * np.sin(2 * np.pi * s / 30.0) ** 2
    yaw = 0.9 * np.sin(2 * np.pi * s / 25.0) + 2 * np.pi * _smoothstep((s - 30.0) / 8.0)
    p = np.stack([x, y, z], axis=1)
    return p, _thrust_attitude(t, p, yaw)


HOVER_START_S, HOVER_END_S = 6.0, 36.0   # the hover of the built-in `hover` (wobble fully on from 7 s)


def hover(t):
    """2 s on the floor, take-off to 1.3 m, 30 s of hover with centimetre wobble (6-36 s), then 10 s of flight.

    The wobble is what a position-held multicopter shows: about 1 cm in x, y, z and 2 deg in yaw at incommensurate
    periods of 2-5 s, so the thrust direction (body x) and the gyro never rest together."""
    lift = _smoothstep((t - 2.0) / 4.0)
    fade = _smoothstep(t - HOVER_START_S)
    wob = np.stack([np.sin(2 * np.pi * t / 2.3), np.sin(2 * np.pi * t / 3.1 + 1.0),
                    np.sin(2 * np.pi * t / 4.7 + 2.0)], axis=1) * 0.01 * fade[:, None]
    s = _warp(t - HOVER_END_S, 2.0)
    w = 2 * np.pi / 16.0
    x = 1.8 * np.sin(w * s)
    y = 1.2 * np.sin(2 * w * s)
    z = FLOOR_HEIGHT_M + 1.15 * lift + 0.3 * np.sin(w * s) ** 2
    p = np.stack([x, y, z], axis=1) + wob
    yaw = np.radians(2.0) * np.sin(2 * np.pi * t / 3.7) * fade + 0.5 * np.sin(w * s)
    return p, _thrust_attitude(t, p, yaw)


def pure_rotation(t):
    """In place at 1.3 m: yaw and pitch oscillations (degenerate for monocular VIO), after 1 s at rest."""
    s = _warp(t - 1.0, 2.0)
    yaw = 1.2 * np.sin(2 * np.pi * s / 12.0) + 0.3 * np.sin(2 * np.pi * s / 5.0)
    pitch = 0.35 * np.sin(2 * np.pi * s / 7.0)
    p = np.tile([0.0, 0.0, 1.3], (len(t), 1))
    rz = Rotation.from_euler("z", yaw[:, None])
    ry = Rotation.from_euler("y", pitch[:, None])
    return p, rz * Rotation.from_matrix(_LEVEL) * ry


def fast(t):
    """Aggressive figure-eights: up to 2.5 m/s and about 200 deg/s, after 1 s at rest."""
    s = _warp(t - 1.0, 1.5)
    w = 2 * np.pi / 9.0
    x = 2.2 * np.sin(w * s)
    y = 1.38 * np.sin(2 * w * s)
    z = 1.3 + 0.35 * np.sin(2 * np.pi * s / 5.0)
    yaw = 0.95 * np.sin(2 * np.pi * s / 1.9) + 0.4 * np.sin(w * s)
    p = np.stack([x, y, z], axis=1)
    return p, _thrust_attitude(t, p, yaw)


SOAK_LOOP_START_S, SOAK_PERIOD_S = 10.0, 20.0   # `soak_loop` repeats exactly from here on, with this period


def soak_loop(t):
    """2 s on the floor, take-off, then a figure-eight with one period of 20 s (<= 0.9 m/s), exactly periodic from
    SOAK_LOOP_START_S on: `vins-tools soak` replays [10 s, 30 s) with shifted stamps for as long as it is asked to,
    so the replayed flight and IMU stay continuous at every seam."""
    s = _warp(t - 2.0, 2.0)  # s = t - 3 from t = 4 s on
    w = 2 * np.pi / SOAK_PERIOD_S
    x = 2.0 * np.sin(w * s)
    y = 1.3 * np.sin(2 * w * s)
    z = FLOOR_HEIGHT_M + 1.1 * _smoothstep(s / 4.0) + 0.3 * np.sin(w * s) ** 2
    yaw = 0.8 * np.sin(w * s)
    p = np.stack([x, y, z], axis=1)
    return p, _thrust_attitude(t, p, yaw)


def static(t):
    """Resting level on the floor, not moving (for Allan deviations of the simulated IMU)."""
    p = np.tile([0.0, 0.0, FLOOR_HEIGHT_M], (len(t), 1))
    return p, Rotation.from_matrix(np.tile(_LEVEL, (len(t), 1, 1)))


BUILTINS: dict[str, tuple[Callable, float]] = {
    "hover_then_fly": (hover_then_fly, 65.0),
    "hover": (hover, 46.0),
    "pure_rotation": (pure_rotation, 30.0),
    "fast": (fast, 30.0),
    # one second past the loop's end: the attitude's numerical derivative is one-sided at the last samples
    "soak_loop": (soak_loop, SOAK_LOOP_START_S + SOAK_PERIOD_S + 1.0),
    "static": (static, 300.0),
}

# Built-in stamps start here (a EuRoC-like epoch, so the ns stamps look like real ones).
BUILTIN_T0_NS = 1_600_000_000_000_000_000


def builtin_samples(name: str) -> PoseSamples:
    if name not in BUILTINS:
        raise ToolError(f"unknown built-in trajectory '{name}' (choose from {', '.join(BUILTINS)})")
    fn, length = BUILTINS[name]
    n = int(round(length * RATE_HZ)) + 1
    t = np.arange(n) / RATE_HZ
    p, rot = fn(t)
    t_ns = BUILTIN_T0_NS + np.arange(n, dtype=np.int64) * (1_000_000_000 // RATE_HZ)
    return PoseSamples(t_ns, p, rot.as_quat(), f"builtin:{name}")
