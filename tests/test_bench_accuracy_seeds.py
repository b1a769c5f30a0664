"""bench accuracy with several seeds: mean and spread per sequence and for the suite, and the render cache limit."""
from __future__ import annotations

import json
import os

import numpy as np

from vins_py_tools.bench import accuracy, accuracy_seeds
from vins_py_tools.bench.accuracy import Row


def _runs():
    ate = {"V1_02": [0.05, 0.07, 0.09], "MH_03": [0.10, 0.14, 0.12], "fast": [0.01, 0.02, 0.03]}
    kind = {"V1_02": "euroc", "MH_03": "euroc", "fast": "builtin"}
    return [(seed, Row(name, kind[name], ate_posyaw_m=v[i], ate_se3_m=v[i] + 0.01, resets=i % 2))
            for name, v in ate.items() for i, seed in enumerate((1, 2, 3))]


def test_mean_and_spread_per_sequence_and_over_the_suite():
    table = {d["sequence"]: d for d in accuracy_seeds.table(_runs())}
    v = table["V1_02"]
    print(f"V1_02: mean {v['ate_posyaw_mean_m']:.4f} std {v['ate_posyaw_std_m']:.4f} "
          f"range {v['ate_posyaw_min_m']}..{v['ate_posyaw_max_m']}")
    assert np.isclose(v["ate_posyaw_mean_m"], 0.07) and np.isclose(v["ate_posyaw_std_m"], 0.02)
    assert (v["ate_posyaw_min_m"], v["ate_posyaw_max_m"], v["ok"], v["resets"]) == (0.05, 0.09, "3/3", 1)
    suite = table["mean EuRoC trajectories"]
    # suite mean per seed: (0.05+0.10)/2, (0.07+0.14)/2, (0.09+0.12)/2 -> 0.075, 0.105, 0.105
    print(f"suite: mean {suite['ate_posyaw_mean_m']:.4f} spread {suite['ate_posyaw_std_m']:.4f}")
    assert np.isclose(suite["ate_posyaw_mean_m"], 0.095)
    assert np.isclose(suite["ate_posyaw_std_m"], np.std([0.075, 0.105, 0.105], ddof=1))
    assert table["mean all"]["ok"] == "9/9"
    md = accuracy_seeds.format_table(_runs(), markdown=True)
    assert "| V1_02 | 3/3 | 0.070 | 0.020 | 0.050 | 0.090 |" in md


def test_a_failed_seed_is_counted_and_left_out_of_the_suite_spread():
    runs = _runs()
    runs[1][1].ate_posyaw_m = float("nan")
    runs[1][1].status = "not initialized"
    table = {d["sequence"]: d for d in accuracy_seeds.table(runs)}
    assert table["V1_02"]["ok"] == "2/3" and table["V1_02"]["statuses"] == ["not initialized"]
    assert np.isclose(table["V1_02"]["ate_posyaw_mean_m"], 0.07)
    assert np.isclose(table["mean EuRoC trajectories"]["ate_posyaw_std_m"], np.std([0.075, 0.105], ddof=1))


def test_the_cache_drops_least_recently_used_renders_beyond_its_limit(tmp_path):
    for i, name in enumerate(("a", "b", "c")):
        d = tmp_path / name
        d.mkdir()
        (d / "data.bin").write_bytes(b"x" * 1000)
        (d / ".complete").write_text(json.dumps({"ident": name}))
        os.utime(d / ".complete", (1000 + i, 1000 + i))
    os.utime(tmp_path / "a" / ".complete", (2000, 2000))     # a used last
    removed = accuracy.trim_cache(tmp_path, 2200, keep=tmp_path / "c")
    print(f"removed {[d.name for d in removed]}")
    assert [d.name for d in removed] == ["b"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a", "c"]
