"""Where `vins-tools compare` finds its trajectories: ground truth per sequence, runs per system and sequence.

Layouts understood (every trajectory file is TUM or EuRoC csv, as `vins-tools eval` reads them):
- ground truth: `SEQ=FILE`, a FILE (sequence = file stem) or a folder of files (OpenVINS' `truth/<seq>.txt`);
- a system: `NAME=PATH` with PATH a folder `PATH/<seq>/*.tum|txt|csv` (several runs per sequence), or, when there is
  one sequence only, trajectory files or a folder of them (the option may repeat: the runs add up);
- OpenVINS' `algorithms/<system>/<seq>/run*.txt`: every sub-folder of the given folder is a system.
"""
from __future__ import annotations

from pathlib import Path
from typing import Iterable

from ..errors import ToolError

TRAJECTORY_SUFFIXES = (".tum", ".txt", ".csv")

Runs = dict[str, dict[str, list[Path]]]  # system -> sequence -> run files (sorted)


def split_spec(spec: str, what: str) -> tuple[str | None, Path]:
    """'NAME=PATH' -> (NAME, PATH); a bare PATH -> (None, PATH)."""
    name, sep, path = spec.partition("=")
    if not sep:
        return None, Path(spec)
    if not name or not path:
        raise ToolError(f"{what} {spec!r}: expected NAME=PATH")
    return name, Path(path)


def trajectory_files(folder: Path) -> list[Path]:
    return sorted(p for p in folder.iterdir() if p.is_file() and p.suffix.lower() in TRAJECTORY_SUFFIXES)


def ground_truths(specs: Iterable[str]) -> dict[str, Path]:
    """Sequence name -> ground-truth file, from `SEQ=FILE`, `FILE` or `FOLDER` specs."""
    gt: dict[str, Path] = {}
    for spec in specs:
        name, path = split_spec(spec, "--gt")
        if path.is_dir() and name is None:
            found = {p.stem: p for p in trajectory_files(path)}
            if not found:
                raise ToolError(f"--gt {path}: no ground-truth files ({', '.join(TRAJECTORY_SUFFIXES)}) in the folder")
        elif path.is_file():
            found = {name or path.stem: path}
        else:
            raise ToolError(f"--gt {spec}: {path} is not a file" + (" (SEQ=FILE takes a file)" if name else ""))
        for seq, file in found.items():
            if seq in gt and gt[seq] != file:
                raise ToolError(f"--gt: sequence {seq!r} given twice ({gt[seq]} and {file})")
            gt[seq] = file
    if not gt:
        raise ToolError("no ground truth given (--gt SEQ=FILE, FILE or FOLDER)")
    return gt


def _system_runs(name: str, path: Path, sequences: list[str]) -> dict[str, list[Path]]:
    """Runs of one `NAME=PATH` spec, by sequence."""
    if path.is_dir():
        per_seq = {seq: trajectory_files(path / seq) for seq in sequences if (path / seq).is_dir()}
        if per_seq:
            return per_seq
        files = trajectory_files(path)
        if not files:
            raise ToolError(f"--system {name}={path}: neither sub-folders named for the sequences "
                            f"({', '.join(sequences)}) nor trajectory files in the folder")
    elif path.is_file():
        files = [path]
    else:
        raise ToolError(f"--system {name}={path}: no such file or folder")
    if len(sequences) != 1:
        raise ToolError(f"--system {name}={path}: bare trajectory files need exactly one --gt sequence "
                        f"(there are {len(sequences)}); lay runs out as {path}/<sequence>/*.tum")
    return {sequences[0]: files}


def _note_unmatched(name: str, folder: Path, sequences: list[str], log) -> None:
    """Sub-folders of runs without a ground truth are left out: say so, a typo in a name is easy to miss."""
    if folder.is_dir():
        extra = sorted(p.name for p in folder.iterdir() if p.is_dir() and p.name not in sequences
                       and trajectory_files(p))
        if extra:
            log(f"compare: {name}: no --gt for {', '.join(extra)} in {folder}; left out")


def system_runs(system_specs: Iterable[str], systems_dirs: Iterable[Path], sequences: list[str],
                log=print) -> Runs:
    """System -> sequence -> run files, from `--system NAME=PATH` specs and OpenVINS-style `algorithms/` folders."""
    runs: Runs = {}

    def add(name: str, per_seq: dict[str, list[Path]], folder: Path) -> None:
        _note_unmatched(name, folder, sequences, log)
        target = runs.setdefault(name, {})
        for seq, files in per_seq.items():
            target.setdefault(seq, []).extend(f for f in files if f not in target[seq])

    for spec in system_specs:
        name, path = split_spec(spec, "--system")
        add(name or path.stem, _system_runs(name or path.stem, path, sequences), path)
    for folder in systems_dirs:
        if not folder.is_dir():
            raise ToolError(f"--systems-dir {folder}: no such folder")
        for sub in sorted(p for p in folder.iterdir() if p.is_dir()):
            add(sub.name, {seq: trajectory_files(sub / seq) for seq in sequences if (sub / seq).is_dir()}, sub)
    if not runs:
        raise ToolError("no system given (--system NAME=PATH or --systems-dir FOLDER)")
    for name, per_seq in runs.items():
        if not any(per_seq.values()):
            raise ToolError(f"system {name}: no run for any of the sequences {', '.join(sequences)}")
        for seq in per_seq:
            per_seq[seq] = sorted(per_seq[seq])
    return runs
