"""Parametric Craig–Bampton reduction of a housing FE model (offline, numpy/scipy).

The FE matrices are linear in the material parameters, K(θ) = Σ_m E_m K_m and
M(θ) = Σ_m ρ_m M_m (:mod:`motorjax.flexbody.fe`). The reduction keeps that form:

    u = T q,   K_r(θ) = Σ_m E_m Tᵀ K_m T,   M_r(θ) = Σ_m ρ_m Tᵀ M_m T,

with one basis T for the whole declared parameter range.

* **Interface.** Each bearing seat is an RBE2 rigid ring: every DOF on the hub's bore
  follows a master node on the axis (3 translations, 3 rotations), u = u_m + ω_m × d,
  as a pressed-in bearing outer ring does. Armature centres, the accelerometer and
  hammer points are single mesh vertices (3 translations each).
* **Basis** (Craig & Bampton 1968), boundary DOFs b kept physical:

      T = [[I, 0], [Ψ0, V]],   Ψ0 = −K_ii⁻¹ K_ib at the nominal θ,

  and V is an orthonormal basis of the fixed-interface modes Φ(θ_k) and of the
  constraint-mode changes Ψ(θ_k) − Ψ0 at the nominal point and at each parameter's
  range ends θ_k ("enriched" so that it stays accurate over the range).
* **Rigid-body motion** is exact in this basis: a rigid motion has u_i = Ψ u_b for any
  stiffness, so in reduced coordinates it is [R_b; 0].
"""

from __future__ import annotations

import zipfile
import zlib
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from motorjax.errors import InputError
from motorjax.flexbody.fe import ASSEMBLED, PARTS, FEModel, HousingGeometry, build_lattice, \
    dof_components
from motorjax.flexbody.nodes import ACCELEROMETER, SEATS, armature_node


@dataclass(frozen=True)
class InterfaceNode:
    """A named interface point: a mesh node, or (``rigid_ring``) an RBE2 master.

    ``dofs`` are the FE DOFs it stands for: a point's x, y, z DOFs, or every DOF of the
    ring an RBE2 master carries. :func:`bind_lattice_dofs` fills them for the built-in
    lattice, :mod:`motorjax.flexbody.mesh` from a user mesh's node sets."""

    name: str
    position: tuple[float, float, float]
    rigid_ring: bool = False
    dofs: tuple[int, ...] = ()


def interface_nodes(geometry: HousingGeometry, part: str) -> list[InterfaceNode]:
    """Seats, armature centres, accelerometer and hammer points present in a part.

    Only the motor's housing ("housing") has bearing seats. The parts and the welded
    assembly are modelled as they were hammer-tested, free-free with empty bores: an
    RBE2 seat stiffens the bore as only a pressed-in bearing ring does (it raises the
    KT cover's n = 2 pair by 12 % and, on full FE, the welded assembly's first mode by 4 %). A lone
    cover's interface is its hammer point and two more rim points on the plate face (at
    120° and 240°: three points pin down the rigid motion, which the Craig–Bampton
    basis needs)."""
    if part not in PARTS:
        raise InputError(f"unknown part {part!r}; expected one of {list(PARTS)}")
    lat = build_lattice(geometry)
    zm = lat.z_marks
    g = geometry
    nodes = []
    seats = part == "housing"
    assembled = part in ASSEMBLED

    def rim(cover, z):
        return [InterfaceNode(f"{cover} rim {a}", (g.r_yoke_in * np.cos(np.deg2rad(a)),
                                                   g.r_yoke_in * np.sin(np.deg2rad(a)), z))
                for a in (120, 240)] * (not assembled)

    if part in ("KTA", *ASSEMBLED):
        nodes += [InterfaceNode(SEATS[0], (0.0, 0.0, zm["kta_seat_z"]), True)] * seats
        nodes += [InterfaceNode("KTA hammer", (g.r_yoke_in, 0.0, g.z_start))]
        nodes += rim("KTA", g.z_start)
    if part in ("KT", *ASSEMBLED):
        z_end = lat.z[-1]
        nodes += [InterfaceNode(SEATS[1], (0.0, 0.0, zm["kt_seat_z"]), True)] * seats
        nodes += [InterfaceNode("KT hammer", (g.r_yoke_in, 0.0, z_end))]
        nodes += rim("KT", z_end)
    if part in ("stator", *ASSEMBLED):
        pitch = 2 * np.pi / g.n_teeth
        for k in range(g.n_teeth):
            th = (k + 0.5) * pitch
            nodes.append(InterfaceNode(armature_node(k), (g.r_tooth_tip * np.cos(th),
                                                         g.r_tooth_tip * np.sin(th),
                                                         zm["stator_z"])))
        nodes.append(InterfaceNode(ACCELEROMETER, (0.0, g.r_out, zm["stator_z"])))
    return nodes


@dataclass(frozen=True)
class ReducedModel:
    """Parametric reduced matrices and the interface map (all SI).

    stiffness[m], mass[m]: (n, n) unit-material reduced matrices; node_dofs: (n_nodes, 3)
    reduced-coordinate indices of each node's x, y, z translation; rigid: (n, 6) rigid
    translations and rotations about the origin in reduced coordinates; parameters:
    nominal E and ρ per material with their declared (lo, hi) ranges.
    """

    materials: tuple[str, ...]
    stiffness: dict
    mass: dict
    node_names: tuple[str, ...]
    node_dofs: np.ndarray
    node_positions: np.ndarray
    rigid: np.ndarray
    nominal_modulus: dict
    nominal_density: dict
    modulus_range: dict

    def matrices(self, modulus: dict, density: dict):
        k = sum(modulus[m] * self.stiffness[m] for m in self.materials)
        mm = sum(density[m] * self.mass[m] for m in self.materials)
        return k, mm


def _rigid_rows(comp, d) -> np.ndarray:
    """Rows (n, 6) mapping (t, ω) to u_c = t_c + (ω × d)_c for DOFs of component comp at
    offsets d (3, n): x: ω_y d_z − ω_z d_y, y: ω_z d_x − ω_x d_z, z: ω_x d_y − ω_y d_x."""
    n = comp.size
    g = np.zeros((n, 6))
    g[np.arange(n), comp] = 1.0
    dx, dy, dz = d
    cx, cy, cz = comp == 0, comp == 1, comp == 2
    g[cx, 4], g[cx, 5] = dz[cx], -dy[cx]
    g[cy, 3], g[cy, 5] = -dz[cy], dx[cy]
    g[cz, 3], g[cz, 4] = dy[cz], -dx[cz]
    return g


def _seat_dofs(basis, node: InterfaceNode, radius: float, half_length: float) -> np.ndarray:
    """DOFs on the seat bore (r = radius, |z − z_seat| ≤ half_length)."""
    x = basis.doflocs
    r = np.hypot(x[0], x[1])
    on = np.flatnonzero(np.isclose(r, radius, rtol=0, atol=1e-9)
                        & (np.abs(x[2] - node.position[2]) <= half_length + 1e-12))
    if on.size == 0:
        raise ValueError(f"{node.name}: no FE DOF on the seat bore r = {radius} m")
    return on


def vertex_dofs(basis, mesh, node: InterfaceNode) -> np.ndarray:
    dist = np.linalg.norm(mesh.p - np.asarray(node.position)[:, None], axis=0)
    v = int(np.argmin(dist))
    if dist[v] > 1e-9:
        raise ValueError(f"{node.name}: point {node.position} is not a mesh vertex "
                         f"(nearest is {dist[v]:.3g} m away)")
    return basis.nodal_dofs[:, v]


def bind_lattice_dofs(fe: FEModel, geometry: HousingGeometry,
                      nodes: list[InterfaceNode]) -> list[InterfaceNode]:
    """The built-in lattice's interface nodes with their FE DOFs: a seat's bore
    (r = r_seat over the hub's half length either side of the seat), a point's vertex."""
    basis = fe.basis
    return [replace(nd, dofs=tuple(int(d) for d in (
        _seat_dofs(basis, nd, geometry.r_seat, 0.5 * geometry.hub_length) if nd.rigid_ring
        else vertex_dofs(basis, basis.mesh, nd)))) for nd in nodes]


def _bound(nodes: list[InterfaceNode]) -> None:
    unbound = [nd.name for nd in nodes if not nd.dofs]
    if unbound:
        raise ValueError(f"interface nodes without FE DOFs: {unbound} (bind_lattice_dofs)")


def spd_factor(a):
    """Sparse LU (SuperLU) of a symmetric positive definite matrix, such as K − σM with
    σ < 0. A symmetric fill-reducing ordering (minimum degree on Aᵀ + A; scipy's default
    COLAMD fills 7x more on these meshes) and diagonal pivots (SymmetricMode, pivot
    threshold 0): an SPD matrix needs no off-diagonal pivoting, and keeping the diagonal
    keeps the ordering's fill. On the housing's K − σM (97 788 DOFs) that is 11x faster
    and 3.5x less fill than threshold pivoting (bench/flexbody.py, bench/RESULTS.md at 6bb3e22).
    Eigenvalues do not depend on that rounding; the reduction's basis can (craig_bampton).
    """
    return sla.splu(a.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                    options={"SymmetricMode": True})


def natural_frequencies_full(k, m, n_modes: int, shift_hz: float = 10.0) -> np.ndarray:
    """The n_modes lowest natural frequencies [Hz] of a full FE model (K, M), by scipy
    eigsh in shift-invert mode about −(2π·shift)² (:func:`spd_factor`)."""
    sigma = -(2 * np.pi * shift_hz) ** 2
    lu = spd_factor(k - sigma * m)
    op = sla.LinearOperator(k.shape, matvec=lu.solve, dtype=float)
    w = sla.eigsh(k, k=n_modes, M=m, sigma=sigma, OPinv=op, which="LM",
                  return_eigenvectors=False)
    return np.sort(np.sqrt(np.abs(w))) / (2 * np.pi)


def _orthonormal_columns(blocks, rtol=1e-10) -> np.ndarray:
    """Orthonormal basis of the span of the column blocks (each normalised first)."""
    cols = np.hstack([b / np.maximum(np.linalg.norm(b, axis=0), 1e-300) for b in blocks])
    u, s, _ = la.svd(cols, full_matrices=False)
    return u[:, s > rtol * s[0]]


def rbe2_transform(fe: FEModel, seats: list[InterfaceNode]):
    """u = T [u_other; q_seat1 (6); q_seat2 (6) …]: each seat's DOFs follow its master
    rigidly (RBE2). Returns (T sparse N × n_new, indices of the unconstrained DOFs)."""
    basis = fe.basis
    n = basis.N
    _bound(seats)
    comp = dof_components(basis)
    seat_rows = []
    for nd in seats:
        on = np.asarray(nd.dofs)
        d = basis.doflocs[:, on] - np.asarray(nd.position)[:, None]
        seat_rows.append((on, _rigid_rows(comp[on], d)))
    slave = np.concatenate([on for on, _ in seat_rows]) if seats else np.zeros(0, int)
    if np.unique(slave).size != slave.size:
        raise ValueError(f"two rigid rings among {[nd.name for nd in seats]} share FE DOFs")
    other = np.setdiff1d(np.arange(n), slave)
    n_new = other.size + 6 * len(seats)
    rows, cols, vals = [other], [np.arange(other.size)], [np.ones(other.size)]
    for s_i, (on, g) in enumerate(seat_rows):
        rr, cc = np.nonzero(g)
        rows.append(on[rr])
        cols.append(other.size + 6 * s_i + cc)
        vals.append(g[rr, cc])
    t = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(n, n_new))
    return t, other


def constrained_matrices(fe: FEModel, nodes, materials: dict):
    """Full FE (K, M) with the same RBE2 seats as the reduction: the model that
    :func:`craig_bampton` approximates (for checking the reduction error alone)."""
    t, _ = rbe2_transform(fe, [nd for nd in nodes if nd.rigid_ring])
    k, m = fe.matrices(materials)
    return (t.T @ k @ t).tocsc(), (t.T @ m @ t).tocsc()


def craig_bampton(fe: FEModel, nodes: list[InterfaceNode],
                  modulus: dict, density: dict, modulus_range: dict | None = None,
                  n_modes: int = 30, n_enrich: int = 12, svd_rtol: float = 1e-6,
                  max_enrichment: int | None = None, spd: bool = False) -> ReducedModel:
    """Reduce ``fe`` onto the interface ``nodes``, each bound to its FE DOFs (see the
    module docstring).

    modulus, density: nominal E [Pa] and ρ [kg/m³] per material; modulus_range:
    {material: (lo, hi)} over which the basis is enriched (fixed-interface modes and
    constraint modes at each range end, ``n_enrich`` modes each). The enrichment
    vectors are orthogonalised against the nominal modes and compressed by SVD to
    their ``max_enrichment`` dominant directions (all above ``svd_rtol`` if None): the
    welded assembly, with 57 interface DOFs and 4 ranges, would otherwise carry
    ~550 enrichment vectors. ``spd``: factor K_ii by :func:`spd_factor` (symmetric
    ordering, diagonal pivots: several times faster on tetrahedral meshes) instead of
    threshold pivoting, which the shipped Atlas parts were built with.
    """
    modulus_range = modulus_range or {}
    basis = fe.basis
    n = basis.N
    seats = [nd for nd in nodes if nd.rigid_ring]
    points = [nd for nd in nodes if not nd.rigid_ring]
    t_rbe, other = rbe2_transform(fe, seats)
    _bound(points)
    n_new = t_rbe.shape[1]
    k_units = {m: (t_rbe.T @ fe.stiffness[m] @ t_rbe).tocsc() for m in fe.stiffness}
    m_units = {m: (t_rbe.T @ fe.mass[m] @ t_rbe).tocsc() for m in fe.mass}
    position_in_new = np.full(n, -1)
    position_in_new[other] = np.arange(other.size)
    boundary, node_dofs, rigid_b = [], [], []
    for s_i, nd in enumerate(seats):
        start = other.size + 6 * s_i
        node_dofs.append((nd.name, len(boundary) + np.arange(3)))
        boundary.extend(range(start, start + 6))
        x = np.asarray(nd.position)
        trans = _rigid_rows(np.arange(3), x[:, None] * np.ones((1, 3)))
        rigid_b.extend(list(trans) + [np.eye(6)[3], np.eye(6)[4], np.eye(6)[5]])
    for nd in points:
        dofs = position_in_new[np.asarray(nd.dofs)]
        node_dofs.append((nd.name, len(boundary) + np.arange(3)))
        boundary.extend(dofs.tolist())
        rigid_b.extend(_rigid_rows(np.arange(3), np.asarray(nd.position)[:, None] * np.ones((1, 3))))
    b = np.asarray(boundary)
    i = np.setdiff1d(np.arange(n_new), b)

    def split(theta_e):
        k = sum(theta_e[m] * k_units[m] for m in k_units)
        mm = sum(density[m] * m_units[m] for m in m_units)
        return k[i][:, i].tocsc(), k[i][:, b], mm[i][:, i].tocsc()

    points_theta = [dict(modulus)]
    for mat, (lo, hi) in modulus_range.items():
        for v in (lo, hi):
            th = dict(modulus)
            th[mat] = v
            points_theta.append(th)
    psi0, blocks = None, []
    for p_i, th in enumerate(points_theta):
        k_ii, k_ib, m_ii = split(th)
        # the Atlas parts: threshold pivoting reproduces the shipped spectra to 1e-12.
        # spd_factor's rounding moves KT's reduced modes by up to 1.8e-4 below 3.5 kHz (the
        # stator's by 3e-12); likely cause: KT's 12 enrichment modes at one range end stop
        # between two modes 0.16 % apart (8023 / 8035 Hz). Noticed, not fixed
        lu = spd_factor(k_ii) if spd else sla.splu(k_ii, permc_spec="MMD_AT_PLUS_A")
        psi = -lu.solve(k_ib.toarray())
        op = sla.LinearOperator(k_ii.shape, matvec=lu.solve, dtype=float)
        _, phi = sla.eigsh(k_ii, k=n_modes if p_i == 0 else n_enrich, M=m_ii, sigma=0.0,
                           OPinv=op, which="LM")
        if psi0 is None:
            psi0 = psi
        else:
            blocks.append(psi - psi0)
        blocks.append(phi)
    v = _orthonormal_columns(blocks[:1], svd_rtol)
    if len(blocks) > 1:
        extra = _orthonormal_columns(blocks[1:], svd_rtol)
        extra = extra - v @ (v.T @ extra)
        u, sv, _ = la.svd(extra, full_matrices=False)
        keep = u[:, sv > svd_rtol * sv[0]][:, :max_enrichment]
        v = np.hstack([v, keep])
    nb = b.size
    t_cb = np.zeros((n_new, nb + v.shape[1]))
    t_cb[b, np.arange(nb)] = 1.0
    t_cb[np.ix_(i, np.arange(nb))] = psi0
    t_cb[np.ix_(i, nb + np.arange(v.shape[1]))] = v
    red_k = {m: t_cb.T @ (k_units[m] @ t_cb) for m in k_units}
    red_m = {m: t_cb.T @ (m_units[m] @ t_cb) for m in m_units}
    rigid = np.zeros((t_cb.shape[1], 6))
    rigid[:nb] = np.asarray(rigid_b)
    names = tuple(nm for nm, _ in node_dofs)
    return ReducedModel(
        materials=tuple(sorted(red_k)), stiffness=red_k, mass=red_m, node_names=names,
        node_dofs=np.stack([d for _, d in node_dofs]),
        node_positions=np.asarray([nd.position for nd in seats + points]),
        rigid=rigid, nominal_modulus=dict(modulus), nominal_density=dict(density),
        modulus_range=dict(modulus_range))


class ReducedModelError(InputError):
    """A reduced-model file is malformed; the message names the file and the field."""


def save_reduced(path, reduced: ReducedModel) -> None:
    """Write a reduced model as ``.npz`` (the format :func:`load_reduced` reads)."""
    arrays = {"materials": np.array(reduced.materials), "node_names": np.array(reduced.node_names),
              "node_dofs": reduced.node_dofs, "node_positions": reduced.node_positions,
              "rigid": reduced.rigid}
    for m in reduced.materials:
        arrays[f"K_{m}"] = reduced.stiffness[m]
        arrays[f"M_{m}"] = reduced.mass[m]
        arrays[f"E_{m}"] = np.array([reduced.nominal_modulus[m],
                                     *reduced.modulus_range.get(m, (reduced.nominal_modulus[m],) * 2)])
        arrays[f"rho_{m}"] = np.array(reduced.nominal_density[m])
    np.savez_compressed(path, **arrays)


def _matrix_market_arrays(folder) -> dict:
    """Arrays of a Matrix Market reduced model: ``folder/model.toml`` names the files.

    model.toml::

        node_names = ["KT seat", ...]
        node_dofs = [[0, 1, 2], ...]
        rigid_file = "rigid.mtx"              # n × 6, array or coordinate format
        [materials.steel]
        stiffness_file = "K_steel.mtx"        # for E = 1 Pa
        mass_file = "M_steel.mtx"             # for ρ = 1 kg/m³
        modulus_pa = [200e9, 150e9, 230e9]    # nominal, lo, hi
        density_kg_m3 = 7650.0
    """
    import tomllib

    import scipy.io

    folder = Path(folder)
    manifest = folder / "model.toml"
    try:
        with open(manifest, "rb") as fh:
            spec = tomllib.load(fh)
    except FileNotFoundError:
        raise ReducedModelError(f"{folder}: no model.toml describing the Matrix Market "
                                "files") from None
    except tomllib.TOMLDecodeError as exc:
        raise ReducedModelError(f"{manifest}: not valid TOML ({exc})") from None

    def read(name):
        try:
            a = scipy.io.mmread(folder / name)
        except (OSError, ValueError) as exc:
            raise ReducedModelError(f"{folder / name}: cannot read as Matrix Market ({exc})") from None
        return a.toarray() if hasattr(a, "toarray") else np.asarray(a)

    try:
        mats = spec["materials"]
        arrays = {"materials": np.array(list(mats)), "node_names": np.array(spec["node_names"]),
                  "node_dofs": np.asarray(spec["node_dofs"]), "rigid": read(spec["rigid_file"])}
        for m, entry in mats.items():
            arrays[f"K_{m}"] = read(entry["stiffness_file"])
            arrays[f"M_{m}"] = read(entry["mass_file"])
            arrays[f"E_{m}"] = np.asarray(entry["modulus_pa"], dtype=float)
            arrays[f"rho_{m}"] = np.asarray(entry["density_kg_m3"], dtype=float)
    except KeyError as exc:
        raise ReducedModelError(f"{manifest}: missing key {exc.args[0]!r}") from None
    return arrays


def load_reduced(path) -> ReducedModel:
    """Read and validate a reduced model: a ``.npz`` file (ours, or a user's own FE
    reduction) or a folder of Matrix Market files described by ``model.toml``
    (see :func:`_matrix_market_arrays`).

    Required arrays: ``materials`` (names), per material ``K_<m>`` and ``M_<m>`` (n×n,
    symmetric; Σ M_m positive definite), ``E_<m>`` = (nominal, lo, hi) [Pa], ``rho_<m>``
    [kg/m³]; ``node_names`` and ``node_dofs`` (n_nodes × 3 reduced indices of x, y, z);
    ``rigid`` (n × 6, rigid translations and rotations about the origin). Errors name the
    file and the array.
    """
    where = str(path)
    if Path(path).is_dir():
        data = _matrix_market_arrays(path)
    else:
        try:
            data = dict(np.load(path, allow_pickle=False))
        except (OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error) as exc:
            raise ReducedModelError(f"{where}: cannot read as .npz ({exc})") from None

    def get(key):
        if key not in data:
            raise ReducedModelError(f"{where}: missing array '{key}'")
        return data[key]

    mats = tuple(str(m) for m in get("materials"))
    k, mm, e_nom, e_rng, rho = {}, {}, {}, {}, {}
    n = None
    for m in mats:
        for key, store in ((f"K_{m}", k), (f"M_{m}", mm)):
            a = np.asarray(get(key), dtype=float)
            if a.ndim != 2 or a.shape[0] != a.shape[1] or (n is not None and a.shape[0] != n):
                raise ReducedModelError(f"{where}: '{key}' must be square {n or 'n'}×{n or 'n'}, "
                                        f"got shape {a.shape}")
            n = a.shape[0]
            if not np.all(np.isfinite(a)):
                raise ReducedModelError(f"{where}: '{key}' has non-finite entries")
            if np.max(np.abs(a - a.T)) > 1e-8 * max(np.max(np.abs(a)), 1e-300):
                raise ReducedModelError(f"{where}: '{key}' is not symmetric")
            store[m] = a
        ev = np.asarray(get(f"E_{m}"), dtype=float).ravel()
        if ev.size != 3 or not (0 < ev[1] <= ev[0] <= ev[2]):
            raise ReducedModelError(f"{where}: 'E_{m}' must be (nominal, lo, hi) with "
                                    f"0 < lo <= nominal <= hi, got {ev.tolist()}")
        e_nom[m], e_rng[m] = float(ev[0]), (float(ev[1]), float(ev[2]))
        rho[m] = float(np.asarray(get(f"rho_{m}")))
        if not rho[m] > 0:
            raise ReducedModelError(f"{where}: 'rho_{m}' must be > 0")
    m_total = sum(rho[m] * mm[m] for m in mats)
    try:
        np.linalg.cholesky(m_total)
    except np.linalg.LinAlgError:
        raise ReducedModelError(f"{where}: the mass matrix Σ rho_m M_m is not positive "
                                "definite") from None
    names = tuple(str(s) for s in get("node_names"))
    dofs = np.asarray(get("node_dofs"))
    if dofs.shape != (len(names), 3) or dofs.min() < 0 or dofs.max() >= n:
        raise ReducedModelError(f"{where}: 'node_dofs' must be {len(names)}×3 indices in "
                                f"[0, {n}), got shape {dofs.shape}")
    rigid = np.asarray(get("rigid"), dtype=float)
    if rigid.shape != (n, 6):
        raise ReducedModelError(f"{where}: 'rigid' must be {n}×6, got {rigid.shape}")
    positions = np.asarray(data["node_positions"]) if "node_positions" in data else \
        np.full((len(names), 3), np.nan)
    return ReducedModel(mats, k, mm, names, dofs.astype(int), positions, rigid, e_nom, rho, e_rng)


def check_parameters(reduced: ReducedModel, modulus: dict) -> None:
    """Error if a modulus lies outside the range the basis was built for."""
    for m, v in modulus.items():
        if m not in reduced.modulus_range:
            raise ReducedModelError(f"unknown material {m!r}; expected one of "
                                    f"{list(reduced.materials)}")
        lo, hi = reduced.modulus_range[m]
        if not lo <= v <= hi:
            raise ReducedModelError(f"E of material {m!r} = {v:.4g} Pa is outside the "
                                    f"declared range [{lo:.4g}, {hi:.4g}] Pa of the reduction")
