"""Build reduced housing models: ``python -m motorjax.flexbody.build``.

A config with ``[[housing.parts]]`` tables describes its parts by their own meshes
(:mod:`motorjax.flexbody.mesh_part`); each is read, assembled and reduced to
``OUT/<name>.npz``. ``--mesh FILE`` reads that file instead of the part's ``mesh_file``
(one part: ``--parts NAME`` when the config has several)::

    python -m motorjax.flexbody.build --config motor.toml --out data/housing
    python -m motorjax.flexbody.build --config motor.toml --mesh frame_fine.msh --parts frame

A config without them (the Atlas) builds the built-in lattice parts described below.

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

from motorjax.cli import UsageError, run
from motorjax.flexbody.fe import ASSEMBLED, DEFAULT_MATERIALS, LAMINATED, PARTS, HousingGeometry, \
    assemble
from motorjax.flexbody.lattice_export import part_table, write_lattice_msh
from motorjax.flexbody.mesh_part import build_mesh_part, mesh_parts
from motorjax.flexbody.reduce import bind_lattice_dofs, craig_bampton, interface_nodes, save_reduced
from motorjax.load import load_config
from motorjax.parameters import config_moduli
from motorjax.schema import read_toml

PART_MASS_KG = {"KT": 0.350, "KTA": 0.400, "stator": 1.30}
SCREW_MASS_KG = 4 * 0.005
MODULUS_RANGE = {                      # declared calibration ranges [Pa]
    # covers: effective moduli of the solid simplified cups (the real die-cast covers
    # have windows and thin webs the lattice lacks, see docs/theory/flexbody.md), hence the wide range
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


def build_part(part: str, geometry: HousingGeometry, modulus: dict, density: dict,
               extra_ranges: dict | None = None):
    """The parametric reduction of a built-in part over :data:`MODULUS_RANGE` and
    ``extra_ranges`` {material: (lo, hi) [Pa]} (``--range``), those of its materials."""
    fe = assemble(geometry, part)
    ranges = {m: r for m, r in {**MODULUS_RANGE, **(extra_ranges or {})}.items()
              if m in fe.stiffness}
    return craig_bampton(fe, bind_lattice_dofs(fe, geometry, interface_nodes(geometry, part)),
                         {m: modulus[m] for m in fe.stiffness},
                         {m: density[m] for m in fe.mass}, ranges, n_modes=N_MODES[part],
                         max_enrichment=MAX_ENRICHMENT.get(part))


def _write(out: Path, name: str, reduced, t0: float) -> None:
    tmp = out / f".{name}.tmp.npz"
    save_reduced(tmp, reduced)
    tmp.replace(out / f"{name}.npz")
    print(f"{name}: {reduced.stiffness[reduced.materials[0]].shape[0]} reduced DOFs, "
          f"{len(reduced.node_names)} interface nodes, {time.perf_counter() - t0:.1f} s",
          flush=True)


def _build_mesh_parts(args, out: Path) -> None:
    parts = {p.name: p for p in mesh_parts(args.config)}
    chosen = args.parts or list(parts)
    unknown = [p for p in chosen if p not in parts]
    if unknown:
        raise UsageError(f"--parts {unknown}: not in {args.config}; its parts: {list(parts)}")
    if args.mesh and len(chosen) != 1:
        raise UsageError(f"--mesh reads one part's mesh; choose it with --parts (of {chosen})")
    for name in chosen:
        t0 = time.perf_counter()
        reduced, um = build_mesh_part(parts[name], args.config, args.mesh)
        print(f"{name}: {um.path.name}, {um.mesh.t.shape[1]} {um.cell_type} cells", flush=True)
        _write(out, name, reduced, t0)


def _build_lattice_parts(args, out: Path) -> None:
    unknown = [p for p in args.parts or () if p not in PARTS]
    if unknown:
        raise UsageError(f"--parts {unknown}: the built-in housing's parts are {list(PARTS)}")
    geometry = HousingGeometry()
    nominal, density = nominal_properties(geometry)
    calibrated = {**nominal, **config_moduli(load_config(args.config))}
    extra = parse_ranges(args.range or (), set(nominal))
    for part in args.parts or PARTS:
        t0 = time.perf_counter()
        modulus = calibrated if part in ASSEMBLED else nominal
        _write(out, part, build_part(part, geometry, modulus, density, extra), t0)


def parse_ranges(items, materials: set) -> dict:
    """{material: (lo, hi) [Pa]} of ``--range MATERIAL=LO,HI`` items: a material of the
    built-in housing whose range holds its nominal modulus."""
    out = {}
    for item in items:
        name, _, bounds = item.partition("=")
        try:
            lo, hi = (float(v) for v in bounds.split(","))
        except ValueError:
            raise UsageError(f"--range {item!r}: expected MATERIAL=LO,HI in Pa, "
                             "e.g. screw=150e9,230e9") from None
        if name not in materials:
            raise UsageError(f"--range {item!r}: no material {name!r} in the built-in "
                             f"housing; its materials: {sorted(materials)}")
        nominal = DEFAULT_MATERIALS[name].youngs_modulus
        if not 0 < lo <= nominal <= hi:
            raise UsageError(f"--range {item!r}: expected 0 < LO <= the nominal "
                             f"{nominal:.4g} Pa <= HI")
        out[name] = (lo, hi)
    return out


def _export(args, folder: Path) -> None:
    chosen = args.parts or ["KT", "KTA"]
    if set(chosen) - {"KT", "KTA"}:
        raise UsageError(f"--export-msh --parts {chosen}: only the covers KT and KTA are plain "
                         "meshes (the stator's stack is laminated, the screws scaled)")
    folder.mkdir(parents=True, exist_ok=True)
    geometry = HousingGeometry()
    modulus, density = nominal_properties(geometry)
    for part in chosen:
        nodes = write_lattice_msh(geometry, part, folder / f"{part}.msh")
        materials = (part, f"{part} skirt")
        text = part_table(part, f"{part}.msh", {m: modulus[m] for m in materials}, density,
                          {m: MODULUS_RANGE[m] for m in materials}, nodes, N_MODES[part],
                          MAX_ENRICHMENT.get(part))
        (folder / f"{part}.toml").write_text(text)
        print(f"{part}: {folder / f'{part}.msh'}, {folder / f'{part}.toml'}", flush=True)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m motorjax.flexbody.build", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="data/housing", help="output folder")
    parser.add_argument("--parts", nargs="+", help="parts to build (default: all)")
    parser.add_argument("--config", required=True,
                        help="the motor's config: its [[housing.parts]], or (built-in "
                             "housing) the calibrated [flexbody] moduli the assemblies are "
                             "expanded about")
    parser.add_argument("--mesh", help="mesh file (.msh, .inp, .bdf) for the one part built")
    parser.add_argument("--range", action="append", metavar="MATERIAL=LO,HI",
                        help="built-in housing: enrich the basis over this modulus range "
                             "[Pa] as well (repeatable; a truth's nuisance, e.g. "
                             "screw=150e9,230e9)")
    parser.add_argument("--export-msh", metavar="DIR",
                        help="write the built-in KT/KTA covers as DIR/<part>.msh with their "
                             "[[housing.parts]] table DIR/<part>.toml, and build nothing")
    args = parser.parse_args(argv)
    if args.export_msh:
        _export(args, Path(args.export_msh))
        return 0
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if "parts" in read_toml(Path(args.config)).get("housing", {}):
        if args.range:
            raise UsageError(f"--range: {args.config} describes its parts by meshes; give "
                             "each material its modulus_range_pa there")
        _build_mesh_parts(args, out)
    elif args.mesh:
        raise UsageError(f"--mesh: {args.config} has no [[housing.parts]] table to say the "
                         "mesh's materials and interface nodes (see docs/guides/own-motor.md)")
    else:
        _build_lattice_parts(args, out)
    return 0


if __name__ == "__main__":
    sys.exit(run(main))
