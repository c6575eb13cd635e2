"""Finite-element models of the Atlas housing parts (offline: numpy, scipy, scikit-fem).

All parts live on one structured cylindrical lattice (r, θ, z). A part is a set of
lattice cells; every cell is a hexahedron with straight edges between the lattice
points (x = r cos θ, y = r sin θ), meshed with 27-node quadratic hexahedra
(scikit-fem ``ElementHex2``). Parts assembled from the same lattice share their nodes
where they touch: that is the thesis' welded interface (Section 4.2.4).

Simplified geometry (every dimension in :class:`HousingGeometry`, metres):

* **stator**: a yoke ring r ∈ [r_yoke_in, r_out] (laminated steel, one homogeneous
  material as in the thesis) with four square corners out to 60 mm over ±26.25° (the
  laminations carry pins at their corners; the corners split the n = 2 ring pair as
  the measured 986/1516 Hz modes require) and 12 teeth r ∈ [r_tooth_tip, r_yoke_in] of the separate
  "armature" material (teeth + windings + insulation smeared, Section 4.2.3), axial
  length ``stack_length``;
* **KTA / KT covers**: cups at either end: a plate of ``plate_thickness`` from the
  bearing seat r_seat to r_out, a skirt r ∈ [r_yoke_in, r_out] of ``skirt_height`` that
  sits on the yoke's end face (its own material, "KT skirt"/"KTA skirt": the real
  die-cast covers have windows and ribs in the plate that the solid lattice lacks, so
  plate and skirt get separate effective moduli, with one density per cover; in the
  assembly the skirt's cell layer on the yoke is the "KT joint"/"KTA joint" material,
  equal to the skirt when welded and softer for the ``joint_compliance`` effect), a hub r ∈ [r_seat, r_hub] of ``hub_length`` around the
  bearing seat, and 4 screw lugs r ∈ [r_out, r_lug];
* **screws**: 4 columns of "screw" material r ∈ [r_out, r_lug] joining the lugs of the
  two covers (beam-like, no pretension; their modulus is scaled so that the column's
  axial stiffness EA equals an M5 screw's, see ``screw_area``).

Materials are isotropic; each has its own Young's modulus E and density ρ, so that the
stiffness and mass matrices are exactly linear in them: K(θ) = Σ_m E_m K_m,
M(θ) = Σ_m ρ_m M_m (the parametric form the reduction keeps).

The laminated stack is the one exception (:data:`LAMINATED`): 50 sheets held by four
pins and friction shear far less across the sheets than solid steel, so the yoke is
transversely isotropic about the motor axis z. Its strain energy density is the
isotropic one with the transverse shear strains ε_xz, ε_yz taken out and given their own
modulus G_t (the "lamination shear" parameter, a stiffness without mass):

    W = E [μ̂ (Σ_ij ε_ij² − 2 ε_xz² − 2 ε_yz²) + λ̂/2 (tr ε)²] + 2 G_t (ε_xz² + ε_yz²),

(Σ_ij over all nine components), μ̂ = 1/(2(1+ν)), λ̂ = ν/((1+ν)(1−2ν)). G_t = E μ̂ is
the isotropic solid; in-plane
motion (ε_xz = ε_yz = 0) does not feel G_t, out-of-plane bending and twisting do. Stacks
are commonly modelled so (e.g. Millithaler et al., Mech. Syst. Signal Process. 2015;
Ogrinec, Čepon & Boltežar, Stroj. vestn. 2018); the thesis kept one homogeneous steel.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from motorjax.errors import InputError

# 3 Gauss points per direction: exact for the Hex2 mass and stiffness on affine cells
# (scikit-fem's default, 2·maxdeg, uses 7 per direction and is 12x slower)
INTORDER = 5


@dataclass(frozen=True)
class HousingGeometry:
    """Dimensions [m] of the simplified housing (assumed; see the module docstring)."""

    r_seat: float = 0.0175          # SKF 6202 outer diameter 35 mm
    r_hub: float = 0.024
    r_tooth_tip: float = 0.028      # stator bore (rotor r ≈ 27 mm, 0.75 kg)
    r_yoke_in: float = 0.047
    r_out: float = 0.053            # stator outer radius
    r_lug: float = 0.060
    radial_cells_plate: tuple[float, ...] = (0.0325, 0.038)   # extra radial lattice lines
    n_teeth: int = 12
    theta_cells_per_pitch: int = 8
    tooth_cells: int = 4            # θ cells a tooth spans (tooth width = half the pitch)
    lug_angles_deg: tuple[float, ...] = (45.0, 135.0, 225.0, 315.0)
    # square-ish laminations: yoke material beyond r_out at the lug angles, as steps
    # (outer radius [m], half-width [deg]); the screws pass through these corners
    stator_corners: tuple[tuple[float, float], ...] = ((0.060, 26.25),)
    # square-ish cover plates: plate material beyond r_out at the lug angles, as steps
    cover_corners: tuple[tuple[float, float], ...] = ((0.060, 26.25),)
    plate_thickness: float = 0.005
    skirt_height: float = 0.020     # sets the bearing span: seats 70 mm apart (Adams model)
    hub_length: float = 0.010
    stack_length: float = 0.030
    z_cells_plate: int = 1
    z_cells_skirt: int = 2
    z_cells_stack: int = 4
    z_start: float = 0.005          # KTA plate face: puts the KTA seat at z = 10 mm, the KT
                                    # seat at 80 mm (the Adams model's bearing stations)
    screw_area: float = 14.2e-6     # M5 stress area [m²]
    refine: int = 1                 # uniform lattice refinement factor

    def replace(self, **changes) -> "HousingGeometry":
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True)
class Material:
    youngs_modulus: float
    poisson_ratio: float
    density: float


DEFAULT_MATERIALS = {
    "KT": Material(70e9, 0.33, 2700.0),        # die-cast aluminium; density set by the mass
    "KTA": Material(70e9, 0.33, 2700.0),
    "KT skirt": Material(70e9, 0.33, 2700.0),  # the cover's skirt: its own effective E
    "KTA skirt": Material(70e9, 0.33, 2700.0),
    "KT joint": Material(70e9, 0.33, 2700.0),  # assembly only: the skirt layer on the yoke
    "KTA joint": Material(70e9, 0.33, 2700.0),
    "steel": Material(200e9, 0.30, 7650.0),    # electrical steel laminations
    "armature": Material(100e9, 0.30, 7650.0), # teeth + windings, E calibrated, ρ from mass
    "screw": Material(210e9, 0.30, 7850.0),    # scaled by screw_area / column area
    # the stack's transverse shear modulus G_t (a stiffness only: no mass, its density is
    # not used); nominal = the isotropic steel's E / (2 (1 + ν))
    "lamination shear": Material(200e9 / 2.6, 0.30, 7650.0),
}
LAMINATED = {"steel": "lamination shear"}   # material → its transverse shear parameter


def material_table(modulus: dict, density: dict) -> dict:
    """{material: Material} for E [Pa] and ρ [kg/m³] per material (the keys of
    ``modulus``), each with its default Poisson ratio (:data:`DEFAULT_MATERIALS`)."""
    return {m: Material(float(modulus[m]), DEFAULT_MATERIALS[m].poisson_ratio, float(density[m]))
            for m in modulus}


def _lines(points, cells):
    """Lattice coordinates: each interval between ``points`` split into ``cells``."""
    out = [points[0]]
    for a, b in zip(points[:-1], points[1:]):
        out.extend(np.linspace(a, b, cells + 1)[1:])
    return np.asarray(out)


@dataclass(frozen=True)
class Lattice:
    """The structured (r, θ, z) grid and the material of each cell (or None)."""

    r: np.ndarray
    theta: np.ndarray               # n_theta cell boundaries, periodic (no 2π duplicate)
    z: np.ndarray
    material: np.ndarray            # (n_r-1, n_theta, n_z-1) object array of str/None
    part: np.ndarray                # same shape: "KT", "KTA", "stator", "screws" or None
    z_marks: dict = field(default_factory=dict)


def build_lattice(g: HousingGeometry) -> Lattice:
    """Assign every lattice cell to a part and material (module docstring geometry)."""
    k = g.refine
    r_pts = sorted({g.r_seat, g.r_hub, g.r_tooth_tip, *g.radial_cells_plate, g.r_yoke_in,
                    g.r_out, g.r_lug, *(r for r, _ in g.stator_corners)})
    r = _lines(r_pts, k)
    n_theta = g.n_teeth * g.theta_cells_per_pitch * k
    theta = 2 * np.pi * np.arange(n_theta) / n_theta
    z_kta_plate = g.z_start + g.plate_thickness
    joint = g.skirt_height / g.z_cells_skirt       # the skirt cell layer on the yoke
    z_s0 = z_kta_plate + g.skirt_height
    z_s1 = z_s0 + g.stack_length
    z_kt_plate = z_s1 + g.skirt_height
    z_end = z_kt_plate + g.plate_thickness
    z_pts = [g.z_start, z_kta_plate, z_s0, z_s1, z_kt_plate, z_end]
    cells = [g.z_cells_plate, g.z_cells_skirt, g.z_cells_stack, g.z_cells_skirt,
             g.z_cells_plate]
    z = [g.z_start]
    for (a, b), c in zip(zip(z_pts[:-1], z_pts[1:]), cells):
        z.extend(np.linspace(a, b, c * k + 1)[1:])
    z = np.asarray(z)
    rc = 0.5 * (r[:-1] + r[1:])
    tc = theta + np.pi / n_theta
    zc = 0.5 * (z[:-1] + z[1:])
    R, T, Z = np.meshgrid(rc, tc, zc, indexing="ij")
    pitch = 2 * np.pi / g.n_teeth
    cell_in_pitch = np.floor((T % pitch) / pitch * g.theta_cells_per_pitch * k)
    first = (g.theta_cells_per_pitch - g.tooth_cells) * k // 2
    tooth = (cell_in_pitch >= first) & (cell_in_pitch < first + g.tooth_cells * k)
    def near_lugs(half_width_rad):
        """Cells whose centre lies within ±half_width of a lug angle."""
        out = np.zeros(T.shape, dtype=bool)
        for a in np.deg2rad(g.lug_angles_deg):
            out |= np.abs((T - a + np.pi) % (2 * np.pi) - np.pi) < half_width_rad
        return out

    lug = near_lugs(0.5 * 2 * np.pi / n_theta * k * 1.0001)
    material = np.full(R.shape, None, dtype=object)
    part = np.full(R.shape, None, dtype=object)

    def put(mask, mat, prt):
        material[mask] = mat
        part[mask] = prt

    in_r = lambda lo, hi: (R > lo) & (R < hi)  # noqa: E731
    in_z = lambda lo, hi: (Z > lo) & (Z < hi)  # noqa: E731
    for name, (p0, p1), (s0, s1), hub in (
        ("KTA", (g.z_start, z_kta_plate), (z_kta_plate, z_s0),
         (g.z_start, g.z_start + g.hub_length)),
        ("KT", (z_kt_plate, z_end), (z_s1, z_kt_plate), (z_end - g.hub_length, z_end)),
    ):
        put(in_r(g.r_seat, g.r_out) & in_z(p0, p1), name, name)
        put(in_r(g.r_yoke_in, g.r_out) & in_z(s0, s1), f"{name} skirt", name)
        joint_z = (z_s0 - joint, z_s0) if name == "KTA" else (z_s1, z_s1 + joint)
        put(in_r(g.r_yoke_in, g.r_out) & in_z(*joint_z), f"{name} joint", name)
        put(in_r(g.r_seat, g.r_hub) & in_z(*hub), name, name)
        put(in_r(g.r_out, g.r_lug) & in_z(p0, p1) & lug, name, name)
        r_in = g.r_out
        for r_step, half_deg in g.cover_corners:
            put(in_r(r_in, r_step) & in_z(p0, p1) & near_lugs(np.deg2rad(half_deg)), name, name)
            r_in = r_step
    put(in_r(g.r_yoke_in, g.r_out) & in_z(z_s0, z_s1), "steel", "stator")
    put(in_r(g.r_tooth_tip, g.r_yoke_in) & in_z(z_s0, z_s1) & tooth, "armature", "stator")
    put(in_r(g.r_out, g.r_lug) & in_z(z_kta_plate, z_kt_plate) & lug, "screw", "screws")
    r_in = g.r_out
    for r_step, half_deg in g.stator_corners:
        put(in_r(r_in, r_step) & in_z(z_s0, z_s1) & near_lugs(np.deg2rad(half_deg)), "steel",
            "stator")
        r_in = r_step
    marks = {"kta_seat_z": g.z_start + 0.5 * g.hub_length, "kt_seat_z": z_end - 0.5 * g.hub_length,
             "stator_z": 0.5 * (z_s0 + z_s1), "z_s0": z_s0, "z_s1": z_s1}
    return Lattice(r, theta, z, material, part, marks)


# "assembly" is the welded assembly as hammer-tested (empty bores); "housing" the same
# FE model as the motor's housing, with the bearing seats (motorjax.flexbody.reduce)
PART_CELLS = {"KT": ("KT",), "KTA": ("KTA",), "stator": ("stator",),
              "assembly": ("KT", "KTA", "stator", "screws"),
              "housing": ("KT", "KTA", "stator", "screws")}
PARTS = tuple(PART_CELLS)
ASSEMBLED = ("assembly", "housing")


def part_mesh(lattice: Lattice, part: str):
    """scikit-fem MeshHex of one part (or the assembly) and each cell's material."""
    from skfem import MeshHex

    if part not in PART_CELLS:
        raise InputError(f"unknown part {part!r}; expected one of {list(PART_CELLS)}")
    keep = np.isin(lattice.part, PART_CELLS[part])
    ir, it, iz = np.nonzero(keep)
    material = lattice.material[ir, it, iz]
    if part not in ASSEMBLED:       # a lone cover has no joint: the layer is skirt
        material = np.array([m.replace(" joint", " skirt") for m in material], dtype=object)
    n_t, n_z = len(lattice.theta), len(lattice.z)
    vid = lambda a, b, c: (a * n_t + b % n_t) * n_z + c  # noqa: E731
    corners = [(0, 0, 0), (0, 0, 1), (0, 1, 0), (1, 0, 0), (0, 1, 1), (1, 0, 1), (1, 1, 0),
               (1, 1, 1)]                  # scikit-fem's reference order, (r, θ, z)
    t = np.stack([vid(ir + a, it + b, iz + c) for a, b, c in corners])
    used, t = np.unique(t, return_inverse=True)
    t = t.reshape(8, -1)
    a, rem = np.divmod(used, n_t * n_z)
    b, c = np.divmod(rem, n_z)
    rr, th, zz = lattice.r[a], lattice.theta[b], lattice.z[c]
    p = np.stack([rr * np.cos(th), rr * np.sin(th), zz])
    return MeshHex(p, t), material


ELEMENT_CHUNK = 256      # cells per batch of the element matrices (memory ~ 60 MB)


def unit_matrices(sub, nu: float, laminated: bool):
    """(K for E = 1, K_shear for G_t = 1 or None, M for ρ = 1) of the cells of the
    scikit-fem basis ``sub``, as sparse CSR matrices over all the mesh's DOFs.

    Element matrices by quadrature, for the basis functions φ_i with ε_i = sym ∇φ_i:

        K_ij = ∫ 2μ̂ ε_i:ε_j + λ̂ tr ε_i tr ε_j − c · 4 (ε_i,xz ε_j,xz + ε_i,yz ε_j,yz) dV,
        K_shear,ij = ∫ 4 (ε_i,xz ε_j,xz + ε_i,yz ε_j,yz) dV,   M_ij = ∫ φ_i·φ_j dV,

    c = μ̂ for the laminated stack, 0 otherwise (module docstring), the strain energy
    of linear elasticity (e.g. Hughes, The Finite Element Method, 2000, Sec. 2.7; the
    form of scikit-fem's ``models.elasticity.linear_elasticity``). Each is one batched
    product Bᵀ W B over the cells rather than a form call per pair (i, j), which scikit-
    fem's ``BilinearForm`` makes (6561 pairs for a vector Hex2); the result is the same
    to rounding (tests/test_fe.py)."""
    from scipy.sparse import coo_matrix

    lam = nu / ((1 + nu) * (1 - 2 * nu))          # Lamé parameters for E = 1
    mu = 1.0 / (2 * (1 + nu))
    cut = mu if laminated else 0.0
    n_fun, n_cells = sub.element_dofs.shape
    blocks = {"k": [], "shear": [], "m": []}
    for lo in range(0, n_cells, ELEMENT_CHUNK):
        cells = slice(lo, min(lo + ELEMENT_CHUNK, n_cells))
        grad = np.stack([sub.basis[i][0].grad[:, :, cells] for i in range(n_fun)])
        value = np.stack([np.asarray(sub.basis[i][0])[:, cells] for i in range(n_fun)])
        w = sub.dx[cells]                                          # (cells, q)
        eps = 0.5 * (grad + grad.transpose(0, 2, 1, 3, 4))         # (i, 3, 3, cells, q)
        trace = eps[:, 0, 0] + eps[:, 1, 1] + eps[:, 2, 2]
        shear = 2.0 * eps[:, (0, 1), 2]                            # (i, 2, cells, q)

        def gram(f):      # Σ_q w f_i·f_j per cell, f: (i, components, cells, q)
            f = f.reshape(n_fun, -1, *w.shape).transpose(2, 0, 1, 3)    # (cells, i, c, q)
            fw = (f * w[:, None, None, :]).reshape(f.shape[0], n_fun, -1)
            return fw @ f.reshape(f.shape[0], n_fun, -1).transpose(0, 2, 1)
        g_shear = gram(shear)
        blocks["k"].append(2 * mu * gram(eps) + lam * gram(trace[:, None]) - cut * g_shear)
        blocks["shear"].append(g_shear)
        blocks["m"].append(gram(value))
    rows = np.broadcast_to(sub.element_dofs.T[:, :, None], (n_cells, n_fun, n_fun)).ravel()
    cols = np.broadcast_to(sub.element_dofs.T[:, None, :], (n_cells, n_fun, n_fun)).ravel()

    def sparse(name):
        data = np.concatenate(blocks[name]).ravel()
        return coo_matrix((data, (rows, cols)), shape=(sub.N, sub.N)).tocsr()
    return sparse("k"), sparse("shear") if laminated else None, sparse("m")


@dataclass(frozen=True)
class FEModel:
    """Unit-material matrices of one part: K = Σ E_m K_m, M = Σ ρ_m M_m (SI)."""

    part: str
    basis: object
    stiffness: dict          # material → sparse K_m (for E = 1 Pa)
    mass: dict               # material → sparse M_m (for ρ = 1 kg/m³)
    volume: dict             # material → volume [m³]

    def matrices(self, materials: dict):
        """(K, M) for the given {material: Material} (sparse CSR)."""
        k = sum(materials[m].youngs_modulus * self.stiffness[m] for m in self.stiffness)
        mm = sum(materials[m].density * self.mass[m] for m in self.mass)
        return k.tocsr(), mm.tocsr()

    def total_mass(self, materials: dict) -> float:
        return float(sum(materials[m].density * v for m, v in self.volume.items()))


def assemble_cells(part: str, mesh, element, intorder: int, cell_material: np.ndarray,
                   materials: dict, laminated: dict | None = None) -> FEModel:
    """Per-material unit stiffness and mass matrices of a scikit-fem mesh.

    part: the model's name; element: its scalar scikit-fem element (a vector field of it
    is assembled); cell_material: each cell's material name; materials: {name: Material}
    (only the Poisson ratios are used: the matrices are for E = 1 Pa, ρ = 1 kg/m³);
    laminated: {material: its transverse shear parameter} (module docstring)."""
    laminated = laminated or {}
    from skfem import Basis, ElementVector

    element = ElementVector(element)
    basis = Basis(mesh, element, intorder=intorder)
    ks, ms, vols = {}, {}, {}
    ux = _translation(basis, 0)
    for mat in sorted(set(cell_material)):
        cells = np.flatnonzero(cell_material == mat)
        sub = Basis(mesh, element, elements=cells, intorder=intorder)
        ks[mat], k_shear, m = unit_matrices(sub, materials[mat].poisson_ratio,
                                            mat in laminated)
        ms[mat] = m
        vols[mat] = float(ux @ (m @ ux))
        if mat in laminated:
            ks[laminated[mat]] = k_shear
            ms[laminated[mat]] = 0.0 * m
            vols[laminated[mat]] = 0.0
    return FEModel(part, basis, ks, ms, vols)


def assemble(geometry: HousingGeometry, part: str, materials: dict | None = None) -> FEModel:
    """Assemble per-material unit stiffness and mass matrices of a built-in part."""
    from skfem import ElementHex2

    materials = DEFAULT_MATERIALS if materials is None else materials
    lattice = build_lattice(geometry)
    mesh, cell_mat = part_mesh(lattice, part)
    fe = assemble_cells(part, mesh, ElementHex2(), INTORDER, cell_mat, materials, LAMINATED)
    if "screw" in fe.stiffness:
        # the 4 lattice columns carry the axial stiffness of an M5 screw each
        ratio = geometry.screw_area / _column_area(lattice, geometry)
        fe.stiffness["screw"] = fe.stiffness["screw"] * ratio
    return fe


def _column_area(lattice: Lattice, g: HousingGeometry) -> float:
    dtheta = lattice.theta[1] - lattice.theta[0]
    return 0.5 * dtheta * g.refine * (g.r_lug**2 - g.r_out**2)


def dof_components(basis) -> np.ndarray:
    """Displacement component (0, 1, 2) of every DOF of a vector basis."""
    comp = np.zeros(basis.N, dtype=int)
    for c in range(3):
        for dofs in (basis.nodal_dofs, basis.edge_dofs, basis.facet_dofs, basis.interior_dofs):
            if dofs.size:
                comp[dofs[c]] = c
    return comp


def _translation(basis, direction: int) -> np.ndarray:
    """Unit rigid translation along x, y or z as a DOF vector (all DOFs of a Hex2)."""
    return (dof_components(basis) == direction).astype(float)
