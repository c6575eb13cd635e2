"""The built-in lattice parts as a user's mesh: a Gmsh 2.2 ``.msh`` and its
``[[housing.parts]]`` table (``python -m motorjax.flexbody.build --export-msh DIR``).

The 27-node hexahedra of :func:`motorjax.flexbody.fe.part_mesh` are written with one
physical volume per material and one physical point group per interface node (a seat's
group holds every node of its bore). Built back through :mod:`motorjax.flexbody.
mesh_part`, the part reduces to the same modes as the built-in build (tests/
test_mesh_import.py): the file is a template for describing one's own part, and the
check that the mesh path and the lattice path are the same method.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from motorjax.flexbody.fe import DEFAULT_MATERIALS, LAMINATED, HousingGeometry, assemble, \
    build_lattice, part_mesh
from motorjax.flexbody.mesh import MeshError
from motorjax.flexbody.reduce import bind_lattice_dofs, interface_nodes

POINT_TAG_BASE = 1000          # physical tags of the node groups (materials from 1)


def _toml_value(v) -> str:
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return repr(float(v)) if isinstance(v, float) else repr(v)


def part_table(name: str, mesh_file: str, modulus: dict, density: dict, ranges: dict,
               nodes, n_modes: int, max_enrichment: int | None) -> str:
    """The ``[[housing.parts]]`` TOML of an exported part."""
    lines = ["[[housing.parts]]", f"name = {_toml_value(name)}",
             f"mesh_file = {_toml_value(mesh_file)}", f"n_modes = {n_modes}"]
    if max_enrichment:
        lines.append(f"max_enrichment = {max_enrichment}")
    for m in sorted(modulus):
        lines += ["[[housing.parts.materials]]", f"name = {_toml_value(m)}",
                  f"modulus_pa = {_toml_value(float(modulus[m]))}",
                  f"poisson_ratio = {_toml_value(DEFAULT_MATERIALS[m].poisson_ratio)}",
                  f"density_kg_m3 = {_toml_value(float(density[m]))}"]
        if m in ranges:
            lines.append(f"modulus_range_pa = {_toml_value([float(x) for x in ranges[m]])}")
    for nd in nodes:
        lines += ["[[housing.parts.interfaces]]", f"name = {_toml_value(nd.name)}",
                  f'kind = "{"ring" if nd.rigid_ring else "point"}"']
        if nd.rigid_ring:
            lines.append(f"position_m = {_toml_value([float(x) for x in nd.position])}")
    return "\n".join(lines) + "\n"


def write_lattice_msh(geometry: HousingGeometry, part: str, path, nodes=None) -> list:
    """Write a built-in part's mesh (module docstring) with its interface ``nodes``
    (default :func:`~motorjax.flexbody.reduce.interface_nodes`); returns them bound to
    the lattice FE's DOFs.

    Laminated and screw-scaled materials have no plain-mesh equivalent (the stack's
    transverse shear modulus is a second parameter of one cell group, the screws'
    modulus is scaled to an M5's stiffness), so parts holding them are refused."""
    import meshio
    from skfem import MeshHex2
    from skfem.io.meshio import HEX_MAPPING

    mesh, material = part_mesh(build_lattice(geometry), part)
    plain = set(material) - set(LAMINATED) - {"screw"}
    if plain != set(material):
        raise MeshError(f"part {part!r}: materials {sorted(set(material) - plain)} (laminated "
                        "stack, scaled screws) cannot be written as a plain mesh; export KT or KTA")
    m2 = MeshHex2.from_mesh(mesh)
    hexes = m2.dofs.element_dofs[HEX_MAPPING].T
    names = sorted(set(material))
    tags = np.array([names.index(x) + 1 for x in material])
    fe = assemble(geometry, part)
    nodes = bind_lattice_dofs(fe, geometry, interface_nodes(geometry, part) if nodes is None
                              else nodes)
    # every mesh node is a DOF location of the scalar Hex2 basis: match by position
    points = m2.doflocs.T
    lookup = {tuple(np.round(p, 12)): i for i, p in enumerate(points)}
    blocks, phys, field = [meshio.CellBlock("hexahedron27", hexes)], [tags], {}
    for i, n in enumerate(names):
        field[n] = np.array([i + 1, 3])
    for k, nd in enumerate(nodes):
        locs = {tuple(np.round(fe.basis.doflocs[:, d], 12)) for d in nd.dofs}
        idx = np.array(sorted(lookup[loc] for loc in locs))
        blocks.append(meshio.CellBlock("vertex", idx[:, None]))
        phys.append(np.full(idx.size, POINT_TAG_BASE + k))
        field[nd.name] = np.array([POINT_TAG_BASE + k, 0])
    out = meshio.Mesh(points, blocks, cell_data={"gmsh:physical": phys,
                                                  "gmsh:geometrical": phys},
                      field_data=field)
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    meshio.write(tmp, out, file_format="gmsh22", binary=False)
    tmp.replace(path)
    return nodes

