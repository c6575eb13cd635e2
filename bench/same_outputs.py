"""Do two runs of a job give the same outputs? For a change that must not change results.

    python bench/same_outputs.py OLD_DIR NEW_DIR [--ignore seconds,seconds_by_step]

Compares every JSON output the two folders share (fit.json, diagnosis.json, …; not a
job's hidden state files) number by number, by the kill-and-resume check's
:func:`motorjax.faults.interrupt.differences`: every number whose relative difference
|a − b| / max(|a|, |b|) exceeds ``--rtol``, and every key, length or text that differs
(its :data:`~motorjax.faults.interrupt.NOT_RESULTS`, the wall times and evaluation
counts, skipped). The fields ``--ignore`` are left out too. report.md files are compared line by line, their
"Converged: …, N s." timing line left out. Exit status 0 when every number agrees
within ``--rtol`` (default 1e-12) and nothing else differs, else 1.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

from motorjax.faults.interrupt import differences

TIMING_LINE = re.compile(r"\b\d+ s\.$")    # report.md's "… iterations, 302 s."


def without(value, ignore: set):
    """A JSON value with the keys ``ignore`` removed at every depth."""
    if isinstance(value, dict):
        return {k: without(v, ignore) for k, v in value.items() if k not in ignore}
    if isinstance(value, list):
        return [without(v, ignore) for v in value]
    return value


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("old")
    parser.add_argument("new")
    parser.add_argument("--ignore", default="seconds,seconds_by_step")
    parser.add_argument("--rtol", type=float, default=1e-12)
    args = parser.parse_args(argv)
    old, new, ignore = Path(args.old), Path(args.new), set(args.ignore.split(","))
    same = True
    shown = [{p.name for p in d.glob("*.json") if not p.name.startswith(".")} for d in (old, new)]
    for name in sorted(shown[0] & shown[1]):    # a job's hidden state files are not outputs
        a, b = (without(json.loads((d / name).read_text()), ignore) for d in (old, new))
        found = differences(a, b, args.rtol)
        print(f"{name}: {len(found)} differences beyond {args.rtol:g} relative")
        for line in found[:20]:
            print(f"  {line}")
        same &= not found
    if (old / "report.md").exists() and (new / "report.md").exists():
        lines = [[x for x in (d / "report.md").read_text().splitlines()
                  if not TIMING_LINE.search(x)] for d in (old, new)]
        changed = sum(x != y for x, y in zip(*lines)) + abs(len(lines[0]) - len(lines[1]))
        print(f"report.md: {changed} lines differ (the timing line left out)")
        same &= changed == 0
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
