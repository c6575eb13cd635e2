"""``python -m motorjax.flexbody.calibrate CONFIG --part {KT,KTA,stator}``: calibrate a
part's moduli to its measured natural frequencies (:mod:`motorjax.flexbody.calibration`)."""

from __future__ import annotations

import argparse
import json
import sys
import tomllib
from pathlib import Path

from motorjax.cli import run
from motorjax.errors import InputError
from motorjax.flexbody.calibration import FREE_MATERIALS, calibrate_part
from motorjax.flexbody.housing import load_part
from motorjax.load import load_config


def main(argv: list[str] | None = None) -> int:
    """``python -m motorjax.flexbody.calibrate CONFIG --part {KT,KTA,stator}``: fit the
    part's moduli to its measured frequencies (``--reference``, default the thesis'
    Tables 4.2–4.4 in data/atlas_reference.toml) and print the table and the moduli."""
    parser = argparse.ArgumentParser(prog="python -m motorjax.flexbody.calibrate",
                                     description=main.__doc__)
    parser.add_argument("config")
    parser.add_argument("--part", required=True, choices=tuple(FREE_MATERIALS))
    parser.add_argument("--reference", default=None,
                        help="TOML with [modal] <part>_measured_hz (default: data/atlas_reference.toml)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    ref_path = Path(args.reference) if args.reference else \
        Path(args.config).resolve().parent.parent / "data" / "atlas_reference.toml"
    try:
        with open(ref_path, "rb") as fh:
            modal = tomllib.load(fh)["modal"]
        measured = modal[f"{args.part.lower()}_measured_hz"]
        out_of_plane = modal["stator_out_of_plane_hz"] if args.part == "stator" else None
    except (FileNotFoundError, KeyError) as exc:
        raise InputError(f"{ref_path}: no [modal] {args.part.lower()}_measured_hz or "
                         f"stator_out_of_plane_hz ({exc})") from None
    cfg = load_config(args.config)
    reduced, body, e, rho = load_part(cfg, args.part)
    cal = calibrate_part(body, e, rho, args.part, measured, out_of_plane)
    if args.json:
        print(json.dumps({"part": args.part, "modulus_pa": {m: cal.modulus[m] for m in
                                                             FREE_MATERIALS[args.part]},
                          "pairing": cal.pairing, "measured_hz": cal.measured_hz.tolist(),
                          "model_hz": cal.model_hz_after.tolist(),
                          "error_percent": cal.error_percent.tolist(),
                          "sources": list(cal.sources), "converged": cal.converged}))
    else:
        print(cal.table(f"{args.part}: measured vs calibrated model (model modes from 1)"))
        for m in FREE_MATERIALS[args.part]:
            print(f"{m.lower().replace(' ', '_')}_modulus_pa = {cal.modulus[m]:.6e}")
    return 0 if cal.converged else 1


if __name__ == "__main__":
    sys.exit(run(main))
