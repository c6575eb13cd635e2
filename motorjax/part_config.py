"""The ``[[housing.parts]]`` tables of a config: a housing part reduced from the user's
mesh, its named materials and its interface nodes (the schema only; the build is
:mod:`motorjax.flexbody.mesh_part`'s).

One table per part::

    [[housing.parts]]
    name = "frame"                       # the part; its reduced model is OUT/frame.npz
    mesh_file = "meshes/frame.msh"       # Gmsh .msh, Abaqus .inp or Nastran .bdf
    n_modes = 40                         # fixed-interface modes at the expansion point
    mass_kg = 9.5                        # optional: sets the density of every material
                                         #   that gives none (the measured part mass)
    [[housing.parts.materials]]
    name = "cast iron"                   # its modulus parameter: housing.frame.cast iron...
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
"""

from __future__ import annotations

from dataclasses import dataclass, field

from motorjax.schema import ConfigError, build, check_value, positive, spec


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


def named_tables(value, file, key, one):
    if not isinstance(value, list) or not value:
        raise ConfigError(f"{file}: key '{key}' must be a non-empty array of tables")
    items = tuple(one(v, file, f"{key}[{i}]") for i, v in enumerate(value))
    names = [it.name for it in items]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ConfigError(f"{file}: key '{key}': names {dup} appear more than once")
    return items


def part_from_table(value, file, key):
    part = build(MeshPart, value, key, file, {
        "materials": lambda v, f: named_tables(v, f, f"{key}.materials", _material),
        "interfaces": lambda v, f: named_tables(v, f, f"{key}.interfaces", _interface)})
    if not part.materials or not part.interfaces:
        raise ConfigError(f"{file}: key '{key}': a part needs [[...materials]] and "
                          "[[...interfaces]] tables")
    return part



def parts_from_table(value, file: str) -> tuple[MeshPart, ...]:
    """The ``[[housing.parts]]`` array of a config file, each part checked."""
    return named_tables(value, file, "housing.parts", part_from_table)
