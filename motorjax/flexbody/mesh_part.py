"""A housing part described by a config's ``[[housing.parts]]`` table, reduced from the
user's mesh (offline).

The tables are described in :mod:`motorjax.part_config`.

:func:`build_mesh_part` meshes nothing: it reads the mesh (:mod:`motorjax.flexbody.mesh`),
assembles it with scikit-fem and reduces it with the same parametric Craig–Bampton
method as the built-in housing (:func:`motorjax.flexbody.reduce.craig_bampton`).
"""

from __future__ import annotations

from pathlib import Path

from motorjax.flexbody.fe import Material
from motorjax.flexbody.mesh import InterfaceSpec, MeshError, UserMesh, assemble_mesh, \
    bind_interface, read_mesh
from motorjax.flexbody.reduce import ReducedModel, craig_bampton
from motorjax.part_config import MeshPart, parts_from_table
from motorjax.schema import ConfigError, read_toml


def mesh_parts(path) -> tuple[MeshPart, ...]:
    """The ``[[housing.parts]]`` of a config (module docstring), checked."""
    file = str(path)
    parts = read_toml(Path(path)).get("housing", {}).get("parts")
    if parts is None:
        raise ConfigError(f"{file}: no [[housing.parts]] table; a mesh part is described "
                          "there (see docs/guides/own-motor.md)")
    return parts_from_table(parts, file)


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
