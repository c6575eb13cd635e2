"""Validate a measurement set: ``python -m motorjax.io check DIR``.

Reads every record through the same path the fit uses, prints a table of the set
(id, kind, part, response, reference, rpm, role, points, abscissa range, unit) and
exits with status 2 and a message naming the file, record and field on the first
bad one.
"""

from __future__ import annotations

import argparse
import sys

from motorjax.cli import run
from motorjax.io.manifest import read_set


def table(mset) -> str:
    head = ("id", "kind", "part", "response", "reference", "rpm", "role", "points", "x range",
            "unit")
    rows = [head]
    for r in mset.records:
        rows.append((r.id, r.kind, r.part, ":".join(r.response),
                     ":".join(r.reference) if r.reference else "-",
                     "-" if r.rpm is None else f"{r.rpm:.0f}", r.role, str(r.x.size),
                     f"{r.x[0]:g}–{r.x[-1]:g} {'s' if r.kind == 'time' else 'Hz'}", r.unit))
    widths = [max(len(row[i]) for row in rows) for i in range(len(head))]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(row, widths)) for row in rows)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m motorjax.io", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    check = sub.add_parser("check", help="validate a measurement set and print its table")
    check.add_argument("folder", help="measurement set folder (manifest.toml + UFF files)")
    args = parser.parse_args(argv)
    mset = read_set(args.folder)
    print(f"{mset.name}: {len(mset.records)} records"
          f"{' (synthetic)' if mset.synthetic else ''}, {len(mset.nodes)} nodes")
    print(table(mset))
    print("ok")
    return 0


if __name__ == "__main__":
    sys.exit(run(main))
