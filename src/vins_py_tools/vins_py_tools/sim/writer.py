"""ASL (EuRoC layout) output of the simulator: csv files, sensor.yaml files in EuRoC's own format, PNG frames.

All text is formatted with fixed precision so that one seed and one set of options give byte-identical files.
"""
from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from .render import CameraModel

IMU_HEADER = ("#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
              "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]")
GT_HEADER = ("#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], "
             "v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], "
             "b_w_RS_S_y [rad s^-1], b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], "
             "b_a_RS_S_z [m s^-2]")


def _matrix_yaml(T: np.ndarray) -> str:
    rows = [", ".join(repr(float(x)) for x in T[i]) for i in range(4)]
    return ("T_BS:\n  cols: 4\n  rows: 4\n  data: [" + ",\n         ".join(rows) + "]\n")


def camera_yaml(cam: CameraModel, name: str, rate_hz: float) -> str:
    return ("%YAML:1.0\n# General sensor definitions.\nsensor_type: camera\n"
            f"comment: simulated {name} (vins-tools simulate, EuRoC VI-Sensor calibration)\n\n"
            "# Sensor extrinsics wrt. the body-frame.\n" + _matrix_yaml(cam.T_b_c) +
            f"\n# Camera specific definitions.\nrate_hz: {rate_hz:g}\nresolution: [{cam.width}, {cam.height}]\n"
            "camera_model: pinhole\n"
            f"intrinsics: [{cam.fx!r}, {cam.fy!r}, {cam.cx!r}, {cam.cy!r}] #fu, fv, cu, cv\n"
            "distortion_model: radial-tangential\n"
            f"distortion_coefficients: [{', '.join(repr(float(x)) for x in cam.dist)}]\n")


def imu_yaml(noise: dict) -> str:
    return ("%YAML:1.0\n#Default imu sensor yaml file\nsensor_type: imu\n"
            "comment: simulated VI-Sensor IMU (vins-tools simulate)\n\n"
            "# Sensor extrinsics wrt. the body-frame.\n" + _matrix_yaml(np.eye(4)) +
            f"rate_hz: {noise['rate_hz']:g}\n\n# inertial sensor noise model parameters (static)\n"
            f"gyroscope_noise_density: {noise['gyr_n']!r}     # [ rad / s / sqrt(Hz) ]   ( gyro \"white noise\" )\n"
            f"gyroscope_random_walk: {noise['gyr_w']!r}       # [ rad / s^2 / sqrt(Hz) ] ( gyro bias diffusion )\n"
            f"accelerometer_noise_density: {noise['acc_n']!r}  # [ m / s^2 / sqrt(Hz) ]   ( accel \"white noise\" )\n"
            f"accelerometer_random_walk: {noise['acc_w']!r}    # [ m / s^3 / sqrt(Hz) ].  ( accel bias diffusion )\n")


def groundtruth_yaml() -> str:
    return ("%YAML:1.0\n# General sensor definitions.\nsensor_type: visual-inertial\n"
            "comment: simulated ground truth: the continuous-time trajectory the images and IMU were made from.\n\n"
            "# Sensor extrinsics wrt. the body-frame. This is the transformation of the\n"
            "# tracking prima to the body frame.\n" + _matrix_yaml(np.eye(4)))


def prepare_layout(mav0: Path, cams: list[CameraModel], noise: dict, cam_rate_hz: float) -> None:
    for i, cam in enumerate(cams):
        d = mav0 / f"cam{i}"
        (d / "data").mkdir(parents=True)
        (d / "sensor.yaml").write_text(camera_yaml(cam, f"cam{i}", cam_rate_hz))
    (mav0 / "imu0").mkdir()
    (mav0 / "imu0" / "sensor.yaml").write_text(imu_yaml(noise))
    (mav0 / "state_groundtruth_estimate0").mkdir()
    (mav0 / "state_groundtruth_estimate0" / "sensor.yaml").write_text(groundtruth_yaml())
    (mav0 / "body.yaml").write_text("%YAML:1.0\ncomment: simulated multicopter (vins-tools simulate)\n")


def write_camera_csv(mav0: Path, stamps_ns: np.ndarray) -> None:
    lines = ["#timestamp [ns],filename"] + [f"{int(t)},{int(t)}.png" for t in stamps_ns]
    text = "\n".join(lines) + "\n"
    for cam in ("cam0", "cam1"):
        (mav0 / cam / "data.csv").write_text(text)


def write_png(mav0: Path, cam_index: int, stamp_ns: int, img: np.ndarray) -> None:
    path = mav0 / f"cam{cam_index}" / "data" / f"{int(stamp_ns)}.png"
    if not cv2.imwrite(str(path), img):
        raise OSError(f"{path}: cv2.imwrite failed")


def write_imu_csv(mav0: Path, t_ns: np.ndarray, gyr: np.ndarray, acc: np.ndarray) -> None:
    with (mav0 / "imu0" / "data.csv").open("w") as fh:
        fh.write(IMU_HEADER + "\n")
        for t, w, a in zip(t_ns, gyr, acc):
            fh.write(f"{int(t)},{w[0]:.12g},{w[1]:.12g},{w[2]:.12g},{a[0]:.12g},{a[1]:.12g},{a[2]:.12g}\n")


def write_groundtruth_csv(mav0: Path, t_ns, p, q_xyzw, v, b_g, b_a) -> None:
    """17 EuRoC columns; quaternion written w first. Unknown biases (real IMU) are written as nan."""
    with (mav0 / "state_groundtruth_estimate0" / "data.csv").open("w") as fh:
        fh.write(GT_HEADER + "\n")
        for k in range(len(t_ns)):
            q = q_xyzw[k]
            vals = [*p[k], q[3], q[0], q[1], q[2], *v[k], *b_g[k], *b_a[k]]
            fh.write(f"{int(t_ns[k])}," + ",".join(f"{x:.9f}" for x in vals) + "\n")
