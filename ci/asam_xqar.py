#!/usr/bin/env python3
"""Reads ASAM Quality Checker result files (.xqar) and counts their issues by level.

The checkers (asam-qc-openscenarioxml, asam-qc-opendrive) exit 0 even when they find issues,
so the result file is what tells: each <Issue> carries a level (qc-baselib's IssueSeverity:
1 error, 2 warning, 3 information), each <Checker> a status (completed, skipped, error).

Usage: asam_xqar.py RESULT.xqar...
Prints one line per file: errors, warnings, information, checkers completed/skipped/failed,
and every error and warning with its rule and message. Exits 1 when any file has an error or
warning issue, a checker that ended in an internal error, or no completed checker at all.
"""
import sys
import xml.etree.ElementTree as ET

LEVELS = {"1": "error", "2": "warning", "3": "information"}


def summarise(path):
    """(counts, problems, bad) of one result file."""
    root = ET.parse(path).getroot()
    counts = {"error": 0, "warning": 0, "information": 0}
    status = {"completed": 0, "skipped": 0, "error": 0}
    problems = []
    for checker in root.iter("Checker"):
        st = checker.get("status", "")
        status[st] = status.get(st, 0) + 1
        if st == "error":
            problems.append(f"  checker {checker.get('checkerId')}: {checker.get('summary')}")
        for issue in checker.iter("Issue"):
            level = LEVELS.get(issue.get("level", ""), "unknown")
            counts[level] = counts.get(level, 0) + 1
            if level in ("error", "warning", "unknown"):
                where = "; ".join(
                    loc.get("description", "") for loc in issue.iter("Locations")
                )
                problems.append(
                    f"  {level} {issue.get('ruleUID')}: {issue.get('description')} {where}"
                )
    bad = (
        counts["error"] + counts["warning"] + counts.get("unknown", 0) > 0
        or status["error"] > 0
        or status["completed"] == 0
    )
    return counts, status, problems, bad


def main(paths):
    if not paths:
        print("usage: asam_xqar.py RESULT.xqar...", file=sys.stderr)
        return 2
    failed = 0
    for path in paths:
        try:
            counts, status, problems, bad = summarise(path)
        except (OSError, ET.ParseError) as e:
            print(f"{path}: cannot read the result file: {e}")
            failed += 1
            continue
        print(
            f"{path}: {counts['error']} errors, {counts['warning']} warnings, "
            f"{counts['information']} information; checkers {status['completed']} completed, "
            f"{status['skipped']} skipped, {status['error']} failed"
        )
        for p in problems:
            print(p)
        failed += bad
    print(f"{len(paths)} result files, {failed} with errors or warnings")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
