"""Parametric CAD of the CWRU test motor's housing, meshed by gmsh:
``python configs/cwru/frame_cad.py OUT.msh [--size M]``.

The CWRU Bearing Data Center's motor is a 2 hp Reliance Electric three-phase induction
motor with an SKF 6205-2RS at the drive end (DE) and a 6203-2RS at the fan end (FE),
accelerometers on the housing at both ends. Its drawings are not published; every
dimension below is assumed from a 2 hp, 4-pole TEFC frame of that class (NEMA 56/143T:
shaft height 3.5 in, frame diameter about 6.5 in) and says so.

Parts (OCC solids fragmented into one conformal mesh, one physical volume each):

* ``shell``: the rolled-steel frame, a tube r ∈ [R_IN, R_OUT], z ∈ [0, L];
* ``core``: the stator lamination stack pressed into it, r ∈ [R_BORE, R_IN], centred;
* ``shields``: two cast-iron end shields closing the tube, each a plate of T_SHIELD
  with a hub around its bearing bore (the bearing's outer-ring radius).

Node groups (physical surfaces and points): ``DE seat`` and ``FE seat`` (the bores,
RBE2 rings in the part table), ``DE accelerometer`` and ``FE accelerometer`` (12
o'clock on the shell, 10 mm in from each end, as the CWRU site's photo shows them), and ``armature 0`` … ``armature 11`` (points on the stator bore at mid-stack,
where the EM forces act).

The mesh is second order (10-node tetrahedra), as :mod:`motorjax.flexbody.mesh` needs.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

# assumed dimensions [m] (module docstring)
R_OUT = 0.0825          # frame outer radius (6.5 in frame diameter)
R_IN = 0.0760           # frame inner radius: a 6.5 mm rolled-steel shell
R_BORE = 0.0450         # stator bore radius (rotor about 89 mm in diameter)
L = 0.200               # frame length between the end-shield faces
L_CORE = 0.100          # stator stack length
T_SHIELD = 0.012        # end-shield plate thickness
HUB = 0.030             # hub length (both shields): the bearing's seat width and more
HUB_WALL = 0.008        # hub wall around the bore
BORE = {"DE": 0.026, "FE": 0.020}   # outer-ring radii: 6205 (52 mm OD), 6203 (40 mm OD)
ACCEL_INSET = 0.010      # accelerometers 10 mm in from each end of the shell
N_ARMATURES = 12
SIZE = 0.016            # target element size [m]


def build(path, size: float = SIZE) -> None:
    """Mesh the housing into ``path`` (Gmsh 4.1 .msh), groups as the module docstring."""
    import gmsh

    gmsh.initialize(interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("cwru_frame")
        occ = gmsh.model.occ
        shell = occ.addCylinder(0, 0, 0, 0, 0, L, R_OUT)
        shell_hole = occ.addCylinder(0, 0, 0, 0, 0, L, R_IN)
        occ.cut([(3, shell)], [(3, shell_hole)])
        z0 = 0.5 * (L - L_CORE)
        core = occ.addCylinder(0, 0, z0, 0, 0, L_CORE, R_IN)
        core_hole = occ.addCylinder(0, 0, z0, 0, 0, L_CORE, R_BORE)
        occ.cut([(3, core)], [(3, core_hole)])
        shields = []
        for end, z_plate, inward in (("FE", -T_SHIELD, 1.0), ("DE", L, -1.0)):
            plate = occ.addCylinder(0, 0, z_plate, 0, 0, T_SHIELD, R_OUT)
            z_hub = z_plate if inward > 0 else z_plate + T_SHIELD - HUB
            hub = occ.addCylinder(0, 0, z_hub, 0, 0, HUB, BORE[end] + HUB_WALL)
            bore = occ.addCylinder(0, 0, z_hub, 0, 0, HUB, BORE[end])
            solid, _ = occ.fuse([(3, plate)], [(3, hub)])
            cut, _ = occ.cut(solid, [(3, bore)])
            shields.append(cut[0][1])
        occ.synchronize()
        out, out_map = occ.fragment([(3, shell)], [(3, core)] + [(3, s) for s in shields])
        occ.synchronize()
        groups = {"shell": [t for _, t in out_map[0]], "core": [t for _, t in out_map[1]],
                  "shields": [t for m in out_map[2:] for _, t in m]}
        for name, tags in groups.items():
            gmsh.model.addPhysicalGroup(3, tags, name=name)
        for end in BORE:
            faces = [t for d, t in gmsh.model.getEntities(2) if _is_bore(d, t, BORE[end], end)]
            if not faces:
                raise RuntimeError(f"no bore surface found for {end}")
            gmsh.model.addPhysicalGroup(2, faces, name=f"{end} seat")
        points = {f"{end} accelerometer": (0.0, R_OUT, z)
                  for end, z in (("FE", ACCEL_INSET), ("DE", L - ACCEL_INSET))}
        zc = 0.5 * L
        for k in range(N_ARMATURES):
            th = (k + 0.5) * 2 * math.pi / N_ARMATURES
            points[f"armature {k}"] = (R_BORE * math.cos(th), R_BORE * math.sin(th), zc)
        for name, (x, y, z) in points.items():
            _embed_point(gmsh, name, x, y, z)
        gmsh.option.setNumber("Mesh.MeshSizeMax", size)
        gmsh.option.setNumber("Mesh.MeshSizeMin", 0.25 * size)
        gmsh.model.mesh.generate(3)
        gmsh.model.mesh.setOrder(2)
        tmp = Path(path).with_name(f".{Path(path).name}.tmp.msh")
        gmsh.write(str(tmp))
        tmp.replace(path)
    finally:
        gmsh.finalize()


def _is_bore(dim: int, tag: int, radius: float, end: str) -> bool:
    """A cylindrical face of ``radius`` on the axis at the ``end`` shield."""
    import gmsh

    if gmsh.model.getType(dim, tag) != "Cylinder":
        return False
    x0, y0, z0, x1, y1, z1 = gmsh.model.getBoundingBox(dim, tag)
    r = 0.5 * (x1 - x0)
    near = z1 <= 0.0 + 1e-9 + HUB if end == "FE" else z0 >= L - HUB - 1e-9
    return abs(r - radius) < 1e-6 and near


def _embed_point(gmsh, name: str, x: float, y: float, z: float) -> None:
    """A mesh node at (x, y, z), embedded in the surface it lies on, as a physical point."""
    best, dist = None, math.inf
    for d, t in gmsh.model.getEntities(2):
        cx, cy, cz = gmsh.model.getClosestPoint(d, t, [x, y, z])[0]
        e = math.dist((cx, cy, cz), (x, y, z))
        if e < dist:
            best, dist = t, e
    if dist > 1e-6:
        raise RuntimeError(f"{name}: ({x}, {y}, {z}) lies on no surface (nearest {dist:.3g} m)")
    p = gmsh.model.occ.addPoint(x, y, z)
    gmsh.model.occ.synchronize()
    gmsh.model.mesh.embed(0, [p], 2, best)
    gmsh.model.addPhysicalGroup(0, [p], name=name)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("out", help="the .msh file to write")
    parser.add_argument("--size", type=float, default=SIZE, help="element size [m]")
    args = parser.parse_args(argv)
    build(args.out, args.size)
    return 0


if __name__ == "__main__":
    sys.exit(main())
