"""IMU streams for the simulator: synthesized from the spline (with EuRoC-like noise) or the recorded imu0.

Discrete noise model (Kalibr/EuRoC convention, the same densities the estimator uses):
  white noise       n_k ~ N(0, sigma_n^2 / dt)
  bias random walk  b_{k+1} = b_k + sigma_w * sqrt(dt) * N(0, 1)
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.signal import lfilter

from ..errors import ToolError
from .trajectory import SplineTrajectory

INITIAL_GYRO_BIAS_SIGMA = 0.01    # rad/s per axis, of the order of the ADIS16448's turn-on bias in EuRoC
INITIAL_ACC_BIAS_SIGMA = 0.05     # m/s^2 per axis


@dataclass
class ImuNoise:
    acc_n: float
    gyr_n: float
    acc_w: float
    gyr_w: float
    rate_hz: float = 200.0


@dataclass
class ImuStream:
    t_ns: np.ndarray          # int64
    gyr: np.ndarray           # (N, 3) rad/s
    acc: np.ndarray           # (N, 3) m/s^2
    b_g: np.ndarray           # (N, 3) true gyro bias (NaN when unknown, real IMU)
    b_a: np.ndarray           # (N, 3) true accelerometer bias


def synthesize(traj: SplineTrajectory, t_ns: np.ndarray, noise: ImuNoise, rng: np.random.Generator | None,
               noise_free: bool = False) -> ImuStream:
    """gyro = w_b + b_g + n_g, acc = R_w_b^T (a_w - g_w) + b_a + n_a at the given stamps."""
    t = (t_ns - traj.t0_ns).astype(np.float64) * 1e-9
    w = traj.gyro(t)
    f = traj.specific_force(t)
    n = len(t)
    if noise_free:
        zero = np.zeros((n, 3))
        return ImuStream(t_ns, w, f, zero, zero.copy())
    if rng is None:
        raise ValueError("a noisy IMU needs a random generator")
    dt = 1.0 / noise.rate_hz
    bg0 = rng.normal(0.0, INITIAL_GYRO_BIAS_SIGMA, 3)
    ba0 = rng.normal(0.0, INITIAL_ACC_BIAS_SIGMA, 3)
    steps = rng.normal(size=(4, n, 3))
    walk_g = np.cumsum(steps[0] * noise.gyr_w * np.sqrt(dt), axis=0)
    walk_a = np.cumsum(steps[1] * noise.acc_w * np.sqrt(dt), axis=0)
    walk_g -= walk_g[0]
    walk_a -= walk_a[0]
    b_g = bg0 + walk_g
    b_a = ba0 + walk_a
    gyr = w + b_g + steps[2] * noise.gyr_n / np.sqrt(dt)
    acc = f + b_a + steps[3] * noise.acc_n / np.sqrt(dt)
    return ImuStream(t_ns, gyr, acc, b_g, b_a)


def load_real_imu(path: str | Path, t_begin_ns: int, t_end_ns: int) -> ImuStream:
    """Rows of an EuRoC imu0/data.csv within [t_begin, t_end], on the ground truth's (shared) time base."""
    path = Path(path)
    if not path.is_file():
        raise ToolError(f"{path}: real IMU file not found")
    rows, lines = [], []
    with path.open() as fh:
        for lineno, raw in enumerate(fh, start=1):
            s = raw.strip()
            if not s or s.startswith("#"):
                continue
            parts = s.split(",")
            if len(parts) != 7:
                raise ToolError(f"{path}:{lineno}: expected 7 columns (t, w_xyz, a_xyz), got {len(parts)}")
            try:
                rows.append([int(parts[0])] + [float(x) for x in parts[1:]])
            except ValueError as exc:
                raise ToolError(f"{path}:{lineno}: cannot parse row: {exc}") from None
            lines.append(lineno)
    if not rows:
        raise ToolError(f"{path}: no IMU rows")
    t = np.array([r[0] for r in rows], dtype=np.int64)
    v = np.array([r[1:] for r in rows], dtype=float)
    dt = np.diff(t)
    bad = np.nonzero(dt <= 0)[0]
    if bad.size:
        i = int(bad[0]) + 1
        raise ToolError(f"{path}:{lines[i]}: {'duplicate' if dt[bad[0]] == 0 else 'unsorted'} timestamp {t[i]}")
    if t[0] > t_begin_ns or t[-1] < t_end_ns:
        raise ToolError(f"{path}: IMU covers {t[0]} .. {t[-1]} ns but the sequence needs {t_begin_ns} .. {t_end_ns}"
                        f" (line {lines[-1]} is the last)")
    keep = (t >= t_begin_ns) & (t <= t_end_ns)
    kt = t[keep]
    gaps = np.nonzero(np.diff(kt) > 50_000_000)[0]
    if gaps.size:
        i = int(np.nonzero(keep)[0][gaps[0] + 1])
        raise ToolError(f"{path}:{lines[i]}: IMU gap over 50 ms before this row")
    nan = np.full((int(keep.sum()), 3), np.nan)
    return ImuStream(kt, v[keep, 0:3], v[keep, 3:6], nan, nan.copy())


@dataclass
class ImuErrors:
    """What the realistic preset adds to a synthetic IMU beyond the estimator's model (presets.py: units)."""
    gyr_bias_instability: float = 0.0
    acc_bias_instability: float = 0.0
    bias_tau_s: float = 100.0
    scale_ppm: float = 0.0
    misalign_mrad: float = 0.0
    vibration_acc: float = 0.0
    vibration_gyr: float = 0.0
    rotor_hz: tuple = ()

    @property
    def active(self) -> bool:
        return any(v > 0 for v in (self.gyr_bias_instability, self.acc_bias_instability, self.scale_ppm,
                                   self.misalign_mrad, self.vibration_acc, self.vibration_gyr))


def gauss_markov(n: int, sigma: float, tau_s: float, dt: float, rng: np.random.Generator) -> np.ndarray:
    """First-order Gauss-Markov (bias instability), stationary from the start: b_{k+1} = phi b_k + w_k,
    phi = exp(-dt / tau), Var(w) = sigma^2 (1 - phi^2)."""
    phi = np.exp(-dt / tau_s)
    drive = rng.normal(size=(n, 3)) * sigma * np.sqrt(1.0 - phi * phi)
    drive[0] = rng.normal(size=3) * sigma
    return lfilter([1.0], [1.0, -phi], drive, axis=0)


def sensor_matrix(scale_ppm: float, misalign_mrad: float, rng: np.random.Generator) -> np.ndarray:
    """M = I + diag(s) + off-diagonal misalignment: measured = M * true (non-orthogonal, unscaled axes)."""
    m = np.eye(3) + np.diag(rng.normal(0.0, scale_ppm * 1e-6, 3))
    off = rng.normal(0.0, misalign_mrad * 1e-3, (3, 3))
    return m + off - np.diag(np.diag(off))


def vibration(t: np.ndarray, airborne: np.ndarray, amplitude: float, rotor_hz, rng: np.random.Generator):
    """Rotor vibration: one sinusoid per rotor frequency and axis, frequency wandering +-2 %, random phase; sampled
    at the IMU stamps (so the 87-121 Hz lines alias below 100 Hz, as an unfiltered 200 Hz IMU shows them)."""
    out = np.zeros((len(t), 3))
    if amplitude <= 0:
        return out
    for f in rotor_hz:
        period = rng.uniform(3.0, 8.0)
        wander = 0.02 * f * period / (2 * np.pi) * (1.0 - np.cos(2 * np.pi * t / period))
        phase = 2 * np.pi * (f * t + wander)
        weights = rng.uniform(0.5, 1.0, 3) * amplitude / np.sqrt(len(rotor_hz))
        out += weights * np.sin(phase[:, None] + rng.uniform(0, 2 * np.pi, 3))
    return out * airborne[:, None]


def add_errors(imu: ImuStream, traj: SplineTrajectory, err: ImuErrors, rate_hz: float,
               rng: np.random.Generator) -> dict:
    """Bias instability, scale/misalignment and vibration on top of `synthesize` (in place); returns the true
    sensor matrices for the manifest. The ground-truth bias columns include the Gauss-Markov part."""
    t = (imu.t_ns - traj.t0_ns).astype(np.float64) * 1e-9
    n, dt = len(t), 1.0 / rate_hz
    w, f = traj.gyro(t), traj.specific_force(t)
    M_g = sensor_matrix(err.scale_ppm, err.misalign_mrad, rng)
    M_a = sensor_matrix(err.scale_ppm, err.misalign_mrad, rng)
    imu.gyr += w @ (M_g - np.eye(3)).T
    imu.acc += f @ (M_a - np.eye(3)).T
    for sigma, meas, bias in ((err.gyr_bias_instability, imu.gyr, imu.b_g),
                              (err.acc_bias_instability, imu.acc, imu.b_a)):
        if sigma > 0:
            gm = gauss_markov(n, sigma, err.bias_tau_s, dt, rng)
            meas += gm
            bias += gm
    # airborne: more than 5 cm above the lowest point of the segment (rotors idle while resting on the floor)
    z = traj.position(t)[:, 2]
    x = np.clip((z - z.min() - 0.05) / 0.1, 0.0, 1.0)
    airborne = x * x * (3 - 2 * x)
    imu.gyr += vibration(t, airborne, err.vibration_gyr, err.rotor_hz, rng)
    imu.acc += vibration(t, airborne, err.vibration_acc, err.rotor_hz, rng)
    return {"M_gyro": np.round(M_g, 8).tolist(), "M_acc": np.round(M_a, 8).tolist(),
            "airborne_share": round(float(airborne.mean()), 4), "rotor_hz": list(err.rotor_hz)}
