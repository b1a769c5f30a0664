#!/usr/bin/env python3
"""Count test cases over JUnit XML files (gtest, pytest, rostest) and print one closing line.

A listed file that does not exist counts as one failure: its suite crashed before writing results.
Exit status 1 when anything failed.
"""
import sys
import xml.etree.ElementTree as ET
from pathlib import Path


def count(path: Path):
    passed = failed = skipped = 0
    root = ET.parse(path).getroot()
    for case in root.iter("testcase"):
        kinds = {child.tag for child in case}
        if kinds & {"failure", "error"}:
            failed += 1
        elif "skipped" in kinds or case.get("status") == "notrun":
            skipped += 1
        else:
            passed += 1
    # rostest writes suite-level errors (e.g. a node that never came up) without test cases
    if passed + failed + skipped == 0:
        for suite in [root] + list(root.iter("testsuite")):
            failed += int(suite.get("errors", 0) or 0) + int(suite.get("failures", 0) or 0)
        if failed == 0:
            failed = 1  # a suite with no test case ran nothing: treat as broken
    return passed, failed, skipped


def main(paths):
    total = [0, 0, 0]
    for p in map(Path, paths):
        if not p.exists():
            print(f"{p.name}: MISSING (suite crashed before writing results)")
            total[1] += 1
            continue
        try:
            c = count(p)
        except ET.ParseError as exc:
            print(f"{p.name}: unreadable results ({exc})")
            total[1] += 1
            continue
        print(f"{p.name}: {c[0]} passed, {c[1]} failed, {c[2]} skipped")
        total = [a + b for a, b in zip(total, c)]
    line = f"{total[0]} passed, {total[1]} failed"
    if total[2]:
        line += f", {total[2]} skipped"
    print(line)
    return 1 if total[1] or not paths else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
