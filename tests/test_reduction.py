"""Parametric Craig–Bampton reduction and the differentiable JAX flexbody."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.sparse.linalg as sla

from motorjax.flexbody.fe import DEFAULT_MATERIALS, Material, HousingGeometry, assemble, material_table
from motorjax.errors import InputError
from motorjax.flexbody.calibration import calibrate, distinct_modes, pair_first_modes
from motorjax.flexbody.parametric import RESIDUAL_TERMS, ParametricFlexbody
from motorjax.flexbody.reduce import (ReducedModelError, bind_lattice_dofs, check_parameters,
                                      craig_bampton, interface_nodes, load_reduced, save_reduced,
                                      natural_frequencies_full, vertex_dofs)

RANGE = (50e9, 150e9)     # declared armature modulus range [Pa]
# The reduction method is under test here, not the shipped geometry (that is
# test_flexbody_cli's): a lattice half as fine in θ and z builds in 6 s instead of 30 s.
COARSE = HousingGeometry(theta_cells_per_pitch=4, tooth_cells=2, z_cells_stack=2)


@pytest.fixture(scope="module")
def stator():
    g = COARSE
    fe = assemble(g, "stator")
    e = {m: DEFAULT_MATERIALS[m].youngs_modulus for m in fe.stiffness}
    rho = {m: DEFAULT_MATERIALS[m].density for m in fe.mass}
    red = craig_bampton(fe, bind_lattice_dofs(fe, g, interface_nodes(g, "stator")), e, rho,
                        {"armature": RANGE})
    return fe, red, e, rho


def _full_hz(fe, e_arm):
    mats = dict(DEFAULT_MATERIALS)
    mats["armature"] = Material(e_arm, 0.30, DEFAULT_MATERIALS["armature"].density)
    k, m = fe.matrices(mats)
    return natural_frequencies_full(k, m, 24)[6:]


@pytest.mark.parametrize("e_arm,tol", [(100e9, 0.005), (RANGE[0], 0.01), (RANGE[1], 0.01),
                                       (75e9, 0.01)])
def test_reduced_frequencies_match_full_fe_below_3500_hz(stator, e_arm, tol):
    fe, red, e, rho = stator
    pf = ParametricFlexbody.from_reduced(red)
    ev = jnp.array([e_arm if m == "armature" else e[m] for m in pf.materials])
    rv = jnp.array([rho[m] for m in pf.materials])
    full = _full_hz(fe, e_arm)
    band = full < 3500.0
    reduced = np.asarray(pf.natural_frequencies_hz(ev, rv, full.size))
    assert band.sum() >= 3          # modes of this geometry below 3.5 kHz, all compared
    np.testing.assert_allclose(reduced[band], full[band], rtol=tol)


def test_rigid_motion_is_exact_in_the_reduced_basis(stator):
    _, red, e, rho = stator
    k, m = red.matrices(e, rho)
    assert np.max(np.abs(k @ red.rigid)) < 1e-6 * np.max(np.abs(k)) * np.max(np.abs(red.rigid))
    mass = red.rigid[:, 0] @ m @ red.rigid[:, 0]
    assert mass == pytest.approx(sum(rho[x] * v for x, v in stator[0].volume.items()), rel=1e-9)


def test_frequency_derivative_wrt_armature_modulus_matches_finite_differences(stator):
    _, red, e, rho = stator
    pf = ParametricFlexbody.from_reduced(red)
    i = pf.materials.index("armature")
    ev = jnp.array([e[m] for m in pf.materials])
    rv = jnp.array([rho[m] for m in pf.materials])
    f = lambda x: pf.natural_frequencies_hz(ev.at[i].set(x), rv, 6)  # noqa: E731
    g = np.asarray(jax.jacfwd(f)(ev[i]))
    h = 1e-4 * ev[i]
    fd = np.asarray((f(ev[i] + h) - f(ev[i] - h)) / (2 * h))
    np.testing.assert_allclose(g, fd, rtol=0.01)
    g_rev = float(jax.grad(lambda x: jnp.sum(f(x)))(ev[i]))    # through a degenerate pair
    assert np.isfinite(g_rev) and g_rev == pytest.approx(float(np.sum(fd)), rel=0.01)


def test_single_mode_frf_is_the_sdof_expression(stator):
    _, red, e, rho = stator
    pf = ParametricFlexbody.from_reduced(red)
    ev = jnp.array([e[m] for m in pf.materials])
    rv = jnp.array([rho[m] for m in pf.materials])
    body = pf.modal_body(ev, rv, jnp.full(4, 0.02), n_modes=4)
    w = 2 * np.pi * np.array([700.0, 1500.0])
    h = body.frf(w, "accelerometer", "y", "accelerometer", "y", kind="receptance")
    a = body.shapes[body.node_index("accelerometer"), 1]
    i = body.node_index("accelerometer")
    r = np.asarray(body.residual_flexibility[:, i, 1, i, 1])       # the modes left out
    expected = np.sum(np.asarray(a**2)[None, :] / (np.asarray(body.omega**2)[None, :] - w[:, None]**2
                      + 2j * np.asarray(body.zeta * body.omega)[None, :] * w[:, None]), axis=1)
    expected = expected + sum(w ** (2 * p) * r[p] for p in range(r.shape[0]))
    np.testing.assert_allclose(np.asarray(h), expected, rtol=1e-12)
    def frf_mag(z):
        b = pf.modal_body(ev, rv, z, n_modes=4)
        return jnp.abs(b.frf(2 * np.pi * 1088.0, "accelerometer", "y", "armature 3", "x"))

    z0 = jnp.full(4, 0.02)
    dz = np.asarray(jax.grad(frf_mag)(z0))
    fd = np.array([(float(frf_mag(z0.at[k].add(1e-6))) - float(frf_mag(z0.at[k].add(-1e-6))))
                   / 2e-6 for k in range(4)])
    np.testing.assert_allclose(dz, fd, rtol=0.01, atol=1e-6 * np.max(np.abs(fd)))


def test_residual_flexibility_restores_a_truncated_frf_below_the_cut(stator):
    """Mode-acceleration correction (Craig & Kurdila 2006, Sec. 14.6) with its dynamic
    terms: keeping 4 modes plus Σ_p ω^(2p) R_p of the others reproduces the all-mode cross
    FRF below the left-out modes to O((ω/ω_cut)^(2P)), where the bare 4-mode sum misses
    by more."""
    _, red, e, rho = stator
    pf = ParametricFlexbody.from_reduced(red)
    ev = jnp.array([e[m] for m in pf.materials])
    rv = jnp.array([rho[m] for m in pf.materials])
    n_all = pf.stiffness.shape[1] - 6
    full = pf.modal_body(ev, rv, jnp.full(n_all, 0.02), n_modes=n_all)
    cut = pf.modal_body(ev, rv, jnp.full(4, 0.02), n_modes=4)
    assert full.residual_flexibility is None
    f_cut = float(cut.omega[-1]) / (2 * np.pi)
    w = 2 * np.pi * np.linspace(0.1, 0.3, 21) * f_cut
    args = ("accelerometer", "y", "armature 3", "x")
    h_full = np.asarray(full.frf(w, *args, kind="receptance"))
    h_cut = np.asarray(cut.frf(w, *args, kind="receptance"))
    h_bare = np.asarray(eqx.tree_at(lambda b: b.residual_flexibility, cut, None,
                                    is_leaf=lambda x: x is None).frf(w, *args, kind="receptance"))
    err = lambda h: np.linalg.norm(h - h_full) / np.linalg.norm(h_full)  # noqa: E731
    # bound: the first left-out mode's neglected term at 0.3 ω_cut, 0.3^(2P)
    bound = 0.3 ** (2 * RESIDUAL_TERMS)
    assert err(h_cut) < bound and err(h_bare) > 2 * err(h_cut), (err(h_cut), err(h_bare))


def test_reduced_model_round_trip_and_validation(stator, tmp_path):
    _, red, e, rho = stator
    path = tmp_path / "stator.npz"
    save_reduced(path, red)
    back = load_reduced(path)
    assert back.node_names == red.node_names
    np.testing.assert_array_equal(back.stiffness["armature"], red.stiffness["armature"])
    check_parameters(back, {"armature": 80e9})
    with pytest.raises(ReducedModelError, match="outside the declared range"):
        check_parameters(back, {"armature": 200e9})
    with pytest.raises(ReducedModelError, match="unknown material 'copper'"):
        check_parameters(back, {"copper": 1e9})
    data = dict(np.load(path))
    bad = dict(data, K_steel=data["K_steel"][:-1])
    np.savez(tmp_path / "bad_shape.npz", **bad)
    with pytest.raises(ReducedModelError, match=r"bad_shape\.npz: 'K_steel' must be square"):
        load_reduced(tmp_path / "bad_shape.npz")
    asym = data["M_steel"].copy()
    asym[0, 1] += 1.0
    np.savez(tmp_path / "asym.npz", **dict(data, M_steel=asym))
    with pytest.raises(ReducedModelError, match="'M_steel' is not symmetric"):
        load_reduced(tmp_path / "asym.npz")
    np.savez(tmp_path / "neg.npz", **dict(data, M_steel=-data["M_steel"], M_armature=-data["M_armature"]))
    with pytest.raises(ReducedModelError, match="not positive definite"):
        load_reduced(tmp_path / "neg.npz")
    np.savez(tmp_path / "nodes.npz", **dict(data, node_dofs=data["node_dofs"][:-1]))
    with pytest.raises(ReducedModelError, match="'node_dofs' must be"):
        load_reduced(tmp_path / "nodes.npz")


def test_pairing_takes_the_first_modes_the_test_sees():
    """The thesis lists "the first five elastic modes": no model mode is skipped for a
    better match, but a degenerate pair is one peak and the candidates (e.g. in-plane)
    are what the test sees."""
    model = [900.0, 905.0, 1500.0, 1650.0, 3100.0, 3100.0 * (1 + 1e-7), 3300.0]
    assert distinct_modes(model) == [0, 1, 2, 3, 4, 6]
    assert pair_first_modes(model, [986.0, 1516.0, 3133.0]) == [0, 1, 2]
    assert pair_first_modes(model, [1516.0, 986.0], candidates=[0, 3, 4]) == [3, 0]
    # one candidate list per measured mode (in-plane / out-of-plane targets)
    in_plane, out = [0, 2, 4, 5, 6], [1, 3]
    assert pair_first_modes(model, [986.0, 1516.0, 3133.0, 1657.0],
                            candidates=[in_plane] * 3 + [out]) == [0, 2, 4, 1]
    with pytest.raises(InputError, match="only 2 distinct"):
        pair_first_modes(model, [986.0, 1516.0, 3133.0], candidates=[0, 4, 5])
    with pytest.raises(InputError, match="2 candidate lists for 3"):
        pair_first_modes(model, [986.0, 1516.0, 3133.0], candidates=[[0], [1]])


def test_calibration_identifies_a_known_armature_modulus(stator):
    """Frequencies made by the model at E = 70 GPa; the fit starts 43 % off, at 100 GPa."""
    _, red, e, rho = stator
    pf = ParametricFlexbody.from_reduced(red)
    truth = dict(e, armature=70e9)
    ev = jnp.array([truth[m] for m in pf.materials])
    rv = jnp.array([rho[m] for m in pf.materials])
    measured = np.asarray(pf.natural_frequencies_hz(ev, rv, 8))[[0, 2, 4, 6]]
    # the synthetic modes' own pairing: mode 4 has a near-degenerate twin (mode 3, split
    # by the square corners), which nearest-frequency pairing could swap
    cal = calibrate(pf, e, rho, measured, free=("armature",), pairing=[0, 2, 4, 6])
    assert cal.converged
    assert cal.modulus["armature"] == pytest.approx(70e9, rel=1e-6)
    assert np.max(np.abs(cal.error_percent)) < 1e-6
    assert "| 1 |" in cal.table("stator")
    with pytest.raises(InputError, match="free material 'copper'"):
        calibrate(pf, e, rho, measured, free=("copper",))


def test_matrix_market_import_reads_the_same_model(stator, tmp_path):
    """A user's own reduction as Matrix Market files + model.toml loads like the .npz."""
    import scipy.io

    _, red, e, rho = stator
    lines = [f"node_names = {list(red.node_names)!r}".replace("'", '"'),
             f"node_dofs = {red.node_dofs.tolist()}", 'rigid_file = "rigid.mtx"']
    scipy.io.mmwrite(tmp_path / "rigid.mtx", red.rigid)
    for m in red.materials:
        scipy.io.mmwrite(tmp_path / f"K_{m}.mtx", red.stiffness[m])
        scipy.io.mmwrite(tmp_path / f"M_{m}.mtx", red.mass[m])
        lo, hi = red.modulus_range.get(m, (red.nominal_modulus[m],) * 2)
        lines += [f"[materials.\"{m}\"]", f'stiffness_file = "K_{m}.mtx"', f'mass_file = "M_{m}.mtx"',
                  f"modulus_pa = [{red.nominal_modulus[m]!r}, {lo!r}, {hi!r}]",
                  f"density_kg_m3 = {red.nominal_density[m]!r}"]
    (tmp_path / "model.toml").write_text("\n".join(lines) + "\n")
    back = load_reduced(tmp_path)
    assert back.node_names == red.node_names
    np.testing.assert_allclose(back.mass["steel"], red.mass["steel"], rtol=1e-12)
    (tmp_path / "model.toml").write_text("node_names = []\n")
    with pytest.raises(ReducedModelError, match="model.toml: missing key 'materials'"):
        load_reduced(tmp_path)


def test_reduced_frf_matches_a_direct_full_fe_harmonic_solve(stator):
    """Receptance (K − ω²M)⁻¹ of the full FE vs the reduced model, away from resonances."""
    fe, red, e, rho = stator
    nodes = {nd.name: nd for nd in interface_nodes(COARSE, "stator")}
    k, m = fe.matrices(material_table(e, rho))
    a_dof = vertex_dofs(fe.basis, fe.basis.mesh, nodes["accelerometer"])[1]
    b_dof = vertex_dofs(fe.basis, fe.basis.mesh, nodes["armature 3"])[0]
    full_hz = _full_hz(fe, e["armature"])
    pf = ParametricFlexbody.from_reduced(red)
    ev = jnp.array([e[x] for x in pf.materials])
    rv = jnp.array([rho[x] for x in pf.materials])
    n_el = pf.stiffness.shape[1] - 6
    body = pf.modal_body(ev, rv, jnp.full(n_el, 1e-9), n_modes=n_el, suspension_hz=1e-3,
                         suspension_zeta=1e-9)
    for f_hz in (500.0, 1500.0, 3200.0):
        assert np.min(np.abs(full_hz / f_hz - 1.0)) > 0.05      # away from resonances
        w = 2 * np.pi * f_hz
        force = np.zeros(k.shape[0])
        force[b_dof] = 1.0
        direct = sla.spsolve((k - w**2 * m).tocsc(), force)[a_dof]
        reduced = complex(body.frf(w, "accelerometer", "y", "armature 3", "x",
                                   kind="receptance"))
        assert reduced.real == pytest.approx(direct, rel=0.01)


def test_only_the_motor_housing_has_bearing_seats():
    """The hammer-tested parts and assembly have empty bores (no RBE2 ring); a lone
    cover carries three rim points so that its boundary pins down the rigid motion."""
    g = HousingGeometry()
    names = {p: [nd.name for nd in interface_nodes(g, p)] for p in ("KT", "assembly", "housing")}
    assert names["KT"] == ["KT hammer", "KT rim 120", "KT rim 240"]
    assert not any(n.endswith("seat") for n in names["assembly"])
    assert [nd.name for nd in interface_nodes(g, "housing") if nd.rigid_ring] == \
        ["KTA seat", "KT seat"]
    assert set(names["assembly"]) == set(names["housing"]) - {"KTA seat", "KT seat"}
    with pytest.raises(InputError, match="unknown part 'cover'"):
        interface_nodes(g, "cover")
