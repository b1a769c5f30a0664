"""Simulator trajectory and IMU: spline consistency, noise-free IMU integration, noise statistics, real IMU."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import CubicSpline
from scipy.spatial.transform import Rotation

from conftest import require
from vins_py_tools.sim.builtins import BUILTINS, builtin_samples
from vins_py_tools.sim.imu import ImuNoise, load_real_imu, synthesize
from vins_py_tools.sim.trajectory import GRAVITY_W, SplineTrajectory, load_groundtruth, select_segment

NOISE = ImuNoise(acc_n=2.0e-3, gyr_n=1.6968e-4, acc_w=3.0e-3, gyr_w=1.9393e-5, rate_hz=200.0)


def _rk4_integrate(t, gyr, acc, R0: Rotation, v0, p0):
    """Strapdown integration of the 200 Hz samples with RK4; mid-step values from a cubic interpolant of the
    samples (the test sees only what an estimator would see: the IMU stream and the initial state)."""
    wg, fa = CubicSpline(t, gyr), CubicSpline(t, acc)

    def deriv(q, tt):
        w, f = wg(tt), fa(tt)
        x, y, z, qw = q
        qd = 0.5 * np.array([qw * w[0] + y * w[2] - z * w[1], qw * w[1] + z * w[0] - x * w[2],
                             qw * w[2] + x * w[1] - y * w[0], -x * w[0] - y * w[1] - z * w[2]])
        return qd, Rotation.from_quat(q).apply(f) + GRAVITY_W

    q, v, p = R0.as_quat(), np.array(v0, float), np.array(p0, float)
    for k in range(len(t) - 1):
        h, t0 = t[k + 1] - t[k], t[k]
        q1, a1 = deriv(q, t0)
        q2, a2 = deriv(q + 0.5 * h * q1, t0 + h / 2)
        q3, a3 = deriv(q + 0.5 * h * q2, t0 + h / 2)
        q4, a4 = deriv(q + h * q3, t0 + h)
        p = p + h / 6 * (v + 2 * (v + 0.5 * h * a1) + 2 * (v + 0.5 * h * a2) + (v + h * a3))
        v = v + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
        q = q + h / 6 * (q1 + 2 * q2 + 2 * q3 + q4)
        q /= np.linalg.norm(q)
    return Rotation.from_quat(q), v, p


def _integration_errors(samples, start, seconds=10.0):
    seg, t_begin, _ = select_segment(samples, start, seconds)
    traj = SplineTrajectory.fit(seg, t_begin)
    t_ns = t_begin + np.arange(int(seconds * 200) + 1, dtype=np.int64) * 5_000_000
    imu = synthesize(traj, t_ns, NOISE, None, noise_free=True)
    t = (t_ns - t_begin) * 1e-9
    R, _, p = _rk4_integrate(t, imu.gyr, imu.acc, traj.rotation(0.0), traj.velocity(0.0), traj.position(0.0))
    path = float(np.sum(np.linalg.norm(np.diff(traj.position(t), axis=0), axis=1)))
    pos_err = float(np.linalg.norm(p - traj.position(seconds)))
    rot_err = float(np.degrees((R.inv() * traj.rotation(seconds)).magnitude()))
    return pos_err, rot_err, path


def test_noise_free_imu_reproduces_builtin_trajectory():
    pos_err, rot_err, path = _integration_errors(builtin_samples("hover_then_fly"), start=10.0)
    assert path > 5.0            # a real flight segment, not hovering
    assert pos_err < 0.01        # issue: within 1 cm after 10 s (measured ~1e-9 m)
    assert rot_err < 0.05        # and 0.05 deg


def test_noise_free_imu_reproduces_hover_builtin():
    """Issue 12: the built-in `hover` (take-off, 30 s of hover with centimetre wobble, flight) is as consistent as
    the others: over the hover (10-20 s) and over the start of the flight (33-43 s)."""
    for start, min_path in ((10.0, 0.0), (33.0, 4.0)):
        pos_err, rot_err, path = _integration_errors(builtin_samples("hover"), start=start)
        print(f"hover from {start} s: path {path:.3f} m, error {pos_err:.2e} m, {rot_err:.2e} deg")
        assert path > min_path
        assert pos_err < 0.01 and rot_err < 0.05


def test_hover_builtin_holds_its_point_with_a_centimetre_wobble():
    from vins_py_tools.sim.builtins import HOVER_END_S, HOVER_START_S

    seg, tb, _ = select_segment(builtin_samples("hover"), 0.0, BUILTINS["hover"][1])
    traj = SplineTrajectory.fit(seg, tb)
    t = np.arange(HOVER_START_S + 1.0, HOVER_END_S, 0.01)
    p, w = traj.position(t), np.degrees(np.linalg.norm(traj.gyro(t), axis=1))
    wobble = np.ptp(p, axis=0)
    print(f"hover: wobble {wobble * 100} cm peak to peak, body rate {w.min():.2f}..{w.max():.2f} deg/s")
    assert np.all(wobble > 0.015) and np.all(wobble < 0.025)    # about 1 cm amplitude on each axis
    assert np.all(np.abs(p[:, 2] - 1.3) < 0.02)                  # at 1.3 m
    assert w.min() > 0.45   # never at rest: above the ZUPT gyro bound (3 gyr_n sqrt(200 Hz) = 0.41 deg/s)
    assert np.linalg.norm(traj.velocity(t), axis=1).max() < 0.1


def test_noise_free_imu_reproduces_euroc_trajectory(groundtruth_dir):
    f = groundtruth_dir / "V1_02_medium.txt"
    require(f.is_file(), str(f))
    pos_err, rot_err, path = _integration_errors(load_groundtruth(f), start=20.0)
    assert path > 5.0
    assert pos_err < 0.01
    assert rot_err < 0.05


def test_gyro_is_body_rate_and_accelerometer_sees_gravity():
    seg, t_begin, _ = select_segment(builtin_samples("fast"), 2.0, 5.0)
    traj = SplineTrajectory.fit(seg, t_begin)
    t, h = 2.5, 1e-5
    R0, R1 = traj.rotation(t).as_matrix(), traj.rotation(t + h).as_matrix()
    W = (R0.T @ R1 - np.eye(3)) / h           # R^T dR/dt = [w_b]x
    w_fd = np.array([W[2, 1], W[0, 2], W[1, 0]])
    np.testing.assert_allclose(traj.gyro(t), w_fd, atol=1e-3)
    # resting at the start of a built-in: the accelerometer reads +9.81 along body x (EuRoC VI-Sensor: x up)
    rest, tb, _ = select_segment(builtin_samples("hover_then_fly"), 0.0, 4.0)
    f = SplineTrajectory.fit(rest, tb).specific_force(np.array([1.0]))[0]
    np.testing.assert_allclose(f, [9.81, 0.0, 0.0], atol=1e-6)


@pytest.mark.parametrize("name,v_max,w_max_deg", [("hover_then_fly", 1.5, 120.0), ("fast", 2.6, 210.0),
                                                   ("pure_rotation", 1e-6, 90.0), ("hover", 1.3, 45.0)])
def test_builtin_motion_limits(name, v_max, w_max_deg):
    samples = builtin_samples(name)
    seg, tb, _ = select_segment(samples, 0.0, BUILTINS[name][1])
    traj = SplineTrajectory.fit(seg, tb)
    t = np.arange(0.0, traj.t_max, 0.01)
    v = np.linalg.norm(traj.velocity(t), axis=1)
    w = np.degrees(np.linalg.norm(traj.gyro(t), axis=1))
    assert v.max() <= v_max
    assert w.max() <= w_max_deg
    if name == "fast":
        assert v.max() > 2.3 and w.max() > 180.0   # really fast: ~2.5 m/s and ~200 deg/s
    elif name == "pure_rotation":
        assert w.max() > 45.0                      # rotates, without translating (v below 1e-6 m/s)
        R = traj.rotation(t)
        fwd = R.apply([0.0, 0.0, 1.0])             # camera axis ~ body z: yaw and pitch both exercised
        assert np.ptp(np.degrees(np.arctan2(fwd[:, 1], fwd[:, 0]))) > 100.0
        assert np.ptp(np.degrees(np.arcsin(fwd[:, 2]))) > 30.0
    elif name == "hover":
        assert v[t < 1.9].max() < 1e-4            # resting on the floor for the first 2 s
        assert v.max() > 1.0                       # and a real flight after the hover
    else:
        assert v[t < 4.9].max() < 1e-4            # resting on the floor for the first 5 s
        p = traj.position(t)
        assert np.all(np.abs(p[:, :2]) < 2.8) and p[:, 2].max() - p[:, 2].min() > 1.0


def test_synthetic_noise_matches_the_densities():
    seg, tb, _ = select_segment(builtin_samples("pure_rotation"), 0.0, 30.0)
    traj = SplineTrajectory.fit(seg, tb)
    t_ns = tb + np.arange(6001, dtype=np.int64) * 5_000_000
    imu = synthesize(traj, t_ns, NOISE, np.random.default_rng(4))
    clean = synthesize(traj, t_ns, NOISE, None, noise_free=True)
    n_g = imu.gyr - clean.gyr - imu.b_g
    n_a = imu.acc - clean.acc - imu.b_a
    np.testing.assert_allclose(n_g.std(axis=0), NOISE.gyr_n * np.sqrt(200.0), rtol=0.05)
    np.testing.assert_allclose(n_a.std(axis=0), NOISE.acc_n * np.sqrt(200.0), rtol=0.05)
    # bias random walk: increments have std sigma_w * sqrt(dt)
    np.testing.assert_allclose(np.diff(imu.b_g, axis=0).std(axis=0), NOISE.gyr_w * np.sqrt(0.005), rtol=0.05)
    np.testing.assert_allclose(np.diff(imu.b_a, axis=0).std(axis=0), NOISE.acc_w * np.sqrt(0.005), rtol=0.05)
    assert np.all(np.abs(imu.b_g[0]) > 0) and np.all(np.abs(imu.b_g[0]) < 0.05)


def _moving_average(x, n=10):
    k = np.ones(n) / n
    return np.stack([np.convolve(x[:, j], k, "valid") for j in range(x.shape[1])], axis=1)


def test_real_imu_gyro_matches_groundtruth_rate(shared_data, groundtruth_dir):
    """V1_01: the recorded gyro minus a constant bias agrees with the spline's body rate on the GT time base.

    Uses the original 200 Hz EuRoC ground truth (the 20 Hz vicon2gt re-estimate is too coarse for rates).
    Measured: residual 0.066 rad/s RMS against 0.043 rad/s of the gyro at rest (vibration included);
    50 ms-averaged residual 0.030 rad/s at 0 ms shift, 0.043 at +-20 ms."""
    imu_csv = shared_data / "euroc_micro" / "mav0" / "imu0" / "data.csv"
    gt = groundtruth_dir / "V1_01_easy_original.txt"
    require(imu_csv.is_file() and gt.is_file(), f"{imu_csv} and {gt}")
    samples = load_groundtruth(gt)
    seg, tb, te = select_segment(samples, 20.0, 40.0)       # a moving stretch of the flight
    traj = SplineTrajectory.fit(seg, tb)
    imu = load_real_imu(imu_csv, tb, te)
    t = (imu.t_ns - tb) * 1e-9
    ok = (t > 0.5) & (t < traj.t_max - 0.5)

    def residual_rms(shift_s, smooth=False):
        meas, model = imu.gyr[ok], traj.gyro(t[ok] + shift_s)
        if smooth:
            meas, model = _moving_average(meas), _moving_average(model)
        r = meas - model
        r -= r.mean(axis=0)                                  # the constant gyro bias
        return float(np.sqrt(np.mean(np.sum(r ** 2, axis=1))))

    signal = float(np.sqrt(np.mean(np.sum(traj.gyro(t[ok]) ** 2, axis=1))))
    # noise level of this gyro on the vehicle: the first 4 s of V1_01, at rest, bias removed
    rest = load_real_imu(imu_csv, samples.t_ns[0], samples.t_ns[0] + 4_000_000_000)
    noise = float(np.sqrt(np.mean(np.sum((rest.gyr - rest.gyr.mean(axis=0)) ** 2, axis=1))))
    assert signal > 0.3                                      # it moves (rad/s RMS)
    assert residual_rms(0.0) < 2.0 * noise
    # the time bases line up: the best shift is within 2.5 ms, and 20 ms off is clearly worse
    shifts = np.arange(-0.02, 0.0201, 0.0025)
    rms = [residual_rms(s, smooth=True) for s in shifts]
    assert abs(shifts[int(np.argmin(rms))]) <= 0.0025 + 1e-9
    assert min(rms[0], rms[-1]) > 1.25 * rms[len(rms) // 2]
