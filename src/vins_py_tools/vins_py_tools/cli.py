"""`vins-tools` entry point. Each command lives in its own module exposing `register(subparsers)`.

A module's `register` adds its sub-command(s) with `set_defaults(func=...)`; `func(args)` returns an exit code.
Modules are imported lazily so that one command's heavy imports do not slow the others.
"""
from __future__ import annotations

import argparse
import importlib
import sys

from .errors import ToolError

# module path -> (command names it registers); keep in sync with each module's register().
COMMAND_MODULES = [
    "vins_py_tools.dataset.commands",   # euroc2bag, bag2tum, april2features
    "vins_py_tools.eval.commands",      # eval
    "vins_py_tools.eval.compare_commands",  # compare
    "vins_py_tools.sim.commands",       # simulate
    "vins_py_tools.timing",             # timing
    "vins_py_tools.init_report",        # init-report
    "vins_py_tools.bench",              # bench sim|frontend|backend|accuracy|timing
    "vins_py_tools.bench.soak",         # soak
    "vins_py_tools.report",             # report
    "vins_py_tools.demo",               # demo
]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="vins-tools", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name == name:  # module not written yet
                continue
            raise
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except ToolError as exc:
        print(f"vins-tools {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"vins-tools {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
