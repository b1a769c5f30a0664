"""april2features on the real EuRoC imu_april detections (first 36 s), and the attitude-error evaluation.

The layout is checked against counts taken here from the input files, the PnP ground truth by reprojecting the grid
through the written poses, and cam0's poses against cam1's through the configuration's T_c0_c1.
"""
from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml
from scipy.spatial.transform import Rotation as Rot

from conftest import require
from vins_py_tools.cli import main
from vins_py_tools.dataset.april import (REFUSE_FEW_CORNERS, REFUSE_REPROJECTION, load_cameras_config,
                                         read_grid_frame, solve_grid_pose)
from vins_py_tools.errors import ToolError
from vins_py_tools.eval.metrics import (aligned_attitude_errors, attitude_errors_deg, evaluate,
                                        rotation_error_stats)
from vins_py_tools.eval.trajectory import write_tum
from vins_py_tools.paths import default_config

APRIL = "euroc_imu_april_first36s"
DET_HEADER = "#ts,tag_rows,tag_cols,tag_size,tag_spacing,kp_x,kp_y,p_x,p_y,p_z,tag_id,corner_idx"


# --- fixtures ---------------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def april_dir(shared_data) -> Path:
    d = shared_data / APRIL
    for part in ("cam0", "cam1", "imu0.csv"):
        require((d / part).exists(), f"{d}/{part}")
    return d


@pytest.fixture(scope="module")
def converted(april_dir, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("april") / "features"
    assert main(["april2features", str(april_dir), str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def calib() -> dict:
    """T_b_c0, T_b_c1, K and distortion read straight from the YAML (not through the tool's loader)."""
    cfg = yaml.safe_load(default_config().read_text())
    out = {}
    for name in ("cam0", "cam1"):
        fx, fy, cx, cy = cfg[name]["intrinsics"]
        out[name] = {"T_b_c": np.array(cfg[name]["body_T_cam"], float).reshape(4, 4),
                     "K": np.array([[fx, 0, cx], [0, fy, cy], [0, 0, 1.0]]),
                     "dist": np.array(cfg[name]["distortion"], float)}
    return out


def _input_rows(cam_dir: Path) -> list[list[str]]:
    rows = []
    for f in sorted(cam_dir.glob("*.csv")):
        with f.open() as fh:
            reader = csv.reader(fh)
            assert next(reader) == DET_HEADER.split(",")
            rows.extend(r for r in reader if r)
    return rows


def _tum_by_ns(path: Path) -> dict[int, np.ndarray]:
    """TUM rows keyed by their exact stamp in ns -> 4x4 pose."""
    poses = {}
    for line in path.read_text().splitlines():
        if not line or line.startswith("#"):
            continue
        f = line.split()
        sec, frac = f[0].split(".")
        T = np.eye(4)
        T[:3, :3] = Rot.from_quat([float(x) for x in f[4:8]]).as_matrix()
        T[:3, 3] = [float(x) for x in f[1:4]]
        poses[int(sec) * 1_000_000_000 + int(frac.ljust(9, "0"))] = T
    return poses


def _grid_points(april_dir: Path, cam: str, stamp: int) -> tuple[np.ndarray, np.ndarray]:
    rows = list(csv.reader((april_dir / cam / f"{stamp}.csv").open()))[1:]
    uv = np.array([[float(r[5]), float(r[6])] for r in rows])
    pts = np.array([[float(r[7]), float(r[8]), float(r[9])] for r in rows])
    return uv, pts


def _angle_deg(R: np.ndarray) -> float:
    return float(np.degrees(Rot.from_matrix(R).magnitude()))


# --- the layout -------------------------------------------------------------------------------------------------

def test_features_match_the_detection_files(april_dir, converted):
    rows_in = {0: _input_rows(april_dir / "cam0"), 1: _input_rows(april_dir / "cam1")}
    lines = (converted / "features.csv").read_text().splitlines()
    assert lines[0] == "#timestamp_ns,camera,id,u,v"
    out = [line.split(",") for line in lines[1:]]
    assert len(out) == len(rows_in[0]) + len(rows_in[1]) == 189908
    for cam in (0, 1):
        expected = {(int(r[0]), int(r[10]) * 4 + int(r[11])): (float(r[5]), float(r[6])) for r in rows_in[cam]}
        got = {(int(r[0]), int(r[2])): (float(r[3]), float(r[4])) for r in out if r[1] == str(cam)}
        assert len(got) == len(expected) == len(rows_in[cam])      # ids unique per frame
        assert got == expected                                     # ids = tag_id*4+corner_idx, exact pixels
    assert sum(r[1] == "0" for r in out) == 95256 and sum(r[1] == "1" for r in out) == 94652
    keys = [(int(r[0]), int(r[1]), int(r[2])) for r in out]
    assert keys == sorted(keys)


def test_stamps_identical_and_imu_copied_unchanged(april_dir, converted):
    names0 = sorted(p.name for p in (april_dir / "cam0").glob("*.csv"))
    names1 = sorted(p.name for p in (april_dir / "cam1").glob("*.csv"))
    assert len(names0) == len(names1) == 720
    summary = json.loads((converted / "april2features.json").read_text())
    assert summary["cam0_cam1_stamps_identical"] is (names0 == names1) is True
    assert summary["frames_total"] == 720

    src = (april_dir / "imu0.csv").read_text().splitlines()
    dst = (converted / "imu0" / "data.csv").read_text().splitlines()
    assert src[0] == "#ts,wx,wy,wz,ax,ay,az"
    assert dst[0] == ("#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
                      "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]")
    assert len(dst) == len(src) == 7198
    assert dst[1:] == src[1:]            # same column order (gyro, acc), values as written


# --- the pseudo ground truth ------------------------------------------------------------------------------------

def test_pnp_poses_reproject_the_corners_below_1px(april_dir, converted, calib):
    gt = _tum_by_ns(converted / "groundtruth.tum")
    assert len(gt) == 720                 # every frame of this folder has >= 8 corners and a median below 1 px
    c = calib["cam0"]
    medians = []
    for stamp, T_grid_b in gt.items():
        T_c_grid = np.linalg.inv(T_grid_b @ c["T_b_c"])
        uv, pts = _grid_points(april_dir, "cam0", stamp)
        rvec = cv2.Rodrigues(T_c_grid[:3, :3])[0]
        proj = cv2.projectPoints(pts, rvec, T_c_grid[:3, 3], c["K"], c["dist"])[0].reshape(-1, 2)
        medians.append(np.median(np.linalg.norm(proj - uv, axis=1)))
    medians = np.array(medians)
    print(f"\ncam0 PnP: {len(medians)} frames, median of the per-frame median reprojection "
          f"{np.median(medians):.3f} px, worst frame {medians.max():.3f} px")
    assert medians.max() < 1.0
    assert np.median(medians) < 0.5       # measured 0.323 px
    summary = json.loads((converted / "april2features.json").read_text())
    assert summary["cam0"]["frames_with_gt"] == 720
    assert summary["cam0"]["median_reprojection_px_gt_frames"] == pytest.approx(np.median(medians), abs=1e-4)


def test_cam1_pnp_agrees_with_cam0_through_the_extrinsics(converted, calib):
    gt0, gt1 = _tum_by_ns(converted / "groundtruth.tum"), _tum_by_ns(converted / "groundtruth_cam1.tum")
    T_b_c0, T_b_c1 = calib["cam0"]["T_b_c"], calib["cam1"]["T_b_c"]
    T_c0_c1 = np.linalg.inv(T_b_c0) @ T_b_c1
    common = sorted(set(gt0) & set(gt1))
    assert len(common) == 720
    d_mm, d_deg = [], []
    for stamp in common:
        T_grid_c1_pred = gt0[stamp] @ T_b_c0 @ T_c0_c1       # cam1 where cam0's PnP and the extrinsics put it
        T_grid_c1 = gt1[stamp] @ T_b_c1                        # cam1 from its own PnP
        d_mm.append(1e3 * np.linalg.norm(T_grid_c1_pred[:3, 3] - T_grid_c1[:3, 3]))
        d_deg.append(_angle_deg(T_grid_c1_pred[:3, :3].T @ T_grid_c1[:3, :3]))
    med_mm, med_deg = float(np.median(d_mm)), float(np.median(d_deg))
    print(f"\ncam0 vs cam1 PnP through T_c0_c1 over {len(common)} frames: median {med_mm:.2f} mm, "
          f"{med_deg:.3f} deg (90th percentile {np.percentile(d_mm, 90):.2f} mm, {np.percentile(d_deg, 90):.3f} deg)")
    assert med_mm < 5.0                    # measured 3.97 mm
    assert med_deg < 0.3                   # measured 0.212 deg
    agreement = json.loads((converted / "april2features.json").read_text())["cam0_cam1_body_agreement"]
    assert agreement["median_deg"] == pytest.approx(med_deg, abs=1e-3)


# --- refusals and bad input -------------------------------------------------------------------------------------

def _small_copy(april_dir: Path, dst: Path, frames: int = 4) -> Path:
    for cam in ("cam0", "cam1"):
        (dst / cam).mkdir(parents=True)
        for f in sorted((april_dir / cam).glob("*.csv"))[:frames]:
            shutil.copy(f, dst / cam / f.name)
    imu = (april_dir / "imu0.csv").read_text().splitlines()
    (dst / "imu0.csv").write_text("\n".join(imu[:60]) + "\n")
    return dst


def test_frames_with_few_corners_or_large_reprojection_get_no_pose(april_dir, tmp_path):
    src = _small_copy(april_dir, tmp_path / "in")
    first = sorted((src / "cam0").glob("*.csv"))[0]
    lines = first.read_text().splitlines()
    first.write_text("\n".join(lines[:8]) + "\n")            # 7 corners
    empty = sorted((src / "cam1").glob("*.csv"))[2]
    empty.write_text(DET_HEADER + "\n")                       # a frame where cam1 saw no tag
    out = tmp_path / "out"
    assert main(["april2features", str(src), str(out), "--max-reproj-px", "0.3"]) == 0
    s = json.loads((out / "april2features.json").read_text())
    assert s["cam0"]["refused"][REFUSE_FEW_CORNERS] == 1
    gt_rows = [r for r in (out / "groundtruth.tum").read_text().splitlines() if not r.startswith("#")]
    assert len(gt_rows) == s["cam0"]["frames_with_gt"] == 4 - sum(s["cam0"]["refused"].values())
    assert s["frames"][0]["cam0_refused"] == REFUSE_FEW_CORNERS and s["frames"][0]["cam0_corners"] == 7
    assert s["cam1"]["refused"][REFUSE_FEW_CORNERS] == 1 and s["frames"][2]["cam1_corners"] == 0
    assert s["frames"][2]["stereo_matches"] == 0
    rows = (out / "features.csv").read_text().splitlines()[1:]
    assert not any(r.startswith(f"{empty.stem},1,") for r in rows)
    assert any(r.startswith(f"{empty.stem},0,") for r in rows)
    assert sum(r.split(",")[1] == "0" for r in rows) == 7 + sum(len(f.read_text().splitlines()) - 1
                                                              for f in sorted((src / "cam0").glob("*.csv"))[1:])

    cam0, _ = load_cameras_config(default_config())
    frame = read_grid_frame(sorted((april_dir / "cam0").glob("*.csv"))[1])
    ok = solve_grid_pose(cam0, frame, max_reproj_px=1.0)
    assert ok.refused == "" and 0.1 < ok.median_px < 1.0
    tight = solve_grid_pose(cam0, frame, max_reproj_px=ok.median_px * 0.9)
    assert tight.refused == REFUSE_REPROJECTION and tight.T_c_grid is None
    assert tight.median_px == pytest.approx(ok.median_px)


@pytest.mark.parametrize("edit, message", [
    (lambda d: shutil.rmtree(d / "cam1"), "cam1: missing folder"),
    (lambda d: _rewrite(d, "cam0", 0, lambda ls: ["#ts,kp_x,kp_y"] + ls[1:]), ":1: header"),
    (lambda d: _rewrite(d, "cam0", 1, lambda ls: ls[:3] + [ls[3].replace(",0.088000,", ",abc,", 1)] + ls[4:]),
     ":4: not a number"),
    (lambda d: _rewrite(d, "cam1", 2, lambda ls: ls[:5] + [ls[5].rsplit(",", 1)[0] + ",x"] + ls[6:]),
     ":6: corner_idx 'x' is not an integer"),
    (lambda d: _rewrite(d, "cam1", 0, lambda ls: ls[:3] + [ls[2]] + ls[3:]), ":4: corner id"),
    (lambda d: _rewrite(d, "cam0", 0, lambda ls: ls[:2] + ["1," + ls[2].split(",", 1)[1]] + ls[3:]),
     ":3: ts 1 differs from the file name's stamp"),
    (lambda d: _rewrite_imu(d, lambda ls: ["#ts,ax,ay,az,wx,wy,wz"] + ls[1:]), "imu0.csv:1: header"),
    (lambda d: _rewrite_imu(d, lambda ls: ls[:10] + [_set_field(ls[10], 1, "nan")] + ls[11:]),
     "imu0.csv:11: NaN or infinite"),
    (lambda d: _rewrite_imu(d, lambda ls: ls[:12] + [_set_field(ls[12], 5, "1.0.2")] + ls[13:]),
     "imu0.csv:13: not a number"),
    (lambda d: _rewrite_imu(d, lambda ls: ls[:10] + [ls[9]] + ls[11:]), "imu0.csv:11: duplicate timestamp"),
    (lambda d: (d / "imu0.csv").unlink(), "imu0.csv: missing"),
], ids=["no_cam1", "bad_header", "non_numeric", "bad_corner_idx", "duplicate_id", "ts_mismatch", "imu_header",
        "imu_nan", "imu_non_numeric", "imu_duplicate", "imu_missing"])
def test_bad_input_names_file_and_line(april_dir, tmp_path, capsys, edit, message):
    src = _small_copy(april_dir, tmp_path / "in")
    edit(src)
    assert main(["april2features", str(src), str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert message in err, err
    assert str(src) in err


def test_missing_input_folder_is_refused(tmp_path, capsys):
    assert main(["april2features", str(tmp_path / "nope"), str(tmp_path / "out")]) == 2
    assert "nope: no such folder" in capsys.readouterr().err


def _rewrite(d: Path, cam: str, index: int, change) -> None:
    f = sorted((d / cam).glob("*.csv"))[index]
    f.write_text("\n".join(change(f.read_text().splitlines())) + "\n")


def _set_field(line: str, index: int, value: str) -> str:
    fields = line.split(",")
    fields[index] = value
    return ",".join(fields)


def _rewrite_imu(d: Path, change) -> None:
    f = d / "imu0.csv"
    f.write_text("\n".join(change(f.read_text().splitlines())) + "\n")


# --- attitude error after alignment -----------------------------------------------------------------------------

def _helix(n: int = 400) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A hand-held-like motion: positions on a helix, attitudes turning about all three axes."""
    t = np.linspace(0.0, 20.0, n)
    p = np.stack([np.cos(0.5 * t), np.sin(0.4 * t), 0.05 * t + 0.2 * np.sin(t)], axis=1)
    R = Rot.from_euler("zyx", np.stack([0.3 * t, 0.4 * np.sin(0.7 * t), 0.3 * np.cos(0.5 * t)], axis=1))
    return t + 1000.0, p, R.as_matrix()


def _in_other_world(p: np.ndarray, R: np.ndarray, body_offset: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The same motion in a world rotated about a non-vertical axis and shifted, attitudes offset by body_offset."""
    R_w = Rot.from_rotvec([0.4, -0.5, 1.1]).as_matrix()
    t_w = np.array([2.0, -1.0, 0.5])
    return p @ R_w.T + t_w, np.einsum("ij,njk,nkl->nil", R_w, R, body_offset)


def test_constant_offset_gives_its_angle_after_se3_alignment():
    t, p, R = _helix()
    offset = Rot.from_rotvec(np.radians(1.0) * np.array([0.6, 0.0, 0.8])).as_matrix()
    p_est, R_est = _in_other_world(p, R, np.repeat(offset[None], len(t), axis=0))
    al, err = aligned_attitude_errors(p, R, p_est, R_est, "se3")
    assert np.allclose(err, 1.0, atol=1e-9)
    stats = rotation_error_stats(err)
    assert stats["rmse"] == pytest.approx(1.0, abs=1e-9) and stats["final"] == pytest.approx(1.0, abs=1e-9)
    # posyaw cannot undo a world tilt (the grid frame is not gravity-aligned): tens of degrees left
    _, err_posyaw = aligned_attitude_errors(p, R, p_est, R_est, "posyaw")
    assert np.median(err_posyaw) > 10.0


def test_growing_offset_over_files_and_cli(tmp_path):
    t, p, R = _helix()
    angles = np.linspace(0.0, 2.0, len(t))                     # attitude drift 0 -> 2 deg about the body z
    offsets = Rot.from_rotvec(np.radians(angles)[:, None] * np.array([0.0, 0.0, 1.0])).as_matrix()
    p_est, R_est = _in_other_world(p, R, offsets)
    gt, est = tmp_path / "gt.tum", tmp_path / "est.tum"
    write_tum(gt, t, p, Rot.from_matrix(R).as_quat())
    write_tum(est, t, p_est, Rot.from_matrix(R_est).as_quat())
    r = evaluate(gt, est, align="se3")
    assert r["ate_trans_rmse_m"] < 1e-6
    assert r["ate_rot_rmse_deg"] == pytest.approx(np.sqrt(np.mean(angles ** 2)), abs=1e-5)
    assert r["ate_rot_final_deg"] == pytest.approx(2.0, abs=1e-5)
    assert r["ate_rot_median_deg"] == pytest.approx(1.0, abs=1e-2)

    out = tmp_path / "eval"
    assert main(["eval", str(gt), str(est), "--align", "se3", "--out", str(out)]) == 0
    series = np.loadtxt(out / "attitude_error.csv", delimiter=",", skiprows=1)
    assert series.shape == (len(t), 4)
    assert np.allclose(series[:, 1], t - t[0], atol=1e-5)
    assert np.allclose(series[:, 2], angles, atol=1e-5)
    saved = json.loads((out / "eval.json").read_text())
    assert saved["attitude_error_csv"] == "attitude_error.csv"
    assert saved["ate_rot_final_deg"] == pytest.approx(2.0, abs=1e-5)


def test_small_attitude_errors_keep_their_precision():
    _, _, R = _helix(50)
    tiny = Rot.from_rotvec([1e-8, 0.0, 0.0]).as_matrix()     # 5.7e-7 deg
    err = attitude_errors_deg(R, R @ tiny)
    assert np.allclose(err, np.degrees(1e-8), rtol=1e-4)


def test_corrupted_inputs_are_refused(tmp_path, capsys):
    _, p, R = _helix(20)
    R_bad = R.copy()
    R_bad[5, 0, 0] = np.nan
    with pytest.raises(ToolError, match="NaN or infinite value in a rotation"):
        attitude_errors_deg(R, R_bad)
    with pytest.raises(ToolError, match=r"\(N, 3, 3\)"):
        attitude_errors_deg(R, R[:-1])
    with pytest.raises(ToolError, match="20 positions but 20 / 19 rotations"):
        aligned_attitude_errors(p, R, p, R[:-1])
    p_bad = p.copy()
    p_bad[3, 1] = np.inf
    with pytest.raises(ToolError, match="NaN or infinite position"):
        aligned_attitude_errors(p, R, p_bad, R)
    with pytest.raises(ToolError, match="non-empty"):
        rotation_error_stats(np.array([]))

    gt, est = tmp_path / "gt.tum", tmp_path / "est.tum"
    t = np.arange(20) * 0.1
    write_tum(gt, t, p, Rot.from_matrix(R).as_quat())
    lines = gt.read_text().splitlines()
    est.write_text("\n".join(lines[:6] + [lines[6].replace(" ", " x", 1)] + lines[7:]) + "\n")
    assert main(["eval", str(gt), str(est), "--align", "se3"]) == 2
    assert f"{est}:7: not a number" in capsys.readouterr().err
