"""Build the shipped reduced housing models: ``python -m motorjax.flexbody.build``.

For each part (KT, KTA, stator; the welded assembly as hammer-tested, and as the
motor's housing with its bearing seats) it meshes the simplified geometry
(:mod:`motorjax.flexbody.fe`), reduces it by the parametric Craig–Bampton method
(:mod:`motorjax.flexbody.reduce`) over the declared modulus ranges, and writes
``OUT/<part>.npz``. Regenerate the shipped files with

    python -m motorjax.flexbody.build --config configs/atlas.toml --out data/housing

The lone parts are expanded about the nominal materials, where their calibration
(:mod:`motorjax.flexbody.calibrate`) starts; the two assemblies about the config's
calibrated moduli, where they are used: expanded about the nominal materials (covers at
70 GPa against the calibrated 4-50 GPa), the welded housing's first modes came out
23-28 % above its own full FE.

Densities follow from the masses, as in the thesis (Sections 4.2.1–4.2.3): KT 0.350 kg
and KTA 0.400 kg (measured); the stator's laminations are steel (7650 kg/m³) and the
armature material takes the rest of an assumed 1.30 kg stator (50 laminations of a
106 mm stator plus copper windings; the thesis does not give the stator mass); each
screw column weighs 5 g (an M5 × 80 mm screw).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from motorjax.cli import run
from motorjax.flexbody.fe import ASSEMBLED, DEFAULT_MATERIALS, LAMINATED, PARTS, HousingGeometry, \
    assemble
from motorjax.flexbody.reduce import craig_bampton, interface_nodes, save_reduced
from motorjax.load import load_config
from motorjax.parameters import config_moduli

PART_MASS_KG = {"KT": 0.350, "KTA": 0.400, "stator": 1.30}
SCREW_MASS_KG = 4 * 0.005
MODULUS_RANGE = {                      # declared calibration ranges [Pa]
    # covers: effective moduli of the solid simplified cups (the real die-cast covers
    # have windows and thin webs the lattice lacks, see docs/flexbody.md), hence the wide range
    "KT": (2e9, 105e9), "KTA": (2e9, 105e9), "KT skirt": (2e9, 105e9),
    "KTA skirt": (2e9, 105e9),
    "KT joint": (0.5e9, 105e9), "KTA joint": (0.5e9, 105e9),   # joint_compliance effect
    "steel": (150e9, 230e9), "armature": (2e9, 150e9),
    # the stack's transverse shear modulus G_t, up to isotropic at 230 GPa (230/2.6 = 88 GPa)
    "lamination shear": (5e9, 90e9),
}
# fixed-interface modes at the expansion point, so that the modes below 3.5 kHz are within
# 0.5 % of full FE: the assembly needs 60, the seated housing 120 (60 left its sixth mode
# 1.5 % high, 30 its third 4 %)
N_MODES = {"KT": 30, "KTA": 30, "stator": 30, "assembly": 60, "housing": 120}
MAX_ENRICHMENT = {"assembly": 60, "housing": 60}   # SVD-compressed: 165 / 237 reduced DOFs


def nominal_properties(geometry: HousingGeometry) -> tuple[dict, dict]:
    """Nominal moduli [Pa] and the densities [kg/m³] that give the part masses."""
    vol = assemble(geometry, "assembly").volume
    modulus = {m: DEFAULT_MATERIALS[m].youngs_modulus for m in vol}
    steel = DEFAULT_MATERIALS["steel"].density
    cover = {c: PART_MASS_KG[c] / (vol[c] + vol[f"{c} skirt"] + vol[f"{c} joint"])
             for c in ("KT", "KTA")}
    density = {f"{c}{region}": cover[c] for c in ("KT", "KTA")
               for region in ("", " skirt", " joint")}
    density.update(steel=steel, screw=SCREW_MASS_KG / vol["screw"],
                   armature=(PART_MASS_KG["stator"] - steel * vol["steel"]) / vol["armature"])
    for shear in LAMINATED.values():        # stiffness only: its (zero) mass matrix ignores ρ
        density[shear] = DEFAULT_MATERIALS[shear].density
    return modulus, density


def build_part(part: str, geometry: HousingGeometry, modulus: dict, density: dict):
    fe = assemble(geometry, part)
    ranges = {m: r for m, r in MODULUS_RANGE.items() if m in fe.stiffness}
    return craig_bampton(fe, geometry, interface_nodes(geometry, part),
                         {m: modulus[m] for m in fe.stiffness},
                         {m: density[m] for m in fe.mass}, ranges, n_modes=N_MODES[part],
                         max_enrichment=MAX_ENRICHMENT.get(part))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m motorjax.flexbody.build", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="data/housing", help="output folder")
    parser.add_argument("--parts", nargs="+", default=list(PARTS), choices=PARTS)
    parser.add_argument("--config", required=True,
                        help="config whose calibrated [flexbody] moduli the assemblies are "
                             "expanded about")
    args = parser.parse_args(argv)
    geometry = HousingGeometry()
    nominal, density = nominal_properties(geometry)
    calibrated = {**nominal, **config_moduli(load_config(args.config))}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for part in args.parts:
        t0 = time.perf_counter()
        modulus = calibrated if part in ASSEMBLED else nominal
        reduced = build_part(part, geometry, modulus, density)
        tmp = out / f".{part}.tmp.npz"
        save_reduced(tmp, reduced)
        tmp.replace(out / f"{part}.npz")
        print(f"{part}: {reduced.stiffness[reduced.materials[0]].shape[0]} reduced DOFs, "
              f"{len(reduced.node_names)} interface nodes, {time.perf_counter() - t0:.1f} s",
              flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(run(main))
