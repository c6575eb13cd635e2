"""Do two runs of a job give the same outputs? For a change that must not change results.

    python bench/same_outputs.py OLD_DIR NEW_DIR [--ignore seconds,seconds_by_step]

Compares every JSON output the two folders share (fit.json, diagnosis.json, …; not a
job's hidden state files)
number by number and reports the largest relative difference |a − b| / max(|a|, |b|),
with where it is, and every key, length or text that differs. The wall-clock fields
(``--ignore``) are left out. report.md files are compared line by line, their
"Converged: …, N s." timing line left out. Exit status 0 when every number agrees
within ``--rtol`` (default 1e-12) and nothing else differs, else 1.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

TIMING_LINE = re.compile(r"\b\d+ s\.$")    # report.md's "… iterations, 302 s."


def compare(a, b, path: str, ignore: set, out: dict) -> None:
    """Walk two JSON values side by side, collecting the largest relative difference
    of numbers (``out["worst"]``) and the structural or text differences."""
    if isinstance(a, dict) and isinstance(b, dict):
        if set(a) - ignore != set(b) - ignore:
            out["other"].append(f"{path}: keys {sorted((set(a) ^ set(b)) - ignore)}")
        for k in sorted((set(a) & set(b)) - ignore):
            compare(a[k], b[k], f"{path}/{k}", ignore, out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out["other"].append(f"{path}: length {len(a)} against {len(b)}")
        for i, (x, y) in enumerate(zip(a, b)):
            compare(x, y, f"{path}[{i}]", ignore, out)
    elif (isinstance(a, (int, float)) and isinstance(b, (int, float))
          and not isinstance(a, bool) and not isinstance(b, bool)):
        out["numbers"] += 1
        d = 0.0 if a == b else abs(a - b) / max(abs(a), abs(b))
        if d > out["worst"][0]:
            out["worst"] = (d, path)
    elif a != b:
        out["other"].append(f"{path}: {str(a)[:60]!r} against {str(b)[:60]!r}")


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
        out = {"numbers": 0, "worst": (0.0, None), "other": []}
        compare(json.loads((old / name).read_text()), json.loads((new / name).read_text()),
                "", ignore, out)
        d, where = out["worst"]
        print(f"{name}: {out['numbers']} numbers, largest relative difference {d:.3g}"
              + (f" at {where}" if where else ""))
        for line in out["other"]:
            print(f"  differs: {line}")
        same &= d <= args.rtol and not out["other"]
    if (old / "report.md").exists() and (new / "report.md").exists():
        lines = [[x for x in (d / "report.md").read_text().splitlines()
                  if not TIMING_LINE.search(x)] for d in (old, new)]
        changed = sum(x != y for x, y in zip(*lines)) + abs(len(lines[0]) - len(lines[1]))
        print(f"report.md: {changed} lines differ (the timing line left out)")
        same &= changed == 0
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
