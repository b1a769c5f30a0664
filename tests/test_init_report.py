"""vins-tools init-report: the reasons, counts and time to init of a synthetic init_log.jsonl; bad lines named."""
from __future__ import annotations

import json

import pytest

from vins_py_tools import cli, init_report
from vins_py_tools.errors import ToolError

T0 = 1_403_715_273_262_142_976


def attempts():
    out = []
    for k in range(12):  # 0.0 .. 0.55 s: not enough frames in the window yet
        out.append({"result": "waiting", "reason": "window not full", "num_features": 180 + k, "parallax_px": None,
                    "pnp_inliers": None, "gravity_error": None, "residual": None})
    for k in range(3):
        out.append({"result": "failed", "reason": "too few PnP inliers", "num_features": 160, "parallax_px": 4.0,
                    "pnp_inliers": 9 + k, "gravity_error": None, "residual": None})
    out.append({"result": "failed", "reason": "gravity magnitude error 0.41 m/s^2 > 0.3", "num_features": 175,
                "parallax_px": 6.5, "pnp_inliers": 120, "gravity_error": 0.41, "residual": 0.02})
    out.append({"result": "success", "reason": "", "num_features": 178, "parallax_px": 7.0, "pnp_inliers": 150,
                "gravity_error": 0.05, "residual": 0.004})
    out.append({"result": "waiting", "reason": "window not full", "num_features": 90, "parallax_px": None,
                "pnp_inliers": None, "gravity_error": None, "residual": None})
    out.append({"result": "success", "reason": "", "num_features": 170, "parallax_px": 5.0, "pnp_inliers": 140,
                "gravity_error": 0.03, "residual": 0.003})
    for k, a in enumerate(out):
        a["stamp_ns"] = T0 + k * 50_000_000
        a["t_since_first_s"] = round(k * 0.05, 3)
    return out


def write(path, rows):
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))


def test_report_lists_reasons_and_time_to_init(tmp_path, capsys):
    log = tmp_path / "init_log.jsonl"
    write(log, attempts())
    assert cli.main(["init-report", str(log), "--out", str(tmp_path / "rep")]) == 0
    printed = capsys.readouterr().out
    assert "19 attempts; initialized at 0.80 s after the first frame" in printed
    md = (tmp_path / "rep" / "init_report.md").read_text()
    assert "**Initialized 0.80 s after the first frame** (attempt 17 of 19)" in md
    assert "Re-initialized after resets: 2 successes at t = 0.80, 0.90 s." in md
    assert "Attempts: 13 waiting, 4 failed, 2 success" in md
    assert "| waiting | window not full | 13 | 0.00 |" in md
    assert "| failed | too few PnP inliers | 3 | 0.60 |" in md
    assert "| failed | gravity magnitude error # m/s^2 > # | 1 | 0.75 |" in md
    # the attempt rows carry the numbers (PnP inliers of the 3rd failure, gravity error of the success)
    assert "| 0.70 | failed | too few PnP inliers | 160 | 4 | 11 | - | - |" in md
    assert "| 0.80 | success | - | 178 | 7 | 150 | 0.05 | 0.004 |" in md
    png = tmp_path / "rep" / "init_report.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000


def test_reasons_with_numbers_group_together():
    assert init_report.reason_pattern("window filling (3/11 frames)") == "window filling (#/# frames)"
    assert init_report.reason_pattern("parallax 4.2 px < 10, gravity 9.1e-01") == "parallax # px < #, gravity #"
    assert init_report.reason_pattern("PnP on frame cam0 failed") == "PnP on frame cam0 failed"


def test_never_initialized(tmp_path):
    log = tmp_path / "init_log.jsonl"
    write(log, attempts()[:15])
    parsed, md = init_report.write_report(log, tmp_path / "r")
    assert parsed.time_to_init() is None
    assert "**Not initialized**: 15 attempts, none succeeded." in md.read_text()


def test_bad_lines_named(tmp_path):
    log = tmp_path / "init_log.jsonl"
    rows = attempts()
    text = "".join(json.dumps(r) + "\n" for r in rows[:4]) + "{not json\n"
    log.write_text(text)
    with pytest.raises(ToolError, match=r"init_log\.jsonl:5: not valid JSON"):
        init_report.load(log)
    rows[2]["result"] = "maybe"
    write(log, rows)
    with pytest.raises(ToolError, match=r"init_log\.jsonl:3: field 'result' is 'maybe'"):
        init_report.load(log)
    del rows[2]["reason"]
    write(log, rows)
    with pytest.raises(ToolError, match=r"init_log\.jsonl:3: missing field\(s\) reason"):
        init_report.load(log)
