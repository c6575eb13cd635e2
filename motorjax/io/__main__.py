"""Measurement sets: ``python -m motorjax.io check DIR`` and ``import-mat``.

``check DIR`` reads every record through the same path the fit uses, prints a table of
the set (id, kind, part, response, reference, rpm, role, points, abscissa range, unit)
and exits with status 2 and a message naming the file, record and field on the first
bad one.

``import-mat FILE --var NAME --fs HZ --unit g|m/s^2 (--rpm RPM | --rpm-var NAME)
--config CFG --sensor NAME --role fit|heldout --out DIR`` adds a MAT file's vector to the
set in DIR as a running time record at the config's sensor (:mod:`motorjax.io.mat`):
the rate and the unit as given, the speed as given or read from the file's variable.
DIR is a new folder or a set of time records import-mat wrote; it is rewritten whole,
atomically. Exit status: 0 done, 2 bad input.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from motorjax.cli import run
from motorjax.io.manifest import read_set
from motorjax.io.mat import UNITS, add_records, mat_scalar, time_record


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


def import_mat(args) -> int:
    """``import-mat`` (module docstring)."""
    from motorjax.load import load_config
    from motorjax.rig import sensor_channel

    cfg = load_config(args.config)
    number, position, axis = sensor_channel(cfg, args.sensor)
    rpm = args.rpm if args.rpm is not None else mat_scalar(args.file, args.rpm_var)
    rec = time_record(args.file, args.var, fs_hz=args.fs, unit=args.unit, rpm=rpm,
                      response=(args.sensor, axis), role=args.role, record_id=args.id)
    mset = add_records(args.out, [rec], {args.sensor: (number, position)},
                       name=Path(args.out).name, description="time records imported from "
                       "MAT files (python -m motorjax.io import-mat)")
    print(f"{rec.id}: {rec.data.size} samples at {args.fs:g} Hz ({rec.x[-1]:.3f} s), "
          f"{rpm:g} RPM, {args.sensor}:{axis}, role {args.role}; {args.out} now has "
          f"{len(mset.records)} records")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m motorjax.io", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    check = sub.add_parser("check", help="validate a measurement set and print its table")
    check.add_argument("folder", help="measurement set folder (manifest.toml + UFF files)")
    imp = sub.add_parser("import-mat", help="add a MAT file's vector to a measurement set as "
                                           "a running time record")
    imp.add_argument("file", help="MAT file (MATLAB 5 to 7.2)")
    imp.add_argument("--var", required=True, help="the vector's variable name")
    imp.add_argument("--fs", type=float, required=True, help="its sampling rate [Hz]")
    imp.add_argument("--unit", required=True, choices=sorted(UNITS),
                     help="its unit (g is converted to m/s², × 9.80665)")
    speed = imp.add_mutually_exclusive_group(required=True)
    speed.add_argument("--rpm", type=float, help="the shaft speed [RPM]")
    speed.add_argument("--rpm-var", help="the file's variable that holds the speed [RPM]")
    imp.add_argument("--config", required=True, help="the motor's config: its sensors")
    imp.add_argument("--sensor", required=True, help="the [[sensors]] name it was measured at")
    imp.add_argument("--role", required=True, choices=("fit", "heldout"))
    imp.add_argument("--out", required=True, help="measurement set folder to add it to")
    imp.add_argument("--id", help="the record id (default time/RPM/SENSOR/FILE/VAR)")
    args = parser.parse_args(argv)
    if args.command == "import-mat":
        return import_mat(args)
    mset = read_set(args.folder)
    print(f"{mset.name}: {len(mset.records)} records"
          f"{' (synthetic)' if mset.synthetic else ''}, {len(mset.nodes)} nodes")
    print(table(mset))
    print("ok")
    return 0


if __name__ == "__main__":
    sys.exit(run(main))
