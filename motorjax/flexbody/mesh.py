"""A housing part from the user's own mesh (offline: meshio, scikit-fem).

:func:`read_mesh` reads a Gmsh ``.msh`` (2.2 or 4.1), Abaqus ``.inp`` or Nastran
``.bdf`` file through meshio and keeps its second-order solid cells:

================  ===========================  =========================================
meshio cell       scikit-fem mesh and element  geometry
================  ===========================  =========================================
``tetra10``       MeshTet2, ElementTetP2       quadratic (curved edges followed)
``hexahedron27``  MeshHex2, ElementHex2        quadratic (curved edges followed)
``hexahedron20``  MeshHex1, ElementHexS2       trilinear: the mid-edge nodes must sit at
                                               the edge midpoints (else refused)
================  ===========================  =========================================

First-order solids are refused: a linear tetrahedron locks in bending, and a part's
first modes come out far too stiff.

Element groups become materials: a Gmsh physical volume, an Abaqus ``*ELSET`` or
element block, a Nastran property (``PSOLID 3`` for PID 3). Node groups become
interface nodes: a Gmsh physical point or surface (the nodes of its cells), an Abaqus
``*NSET``, or Nastran GRID ids given in the part's config (:mod:`motorjax.flexbody.
mesh_part`). A one-node group is a point (its x, y, z DOFs); a group of many nodes is
an RBE2 ring tied to a master (a bearing seat's bore).

:func:`assemble_mesh` then builds the same per-material unit matrices as the built-in
lattice (:func:`motorjax.flexbody.fe.assemble_cells`), which
:func:`motorjax.flexbody.reduce.craig_bampton` reduces.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from motorjax.errors import InputError
from motorjax.flexbody.fe import FEModel, assemble_cells, dof_components
from motorjax.flexbody.reduce import InterfaceNode

SOLIDS = ("tetra10", "hexahedron27", "hexahedron20")
FIRST_ORDER = ("tetra", "hexahedron", "wedge", "pyramid", "wedge15", "pyramid13")
SUFFIXES = {".msh": "gmsh", ".inp": "abaqus", ".bdf": "nastran", ".nas": "nastran"}
# quadrature points per direction (2n − 1 exact): hexahedra as the built-in lattice
# (exact for straight-edged Hex2 mass and stiffness); P2 tetrahedra to degree 4, exact
# for the mass on straight-edged cells
INTORDER = {"tetra10": 4, "hexahedron27": 5, "hexahedron20": 5}
DIMENSION = {"vertex": 0, "line": 1, "line3": 1, "triangle": 2, "triangle6": 2, "quad": 2,
             "quad8": 2, "quad9": 2}      # of the lower-dimensional cells of node groups
NODE_TOL_M = 1e-9      # a node and a DOF location closer than this are the same point


class MeshError(InputError):
    """A mesh file or its groups are wrong; the message names the file and the group."""


@dataclass(frozen=True)
class UserMesh:
    """A user's solid mesh, ready to assemble.

    points: (n, 3) every node [m]; blocks: {group: indices of the solid cells};
    node_sets: {group: node indices}; node_ids: each node's id in the file (Nastran
    GRID ids; 1-based order otherwise)."""

    path: Path
    cell_type: str
    mesh: object
    element: object
    points: np.ndarray
    blocks: dict
    node_sets: dict
    node_ids: np.ndarray


def _meshio_read(path: Path):
    import meshio

    if not path.is_file():
        raise MeshError(f"{path}: no such mesh file")
    fmt = SUFFIXES.get(path.suffix.lower())
    if fmt is None:
        raise MeshError(f"{path}: unknown mesh format {path.suffix!r}; expected one of "
                        f"{sorted(SUFFIXES)} (Gmsh, Abaqus, Nastran)")
    try:
        return meshio.read(path, file_format=fmt)
    except Exception as exc:         # meshio's own errors are ReadError, KeyError, ...
        raise MeshError(f"{path}: not a readable {fmt} mesh ({type(exc).__name__}: "
                        f"{exc})") from None


def _solid_type(path: Path, m) -> str:
    types = {c.type for c in m.cells}
    solids = types & set(SOLIDS)
    if len(solids) != 1:
        low = sorted(types & set(FIRST_ORDER))
        hint = (f"; its first-order solids {low} are too stiff in bending: remesh with "
                "second-order elements") if low else ""
        raise MeshError(f"{path}: expected solid cells of one second-order type "
                        f"{list(SOLIDS)}, found {sorted(types)}{hint}")
    return solids.pop()


def _cell_groups(path: Path, m, solid: str) -> tuple[dict, dict]:
    """({group: solid cell indices}, {group: node indices}) from the file's groups."""
    offsets, start = [], 0
    for block in m.cells:
        offsets.append(start)
        start += len(block.data) if block.type == solid else 0
    blocks, nodes = {}, {}

    def add(name, b, idx):
        block = m.cells[b]
        idx = np.asarray(idx, dtype=int)
        if block.type == solid:
            blocks.setdefault(name, []).append(offsets[b] + idx)
        else:
            nodes.setdefault(name, []).append(block.data[idx].ravel())

    if m.cell_sets:                              # Gmsh 4.1 physical groups, Abaqus sets
        for name, per_block in m.cell_sets.items():
            if name.startswith("gmsh:"):        # meshio's bookkeeping, not a user group
                continue
            for b, idx in enumerate(per_block):
                if idx is not None and len(idx):
                    add(name, b, idx)
    elif "gmsh:physical" in m.cell_data:         # Gmsh 2.2: tags and $PhysicalNames
        names = {(int(tag), int(dim)): nm for nm, (tag, dim) in m.field_data.items()}
        for b, tags in enumerate(m.cell_data["gmsh:physical"]):
            dim = 3 if m.cells[b].type == solid else DIMENSION.get(m.cells[b].type, -1)
            for tag in np.unique(tags):
                add(names.get((int(tag), dim), f"physical {tag}"), b, np.flatnonzero(tags == tag))
    if "nastran:ref" in m.cell_data:             # Nastran: the solid's property id
        for b, pid in enumerate(m.cell_data["nastran:ref"]):
            if m.cells[b].type == solid:
                for p in np.unique(pid):
                    add(f"PSOLID {int(p)}", b, np.flatnonzero(pid == p))
    if not blocks:                               # an ungrouped mesh: one material
        blocks["all"] = [np.arange(start)]
    for name, idx in (m.point_sets or {}).items():
        nodes.setdefault(name, []).append(np.asarray(idx, dtype=int))
    return ({k: np.unique(np.concatenate(v)) for k, v in blocks.items()},
            {k: np.unique(np.concatenate(v)) for k, v in nodes.items()})


def _skfem_mesh(path: Path, solid: str, points: np.ndarray, cells: np.ndarray):
    from skfem import ElementHex2, ElementHexS2, ElementTetP2, MeshHex1, MeshHex2, MeshTet2
    from skfem.io.meshio import INV_HEX_MAPPING

    if solid == "tetra10":
        return MeshTet2(points.T.copy(), cells.T.copy()), ElementTetP2()
    if solid == "hexahedron27":
        return MeshHex2(points.T.copy(), cells[:, INV_HEX_MAPPING].T.copy()), ElementHex2()
    # hexahedron20: meshio (VTK) order, 8 corners then the 12 edges 01 12 23 30 45 56 67
    # 74 04 15 26 37; scikit-fem's serendipity element places them at edge midpoints
    edges = [(0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6), (6, 7), (7, 4),
             (0, 4), (1, 5), (2, 6), (3, 7)]
    mid = 0.5 * (points[cells[:, [a for a, _ in edges]]] + points[cells[:, [b for _, b in edges]]])
    off = np.linalg.norm(points[cells[:, 8:]] - mid, axis=-1)
    size = np.linalg.norm(points[cells[:, 6]] - points[cells[:, 0]], axis=-1)
    worst = int(np.argmax(off.max(axis=1) / size))
    if off[worst].max() > 1e-6 * size[worst]:
        raise MeshError(f"{path}: 20-node hexahedron {worst} has a curved edge (a mid-edge "
                        f"node {off[worst].max():.3g} m off the midpoint); only straight-"
                        "edged 20-node hexahedra are supported: use 27-node hexahedra "
                        "(Gmsh) or 10-node tetrahedra for curved parts")
    corners = cells[:, :8]
    used, inverse = np.unique(corners, return_inverse=True)
    t = inverse.reshape(corners.shape)[:, INV_HEX_MAPPING[:8]]
    return MeshHex1(points[used].T.copy(), t.T.copy()), ElementHexS2()


def read_mesh(path) -> UserMesh:
    """Read a solid mesh and its groups (module docstring). Raises :class:`MeshError`
    naming the file and what is wrong."""
    path = Path(path)
    m = _meshio_read(path)
    solid = _solid_type(path, m)
    points = np.asarray(m.points, dtype=float)
    if points.shape[1] != 3:
        raise MeshError(f"{path}: expected 3D node coordinates, found {points.shape[1]}D")
    cells = np.concatenate([c.data for c in m.cells if c.type == solid])
    blocks, node_sets = _cell_groups(path, m, solid)
    ids = getattr(m, "points_id", None)
    node_ids = np.asarray(ids, dtype=int) if ids is not None else np.arange(1, len(points) + 1)
    mesh, element = _skfem_mesh(path, solid, points, cells)
    return UserMesh(path, solid, mesh, element, points, blocks, node_sets, node_ids)


def cell_materials(um: UserMesh, material_blocks: dict) -> np.ndarray:
    """Each solid cell's material, from {material: group}: every cell in exactly one
    of the named groups."""
    n = um.mesh.t.shape[1]
    out = np.full(n, None, dtype=object)
    for mat, group in material_blocks.items():
        if group not in um.blocks:
            raise MeshError(f"{um.path}: material {mat!r} names element group {group!r}, "
                            f"which the mesh lacks; its element groups: {sorted(um.blocks)}")
        cells = um.blocks[group]
        taken = out[cells] != None  # noqa: E711 (element-wise)
        if taken.any():
            raise MeshError(f"{um.path}: element groups of materials {out[cells][taken][0]!r} "
                            f"and {mat!r} overlap in {int(taken.sum())} cells; each cell "
                            "needs one material")
        out[cells] = mat
    free = np.flatnonzero(out == None)  # noqa: E711
    if free.size:
        groups = sorted(g for g, c in um.blocks.items() if np.isin(c, free).any())
        raise MeshError(f"{um.path}: {free.size} cells have no material (element groups "
                        f"without one: {groups or 'none: the cells are in no group'})")
    return out


def assemble_mesh(um: UserMesh, name: str, materials: dict, material_blocks: dict) -> FEModel:
    """Unit-material matrices of the user mesh: materials {name: Material} (Poisson
    ratios used), material_blocks {material: element group}."""
    return assemble_cells(name, um.mesh, um.element, INTORDER[um.cell_type],
                          cell_materials(um, material_blocks), materials)


def _dofs_at(tree, comp: np.ndarray, um: UserMesh, nodes: np.ndarray, what: str) -> np.ndarray:
    """The x, y, z FE DOFs at each node (n, 3); ``tree``: a KD-tree of the basis' DOF
    locations, ``comp``: each DOF's component (:func:`dof_components`)."""
    dist, idx = tree.query(um.points[nodes], k=3)
    ok = dist <= NODE_TOL_M
    out = []
    for c in range(3):
        pick = np.where(ok & (comp[idx] == c), idx, -1).max(axis=1)
        bad = np.flatnonzero(pick < 0)
        if bad.size:
            j = nodes[bad[0]]
            raise MeshError(f"{um.path}: {what}: node {um.node_ids[j]} at "
                            f"{tuple(np.round(um.points[j], 9))} m is on no solid element")
        out.append(pick)
    return np.stack(out, axis=1)


@dataclass(frozen=True)
class InterfaceSpec:
    """An interface node of a mesh part: a node group or Nastran GRID ids, a point or an
    RBE2 ring (master at ``position_m``, or the ring nodes' centroid)."""

    name: str
    kind: str                       # "point" | "ring"
    node_set: str | None = None
    grid_ids: tuple[int, ...] = ()
    position_m: tuple[float, float, float] | None = None


def _nodes_of(um: UserMesh, spec: InterfaceSpec) -> np.ndarray:
    if spec.grid_ids:
        lookup = {int(i): k for k, i in enumerate(um.node_ids)}
        missing = [g for g in spec.grid_ids if g not in lookup]
        if missing:
            raise MeshError(f"{um.path}: interface {spec.name!r}: node ids {missing} are "
                            "not in the mesh")
        return np.asarray([lookup[g] for g in spec.grid_ids])
    if spec.node_set not in um.node_sets:
        raise MeshError(f"{um.path}: interface {spec.name!r} names node group "
                        f"{spec.node_set!r}, which the mesh lacks; its node groups: "
                        f"{sorted(um.node_sets)}")
    return um.node_sets[spec.node_set]


def bind_interface(fe: FEModel, um: UserMesh, specs: list[InterfaceSpec]) -> list[InterfaceNode]:
    """The part's interface nodes with their FE DOFs (a point's 3, a ring's all)."""
    from scipy.spatial import cKDTree

    tree, comp = cKDTree(fe.basis.doflocs.T), dof_components(fe.basis)
    out = []
    for spec in specs:
        nodes = _nodes_of(um, spec)
        what = f"interface {spec.name!r}"
        dofs = _dofs_at(tree, comp, um, nodes, what)
        if spec.kind == "point":
            if nodes.size != 1:
                raise MeshError(f"{um.path}: {what} is a point but its node group has "
                                f"{nodes.size} nodes; give one node, or kind = \"ring\"")
            out.append(InterfaceNode(spec.name, tuple(float(v) for v in um.points[nodes[0]]),
                                     False, tuple(int(d) for d in dofs[0])))
        else:
            if nodes.size < 3:
                raise MeshError(f"{um.path}: {what} is a ring but its node group has "
                                f"{nodes.size} nodes; a rigid ring needs 3 or more")
            centre = (um.points[nodes].mean(axis=0) if spec.position_m is None
                      else np.asarray(spec.position_m, dtype=float))
            out.append(InterfaceNode(spec.name, tuple(float(v) for v in centre), True,
                                     tuple(int(d) for d in np.sort(dofs.ravel()))))
    points = np.asarray([nd.position for nd in out if not nd.rigid_ring])
    spread = np.linalg.matrix_rank(points[1:] - points[0], tol=1e-6) if len(points) > 1 else 0
    if not any(nd.rigid_ring for nd in out) and spread < 2:
        raise MeshError(f"{um.path}: interfaces {[s.name for s in specs]} leave the part free "
                        "to rotate about them (a Craig–Bampton basis needs its rigid motion "
                        "fixed by the interface): add a ring, or three points not on a line")
    return out
