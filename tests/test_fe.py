"""Housing FE (scikit-fem Hex2 on the cylindrical lattice): masses, rigid modes, linearity."""

import numpy as np
import pytest

from motorjax.flexbody.reduce import natural_frequencies_full
from motorjax.flexbody.fe import DEFAULT_MATERIALS, LAMINATED, HousingGeometry, Material, \
    assemble, build_lattice, part_mesh


@pytest.fixture(scope="module")
def stator():
    return assemble(HousingGeometry(), "stator")


def test_parts_share_nodes_at_the_welded_interfaces():
    lat = build_lattice(HousingGeometry())
    n_vertices = {p: part_mesh(lat, p)[0].p.shape[1] for p in ("KT", "KTA", "stator", "assembly")}
    # the assembly has fewer vertices than its parts together: the skirt rims and the
    # yoke end faces coincide (and the screw columns end on the lugs)
    assert n_vertices["assembly"] < n_vertices["KT"] + n_vertices["KTA"] + n_vertices["stator"]


def test_volumes_match_the_geometry(stator):
    g = HousingGeometry()
    yoke = np.pi * (g.r_out**2 - g.r_yoke_in**2) * g.stack_length
    n_theta = g.n_teeth * g.theta_cells_per_pitch
    corner_cells = 4 * 14            # ±26.25° at 3.75° per cell around each corner
    corners = corner_cells / n_theta * np.pi * (0.060**2 - g.r_out**2) * g.stack_length
    # straight-edged cells inscribe the circle: area factor sin(Δθ)/Δθ
    dtheta = 2 * np.pi / n_theta
    expected = (yoke + corners) * np.sin(dtheta) / dtheta
    assert stator.volume["steel"] == pytest.approx(expected, rel=1e-9)


def test_six_rigid_modes_and_symmetric_matrices(stator):
    k, m = stator.matrices(DEFAULT_MATERIALS)
    assert abs(k - k.T).max() < 1e-9 * abs(k).max() and abs(m - m.T).max() < 1e-12 * abs(m).max()
    f = natural_frequencies_full(k, m, 8)
    assert np.all(f[:6] < 1.0) and f[6] > 500.0


def test_stiffness_is_linear_in_the_moduli(stator):
    a = dict(DEFAULT_MATERIALS)
    k1, _ = stator.matrices(a)
    a["armature"] = type(a["armature"])(2 * a["armature"].youngs_modulus, 0.3, 7650.0)
    k2, _ = stator.matrices(a)
    diff = k2 - k1 - a["armature"].youngs_modulus / 2 * stator.stiffness["armature"]
    assert abs(diff).max() < 1e-9 * abs(k1).max()


@pytest.mark.slow
def test_square_stator_corners_split_the_n2_pair():
    """An axisymmetric-pitch stator has degenerate in-plane n=2 pairs; square corners (the
    thesis' laminations carry pins at their corners) split the pair, as the measured
    986/1516 Hz stator modes suggest."""
    def first_two(g):
        fe = assemble(g, "stator")
        k, m = fe.matrices(DEFAULT_MATERIALS)
        f = natural_frequencies_full(k, m, 8)[6:8]
        return f[1] / f[0]

    assert first_two(HousingGeometry(stator_corners=())) == pytest.approx(1.0, abs=1e-4)
    assert first_two(HousingGeometry()) > 1.3


def _skfem_forms(nu, laminated):
    """The three forms as scikit-fem BilinearForms (the reference for unit_matrices)."""
    from skfem import BilinearForm
    from skfem.helpers import ddot, dot, eye, sym_grad, trace

    lam, mu = nu / ((1 + nu) * (1 - 2 * nu)), 1.0 / (2 * (1 + nu))
    cut = mu if laminated else 0.0
    shear = lambda e_u, e_v: 4 * (e_u[0, 2] * e_v[0, 2] + e_u[1, 2] * e_v[1, 2])  # noqa: E731

    @BilinearForm
    def stiffness(u, v, w):
        e_u, e_v = sym_grad(u), sym_grad(v)
        return ddot(2 * mu * e_u + lam * eye(trace(e_u), 3), e_v) - cut * shear(e_u, e_v)

    @BilinearForm
    def transverse_shear(u, v, w):
        return shear(sym_grad(u), sym_grad(v))

    @BilinearForm
    def mass(u, v, w):
        return dot(u, v)
    return stiffness, transverse_shear, mass


def _steel_basis(n_cells=None):
    from skfem import Basis, ElementHex2, ElementVector

    from motorjax.flexbody.fe import INTORDER

    mesh, cell_mat = part_mesh(build_lattice(HousingGeometry()), "stator")
    cells = np.flatnonzero(cell_mat == "steel")[:n_cells]
    return Basis(mesh, ElementVector(ElementHex2()), elements=cells, intorder=INTORDER)


@pytest.mark.parametrize("laminated", [False, True])
def test_the_batched_element_matrices_are_scikit_fems_bilinear_forms(laminated):
    """unit_matrices against scikit-fem's BilinearForm assembly of the same forms, on 40
    cells of the stack: equal to rounding (1e-12 of the largest entry)."""
    from motorjax.flexbody.fe import unit_matrices

    sub = _steel_basis(40)
    k, k_shear, m = unit_matrices(sub, 0.30, laminated)
    ref_k, ref_shear, ref_m = (f.assemble(sub) for f in _skfem_forms(0.30, laminated))
    for got, ref in ((k, ref_k), (m, ref_m)) + (((k_shear, ref_shear),) if laminated else ()):
        assert abs(got - ref).max() < 1e-12 * abs(ref).max()
    assert (k_shear is None) == (not laminated)


@pytest.mark.slow
def test_laminated_stack_at_the_isotropic_shear_modulus_is_the_solid():
    """K_steel(E) + K_shear(G_t = E/(2(1+ν))) is the isotropic steel's stiffness."""
    from motorjax.flexbody.fe import unit_matrices

    solid = unit_matrices(_steel_basis(), 0.30, False)[0]
    fe = assemble(HousingGeometry(), "stator")
    e = 200e9
    k = e * fe.stiffness["steel"] + e / 2.6 * fe.stiffness[LAMINATED["steel"]]
    assert abs(k - e * solid).max() < 1e-9 * abs(e * solid).max()
    assert abs(fe.mass[LAMINATED["steel"]]).max() == 0.0


def test_transverse_shear_moves_the_out_of_plane_mode_only(stator):
    """Halving the stack's transverse shear modulus: the in-plane modes (no ε_xz, ε_yz)
    move by < 0.5 %, the first out-of-plane mode (bending and twisting across the
    sheets) drops by more than 10 %."""
    def modes(g_t):
        mats = dict(DEFAULT_MATERIALS)
        mats[LAMINATED["steel"]] = Material(g_t, 0.3, 7650.0)
        k, m = stator.matrices(mats)
        return natural_frequencies_full(k, m, 10)[6:]

    iso = modes(200e9 / 2.6)
    soft = modes(100e9 / 2.6)
    # the isotropic stator: in-plane n = 2 pair, then the out-of-plane n = 2 mode
    np.testing.assert_allclose(soft[:2], iso[:2], rtol=0.005)
    assert soft[2] < 0.9 * iso[2]
