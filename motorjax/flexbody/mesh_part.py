"""A housing part described by a config's ``[[housing.parts]]`` table, reduced from the
user's mesh (offline).

One table per part::

    [[housing.parts]]
    name = "frame"                       # the part; its reduced model is OUT/frame.npz
    mesh_file = "meshes/frame.msh"       # Gmsh .msh, Abaqus .inp or Nastran .bdf
    n_modes = 40                         # fixed-interface modes at the expansion point
    mass_kg = 9.5                        # optional: sets the density of every material
                                         #   that gives none (the measured part mass)
    [[housing.parts.materials]]
    name = "cast iron"                   # the parameter's name
    group = "frame"                      # element group (default: the name)
    modulus_pa = 110e9                   # expansion point [Pa]
    modulus_range_pa = [80e9, 140e9]     # declared range the basis is enriched over
    poisson_ratio = 0.26
    density_kg_m3 = 7200.0               # optional with mass_kg
    [[housing.parts.interfaces]]
    name = "DE seat"                     # the interface node's name
    kind = "ring"                        # "ring" (RBE2 master) or "point"
    node_group = "DE seat"               # node group (default: the name), or
    # node_ids = [1001, 1002, ...]       #   the file's node ids (Nastran GRIDs)
    # position_m = [0.0, 0.0, 0.20]      # ring master (default: the nodes' centroid)

:func:`build_mesh_part` meshes nothing: it reads the mesh (:mod:`motorjax.flexbody.mesh`),
assembles it with scikit-fem and reduces it with the same parametric Craig–Bampton
method as the built-in housing (:func:`motorjax.flexbody.reduce.craig_bampton`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from motorjax.flexbody.fe import Material
from motorjax.flexbody.mesh import InterfaceSpec, MeshError, UserMesh, assemble_mesh, \
    bind_interface, read_mesh
from motorjax.flexbody.reduce import ReducedModel, craig_bampton
from motorjax.schema import ConfigError, build, check_value, positive, read_toml, spec


def _floats(n: int, key: str):
    def parse(value, file):
        if not isinstance(value, list) or len(value) != n:
            raise ConfigError(f"{file}: key '{key}' must be an array of {n} numbers, "
                              f"got {value!r}")
        return tuple(check_value(v, float, spec(), key, file) for v in value)
    return parse


@dataclass(frozen=True)
class MaterialSpec:
    name: str = field(metadata=spec())
    modulus_pa: float = positive("Young's modulus at the expansion point [Pa]")
    poisson_ratio: float = field(metadata=spec(0.0, 0.5, hi_open=True))
    modulus_range_pa: tuple = ()
    group: str = field(default="", metadata=spec(doc="element group; default: the name"))
    density_kg_m3: float = field(default=0.0, metadata=spec(0.0, None))


@dataclass(frozen=True)
class InterfaceTable:
    name: str = field(metadata=spec())
    kind: str = field(metadata=spec(choices=("point", "ring")))
    node_group: str = field(default="", metadata=spec(doc="default: the name"))
    node_ids: tuple = ()
    position_m: tuple | None = None


@dataclass(frozen=True)
class MeshPart:
    """One ``[[housing.parts]]`` table (module docstring)."""

    name: str = field(metadata=spec())
    mesh_file: str = field(metadata=spec())
    materials: tuple[MaterialSpec, ...] = ()
    interfaces: tuple[InterfaceTable, ...] = ()
    n_modes: int = field(default=30, metadata=spec(1, None))
    max_enrichment: int = field(default=0, metadata=spec(0, None, doc="0: no limit"))
    mass_kg: float = field(default=0.0, metadata=spec(0.0, None, doc="0: densities given"))


def _material(value, file, key):
    return build(MaterialSpec, value, key, file,
                 {"modulus_range_pa": _floats(2, f"{key}.modulus_range_pa")})


def _interface(value, file, key):
    def ids(v, f):
        if not isinstance(v, list) or not v or not all(isinstance(i, int) for i in v):
            raise ConfigError(f"{f}: key '{key}.node_ids' must be an array of node ids")
        return tuple(v)
    return build(InterfaceTable, value, key, file,
                 {"node_ids": ids, "position_m": _floats(3, f"{key}.position_m")})


def _tables(value, file, key, one):
    if not isinstance(value, list) or not value:
        raise ConfigError(f"{file}: key '{key}' must be a non-empty array of tables")
    items = tuple(one(v, file, f"{key}[{i}]") for i, v in enumerate(value))
    names = [it.name for it in items]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ConfigError(f"{file}: key '{key}': names {dup} appear more than once")
    return items


def _part(value, file, key):
    part = build(MeshPart, value, key, file, {
        "materials": lambda v, f: _tables(v, f, f"{key}.materials", _material),
        "interfaces": lambda v, f: _tables(v, f, f"{key}.interfaces", _interface)})
    if not part.materials or not part.interfaces:
        raise ConfigError(f"{file}: key '{key}': a part needs [[...materials]] and "
                          "[[...interfaces]] tables")
    return part


def mesh_parts(path) -> tuple[MeshPart, ...]:
    """The ``[[housing.parts]]`` of a config (module docstring), checked."""
    file = str(path)
    parts = read_toml(Path(path)).get("housing", {}).get("parts")
    if parts is None:
        raise ConfigError(f"{file}: no [[housing.parts]] table; a mesh part is described "
                          "there (see docs/own-motor.md)")
    return _tables(parts, file, "housing.parts", _part)


def _densities(part: MeshPart, fe, file: str) -> dict:
    """ρ per material: given, or (with ``mass_kg``) one density for the rest that makes
    the part's mass, ρ = (m − Σ_given ρ_i V_i) / Σ_rest V_j."""
    given = {m.name: m.density_kg_m3 for m in part.materials if m.density_kg_m3 > 0}
    rest = [m.name for m in part.materials if m.density_kg_m3 <= 0]
    if rest and part.mass_kg <= 0:
        raise ConfigError(f"{file}: part {part.name!r}: materials {rest} have no "
                          "density_kg_m3 and the part no mass_kg")
    if rest:
        left = part.mass_kg - sum(given[m] * fe.volume[m] for m in given)
        if left <= 0:
            raise ConfigError(f"{file}: part {part.name!r}: mass_kg = {part.mass_kg} kg is "
                              "less than the materials with a density already weigh")
        rho = left / sum(fe.volume[m] for m in rest)
        given.update({m: rho for m in rest})
    return given


def build_mesh_part(part: MeshPart, file: str, mesh_path=None) -> tuple[ReducedModel, UserMesh]:
    """Read, assemble and reduce a mesh part (module docstring). ``mesh_path`` replaces
    the part's ``mesh_file``."""
    um = read_mesh(mesh_path or part.mesh_file)
    materials = {m.name: Material(m.modulus_pa, m.poisson_ratio, m.density_kg_m3)
                 for m in part.materials}
    fe = assemble_mesh(um, part.name, materials,
                       {m.name: m.group or m.name for m in part.materials})
    density = _densities(part, fe, file)
    specs = [InterfaceSpec(i.name, i.kind, i.node_group or i.name, i.node_ids, i.position_m)
             for i in part.interfaces]
    nodes = bind_interface(fe, um, specs)
    ranges = {m.name: m.modulus_range_pa for m in part.materials if m.modulus_range_pa}
    for name, (lo, hi) in ranges.items():
        if not lo <= materials[name].youngs_modulus <= hi:
            raise ConfigError(f"{file}: part {part.name!r}, material {name!r}: modulus_pa "
                              f"{materials[name].youngs_modulus:g} lies outside its "
                              f"modulus_range_pa [{lo:g}, {hi:g}]")
    reduced = craig_bampton(fe, nodes, {m: materials[m].youngs_modulus for m in fe.stiffness},
                            density, ranges, n_modes=part.n_modes,
                            max_enrichment=part.max_enrichment or None, spd=True)
    return reduced, um


__all__ = ["MeshError", "MeshPart", "build_mesh_part", "mesh_parts"]
