"""Ground-truth loading and the continuous-time trajectory the simulator renders and differentiates.

Position: least-squares quintic B-spline (C4, so the specific force is smooth); rotation: scipy's RotationSpline
through knot orientations (cubic in rotation-vector increments on SO(3), continuous angular rate and acceleration).
Body = IMU frame; world z up, gravity 9.81 m/s^2 along -z.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.interpolate import make_lsq_spline
from scipy.spatial.transform import Rotation, RotationSpline

from ..errors import ToolError

MAX_GAP_NS = 50_500_000      # "gaps over 50 ms"; 0.5 ms slack for the µs jitter of 20 Hz EuRoC stamps
QUAT_NORM_TOL = 1e-3         # files print 6 decimals; a non-unit quaternion is a corrupted row
GRAVITY_W = np.array([0.0, 0.0, -9.81])


@dataclass
class PoseSamples:
    """Timestamped poses T_w_b as read from a file or made by a built-in."""
    t_ns: np.ndarray                  # int64, strictly increasing
    p: np.ndarray                     # (N, 3) p_w_b
    q_xyzw: np.ndarray                # (N, 4) q_w_b, Hamilton, scipy order
    source: str                       # file path or "builtin:NAME"
    lines: np.ndarray | None = None   # 1-based file line of each row, for error messages
    bias: np.ndarray | None = None    # (N, 6) b_w, b_a columns of an EuRoC csv, if present
    fmt: str = "builtin"


def _parse_tum_stamp(text: str) -> int:
    """Seconds with decimals -> int ns, exactly (float would lose ~100 ns at 1.4e9 s)."""
    whole, _, frac = text.partition(".")
    frac = (frac + "000000000")[:9]
    return int(whole) * 1_000_000_000 + int(frac)


def load_groundtruth(path: str | Path) -> PoseSamples:
    """EuRoC csv (ns, p, q w-first, [v, b_w, b_a]) or TUM (s, p, q w-last); format from the separators."""
    path = Path(path)
    if not path.is_file():
        raise ToolError(f"{path}: trajectory file not found")
    t, p, q, lines, bias = [], [], [], [], []
    fmt = None
    with path.open() as fh:
        for lineno, raw in enumerate(fh, start=1):
            s = raw.strip()
            if not s or s.startswith("#") or s.startswith("%"):
                continue
            is_csv = "," in s
            if fmt is None:
                fmt = "euroc" if is_csv else "tum"
            fields = [f for f in (s.split(",") if is_csv else s.split())]
            try:
                if fmt == "euroc":
                    if len(fields) < 8:
                        raise ValueError(f"expected at least 8 columns, got {len(fields)}")
                    t.append(int(fields[0]))
                    vals = [float(x) for x in fields[1:]]
                    p.append(vals[0:3])
                    q.append([vals[4], vals[5], vals[6], vals[3]])  # w-first -> xyzw
                    bias.append(vals[10:16] if len(vals) >= 16 else [np.nan] * 6)
                else:
                    if len(fields) != 8:
                        raise ValueError(f"expected 8 columns (t tx ty tz qx qy qz qw), got {len(fields)}")
                    t.append(_parse_tum_stamp(fields[0]))
                    vals = [float(x) for x in fields[1:]]
                    p.append(vals[0:3])
                    q.append(vals[3:7])
                    bias.append([np.nan] * 6)
            except ValueError as exc:
                raise ToolError(f"{path}:{lineno}: cannot parse row: {exc}") from None
            lines.append(lineno)
    if len(t) < 10:
        raise ToolError(f"{path}: only {len(t)} pose rows; need at least 10")
    b = np.array(bias, dtype=float)
    samples = PoseSamples(np.array(t, dtype=np.int64), np.array(p, float), np.array(q, float), str(path),
                          np.array(lines), None if np.isnan(b).all() else b, fmt or "tum")
    validate_samples(samples)
    return samples


def validate_samples(s: PoseSamples) -> None:
    """Sorted, unique, gap-free stamps and unit quaternions; errors name the file and line."""
    def where(i: int) -> str:
        return f"{s.source}:{s.lines[i]}" if s.lines is not None else f"{s.source} (row {i})"

    dt = np.diff(s.t_ns)
    bad = np.nonzero(dt <= 0)[0]
    if bad.size:
        i = int(bad[0]) + 1
        kind = "duplicate" if dt[bad[0]] == 0 else "unsorted (earlier than the previous row)"
        raise ToolError(f"{where(i)}: {kind} timestamp {s.t_ns[i]}")
    gap = np.nonzero(dt > MAX_GAP_NS)[0]
    if gap.size:
        i = int(gap[0]) + 1
        raise ToolError(f"{where(i)}: gap of {dt[gap[0]] / 1e6:.1f} ms before this row (limit 50 ms)")
    norms = np.linalg.norm(s.q_xyzw, axis=1)
    badq = np.nonzero(np.abs(norms - 1.0) > QUAT_NORM_TOL)[0]
    if badq.size:
        i = int(badq[0])
        raise ToolError(f"{where(i)}: non-unit quaternion (norm {norms[i]:.6f})")
    if not np.all(np.isfinite(s.p)):
        i = int(np.nonzero(~np.isfinite(s.p).all(axis=1))[0][0])
        raise ToolError(f"{where(i)}: non-finite position")


def select_segment(s: PoseSamples, start_s: float, duration_s: float | None, pad_s: float = 1.0
                   ) -> tuple[PoseSamples, int, int]:
    """Rows covering [first + start, first + start + duration] plus padding for the spline ends.

    Returns (rows, t_begin_ns, t_end_ns). A segment past the file's end is an error naming the last line."""
    if start_s < 0:
        raise ToolError(f"--start must be >= 0, got {start_s}")
    t_begin = int(s.t_ns[0] + round(start_s * 1e9))
    last = f"{s.source}:{s.lines[-1]}" if s.lines is not None else s.source
    if duration_s is None:
        t_end = int(s.t_ns[-1])
    else:
        if duration_s <= 0:
            raise ToolError(f"--duration must be > 0, got {duration_s}")
        t_end = t_begin + int(round(duration_s * 1e9))
    if t_end > s.t_ns[-1] or t_begin >= s.t_ns[-1]:
        avail = (s.t_ns[-1] - s.t_ns[0]) / 1e9
        raise ToolError(f"{last}: start {start_s} s + duration {duration_s} s is past the file's end "
                        f"(it covers {avail:.3f} s)")
    pad = int(pad_s * 1e9)
    keep = (s.t_ns >= t_begin - pad) & (s.t_ns <= t_end + pad)
    sub = PoseSamples(s.t_ns[keep], s.p[keep], s.q_xyzw[keep], s.source,
                      None if s.lines is None else s.lines[keep],
                      None if s.bias is None else s.bias[keep], s.fmt)
    return sub, t_begin, t_end


@dataclass
class SplineTrajectory:
    """Continuous T_w_b(t); t in seconds relative to t0_ns (the first output stamp)."""
    t0_ns: int
    pos_spline: object = field(repr=False)
    rot_spline: RotationSpline = field(repr=False)
    t_min: float = 0.0
    t_max: float = 0.0
    fit_rms_pos_m: float = 0.0
    fit_rms_rot_deg: float = 0.0

    @classmethod
    def fit(cls, s: PoseSamples, t0_ns: int, knot_dt: float = 0.1) -> "SplineTrajectory":
        t = (s.t_ns - t0_ns).astype(np.float64) * 1e-9
        # make quaternions sign-continuous before averaging
        q = s.q_xyzw / np.linalg.norm(s.q_xyzw, axis=1, keepdims=True)
        flip = np.concatenate([[False], np.einsum("ij,ij->i", q[1:], q[:-1]) < 0])
        q = q * np.where(np.logical_xor.accumulate(flip), -1.0, 1.0)[:, None]
        rots = Rotation.from_quat(q)
        a, b = t[0], t[-1]
        n_int = max(1, int(np.floor((b - a) / knot_dt)))
        inner = np.linspace(a, b, n_int + 1)
        k = 5
        knots = np.r_[[a] * k, inner, [b] * k]
        pos = make_lsq_spline(t, s.p, knots, k=k)
        # knot orientations: local mean of the samples within half a knot spacing (a light low-pass)
        kt = inner
        idx_lo = np.searchsorted(t, kt - 0.5 * knot_dt)
        idx_hi = np.searchsorted(t, kt + 0.5 * knot_dt, side="right")
        kq = []
        for lo, hi, tk in zip(idx_lo, idx_hi, kt):
            if hi - lo >= 2:
                kq.append(rots[lo:hi].mean().as_quat())
            else:
                j = min(max(int(np.searchsorted(t, tk)), 1), len(t) - 1)
                w = (tk - t[j - 1]) / (t[j] - t[j - 1])
                r0, r1 = rots[j - 1], rots[j]
                kq.append((r0 * Rotation.from_rotvec(w * (r0.inv() * r1).as_rotvec())).as_quat())
        rot = RotationSpline(kt, Rotation.from_quat(np.array(kq)))
        traj = cls(t0_ns, pos, rot, float(a), float(b))
        inside = (t >= a) & (t <= b)
        traj.fit_rms_pos_m = float(np.sqrt(np.mean(np.sum((pos(t[inside]) - s.p[inside]) ** 2, axis=1))))
        dr = (rot(t[inside]).inv() * rots[inside]).magnitude()
        traj.fit_rms_rot_deg = float(np.degrees(np.sqrt(np.mean(dr ** 2))))
        return traj

    def position(self, t): return self.pos_spline(t)
    def velocity(self, t): return self.pos_spline(t, 1)
    def acceleration(self, t): return self.pos_spline(t, 2)
    def rotation(self, t) -> Rotation: return self.rot_spline(t)
    def gyro(self, t): return self.rot_spline(t, 1)  # body-frame angular rate (checked in tests)

    def specific_force(self, t):
        """f_b = R_w_b^T (a_w - g_w): what an ideal accelerometer in the body frame reads."""
        return self.rotation(t).inv().apply(self.acceleration(t) - GRAVITY_W)
