"""`vins-tools bench KIND`: benchmarks that print medians and ratios (never timed unit tests).

Each kind is a module of this package exposing `add_arguments(parser)` and `run(args) -> int`.
Results are recorded in docs/benchmarks.md together with the command that made them.
"""
from __future__ import annotations

import importlib

KINDS = {
    "sim": "simulator rendering rate (stereo pairs per second)",
    "frontend": "front-end time per stereo frame, with and without IMU prediction",
    "backend": "back-end time per update and per module",
    "accuracy": "ATE/RPE over the simulated EuRoC-trajectory suite",
    "timing": "Table 2 layout per module and CPU seconds per second of data",
    "real": "the estimator on real EuRoC measurements (imu_april AprilGrid features + real IMU) against PnP",
    "extrinsics": "online extrinsics from a perturbed rig against the true ones held, over several seeds",
}


def register(sub) -> None:
    p = sub.add_parser("bench", help="benchmarks (medians and ratios)")
    kinds = p.add_subparsers(dest="kind", metavar="KIND")
    for kind, help_text in KINDS.items():
        try:
            module = importlib.import_module(f"{__name__}.{kind}")
        except ModuleNotFoundError as exc:
            if exc.name == f"{__name__}.{kind}":
                continue  # not written yet
            raise
        kp = kinds.add_parser(kind, help=help_text)
        module.add_arguments(kp)
        kp.set_defaults(func=module.run)
