"""Simulation: equilibrium, solver agreement, vmap = loop, gradients, failures, linearisation."""

import dataclasses

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import motorjax as mj
from motorjax import ConfigError
from motorjax.signal import order_amplitudes, to_db
from motorjax.simulate import integrate_fixed, record_lengths, sample_times, sweep
from motorjax.errors import InputError

ORDERS = np.arange(1, 20)
RPM = 10000.0


@pytest.fixture(scope="module")
def model():
    return mj.atlas_example()


@pytest.fixture(scope="module")
def y0(model):
    return mj.static_equilibrium(model)


@pytest.fixture(scope="module")
def modal_model():
    """The motor on the assumed modal housing (config modes: ring modes leave the seats
    still, and the housing's mass and inertia are the config's), for closed-form checks."""
    return mj.atlas_example(housing={"model": "modes"}, flexbody={"seat_compliance": False})


def test_static_equilibrium_balances_the_rotor_weight(model, y0):
    acc = model.vector_field(0.0, y0, {"omega": 0.0})
    assert float(jnp.max(jnp.abs(acc))) < 1e-6                  # m/s², at rest
    f = model.bearing_forces(0.0, y0, 0.0)
    weight = float(model.rotor.mass * model.gravity)
    assert float(jnp.sum(f[:, 1])) == pytest.approx(weight, rel=1e-9)
    assert abs(float(jnp.sum(f[:, 0]))) < 1e-9 * weight


def _order_db(model, signal):
    return np.asarray(to_db(order_amplitudes(signal, model.settings.sample_hz, RPM / 60, ORDERS)))


def test_default_configuration_is_not_chaotic(model, y0):
    """Non-chaotic: two different initial states converge to the same steady state.

    The preloaded bearings keep every ball loaded (no loss of contact, no impacts) and
    the forcing is far below the static preload, so the response is a stable
    (quasi-)periodic orbit: a 1 µm kick of the rotor is forgotten within the settling.
    """
    n_settle, n_samples = record_lengths(model, settle_s=0.3, record_s=0.25)
    a, _ = integrate_fixed(model, y0, RPM, n_settle, n_samples)
    kicked = y0.at[1].add(1e-6).at[0].add(-1e-6)
    b, _ = integrate_fixed(model, kicked, RPM, n_settle, n_samples)
    # 0.01 dB: a tenth of the solver-comparison bound; a chaotic orbit differs by dBs
    np.testing.assert_allclose(_order_db(model, b), _order_db(model, a), atol=0.01)


@pytest.mark.slow
def test_fast_path_agrees_with_scipy_dop853(model, y0):
    """Shaft orders 1X–19X of the fixed-step RK4 path vs solve_ivp DOP853 (tight tol) over
    the record, both from the RK4 path's state at the end of the settling (what is left
    of the transient is then the same for both)."""
    settle, record = 0.2, 0.25
    n_settle, n_samples = record_lengths(model, settle, record)
    fast, _ = integrate_fixed(model, y0, RPM, n_settle, n_samples)
    _, y_settled = integrate_fixed(model, y0, RPM, n_settle, 0)
    s = model.settings
    ts = np.asarray(sample_times(model, n_settle, n_samples))
    args = {"omega": RPM * 2 * np.pi / 60}
    vf = jax.jit(lambda t, y: model.vector_field(t, y, args))
    acc = jax.jit(jax.vmap(lambda t, y: model.accelerometer(t, y, args)))
    sol = solve_ivp(lambda t, y: np.asarray(vf(t, y)), (n_settle / s.step_hz, ts[-1]),
                    np.asarray(y_settled), method="DOP853", t_eval=ts, rtol=1e-11, atol=1e-15)
    assert sol.success
    ref = np.asarray(acc(jnp.asarray(ts), jnp.asarray(sol.y.T)))
    db_fast, db_ref = _order_db(model, fast), _order_db(model, ref)
    floor = np.median(np.asarray(to_db(mj.signal.amplitude_spectrum(ref, s.sample_hz)[1])))
    print("orders dB (DOP853):", np.round(db_ref, 2), "floor", round(float(floor), 1))
    print("fast − DOP853 [dB]:", np.round(db_fast - db_ref, 4))
    assert np.sum(db_ref > floor + 20) >= 15, "the orders must stand above the numerical floor"
    np.testing.assert_allclose(db_fast, db_ref, atol=0.1)


@pytest.mark.slow
def test_adaptive_diffrax_path_agrees_with_fast_path(model, y0):
    """Dopri8 (rtol 1e-9) against the fixed-step RK4 path: shaft orders within 0.1 dB
    (a tenth of the 1 dB level weight of the running fit, motorjax.fit.job.LEVEL_SIGMA_DB).
    (In the time domain they differ by 2.0e-4 of the signal scale: RK4's error in the forced response of the stiffest kept modes, ω Δt up to 0.89.
    docs/theory/model.md, Housing.)"""
    settle, record = 0.05, 0.05
    a = mj.steady_state(model, RPM, y0=y0, settle_s=settle, record_s=record)
    b = mj.steady_state(model, RPM, y0=y0, settle_s=settle, record_s=record, method="adaptive",
                        rtol=1e-9, atol=1e-12)
    assert bool(b.ok)
    db_a, db_b = _order_db(model, a.acceleration), _order_db(model, b.acceleration)
    floor = np.median(np.asarray(to_db(mj.signal.amplitude_spectrum(b.acceleration,
                                                                    model.settings.sample_hz)[1])))
    assert np.sum(db_b > floor + 20) >= 10, "the orders must stand above the numerical floor"
    np.testing.assert_allclose(db_a, db_b, atol=0.1)


@pytest.mark.slow
def test_vmapped_sweep_equals_python_loop(model):
    rpms = [7000.0, 8500.0, 10000.0]
    kw = dict(settle_s=0.05, record_s=0.05)
    sw = sweep(model, rpms, **kw)
    assert bool(jnp.all(sw.ok))
    for i, r in enumerate(rpms):
        single = mj.steady_state(model, r, **kw)
        np.testing.assert_allclose(np.asarray(sw.acceleration[i]),
                                   np.asarray(single.acceleration), rtol=1e-9, atol=1e-12)


def test_sweep_reports_a_failed_speed_instead_of_inf(model):
    """An RK4 step far beyond its stability limit blows up: reported per RPM. (A config
    asking for such a step is refused up front; a model changed in Python is not.)"""
    with pytest.raises(ConfigError, match="unstable"):
        mj.atlas_example(simulation={"step_hz": 4000.0, "output_decimation": 1})
    coarse = dataclasses.replace(model, settings=dataclasses.replace(
        model.settings, step_hz=4000.0, output_decimation=1))
    sw = sweep(coarse, [3000.0], settle_s=0.0, record_s=0.05)
    assert sw.failures() == [3000.0]


@pytest.mark.parametrize("rpm", [0.0, -100.0, float("nan")])
def test_bad_rpm_is_rejected(model, rpm):
    with pytest.raises(InputError, match="rpm must be finite and > 0"):
        mj.steady_state(model, rpm)


# the parameters whose derivatives are checked through the simulation, each with the
# line it moves: (name, where in the model, index into that array or None, line
# frequency as a function of the model); a tuple of places is set to one value
DERIVATIVES = (
    ("unbalance mass", lambda m: m.rotor.unbalance_mass, None, lambda m: RPM / 60),
    ("EM tangential 6X", lambda m: m.excitation.amplitudes, 0, lambda m: 6 * RPM / 60),
    ("modal damping, ring n=2", lambda m: m.housing.zeta, 8, lambda m: 12 * RPM / 60),
    # the clearance moves the contact circles (cage speed); the sideband line follows
    ("clearance, both bearings", lambda m: (m.bearings[0].clearance, m.bearings[1].clearance),
     None, lambda m: 8 * float(m.bearings[0].cage_ratio()) * RPM / 60 - RPM / 60),  # BPFO − 1X
)


def _value(model, where, index):
    leaf = where(model)
    leaf = leaf[0] if isinstance(leaf, tuple) else leaf
    return leaf if index is None else leaf[index]


def _with_parameters(model, p):
    """The model with the DERIVATIVES' parameters set to ``p``."""
    for (_, where, index, _), v in zip(DERIVATIVES, p):
        old = where(model)
        new = (tuple(v for _ in old) if isinstance(old, tuple)
               else v if index is None else old.at[index].set(v))
        model = eqx.tree_at(where, model, new)
    return model


@pytest.mark.slow
def test_derivatives_through_the_simulation_match_central_differences(model, y0):
    """Each line's derivative with respect to the parameter that sets it, in the forward
    mode the updating job's Jacobians use (one ``jax.jacfwd`` for all four), against
    central differences (h = 1e-4·v; 1e-3·c for the clearance, whose line moves less)."""
    n_settle, n_samples = record_lengths(model, settle_s=0.15, record_s=0.2)
    lines = jnp.array([f(model) for *_, f in DERIVATIVES])

    def levels(p):
        sig, _ = integrate_fixed(_with_parameters(model, p), y0, RPM, n_settle, n_samples)
        return mj.signal.amplitude_at(sig, model.settings.sample_hz, lines)

    p0 = jnp.array([float(_value(model, where, index)) for _, where, index, _ in DERIVATIVES])
    jac = np.asarray(jax.jit(jax.jacfwd(levels))(p0))
    assert np.all(np.isfinite(jac))
    forward = jax.jit(levels)                        # one compilation for every evaluation
    for i, (name, *_) in enumerate(DERIVATIVES):
        h = (1e-3 if name.startswith("clearance") else 1e-4) * float(p0[i])
        step = jnp.zeros(len(p0)).at[i].set(h)
        fd = (float(forward(p0 + step)[i]) - float(forward(p0 - step)[i])) / (2 * h)
        assert jac[i, i] != 0.0, name
        # 2 %: central differences at these steps are far closer than that on a smooth
        # line; 2 % catches a wrong derivative (sign, factor, a path cut) without chasing
        # FD noise
        assert jac[i, i] == pytest.approx(fd, rel=0.02), name


@pytest.mark.slow
def test_linearisation_matches_the_vector_field_and_keeps_uncoupled_modes(modal_model):
    model = modal_model
    y0 = mj.static_equilibrium(model)
    lin = mj.linearize(model, 1.0, y0=y0)
    dy = 1e-9 * jnp.ones_like(y0)
    args = {"omega": 2 * np.pi / 60}
    f = lambda y: model.vector_field(0.0, y, args)  # noqa: E731
    # 1e-5: the central difference's O(dy²) error, dy = 1 nm against µm Hertz deflections
    np.testing.assert_allclose(np.asarray(lin.a @ dy), np.asarray((f(y0 + dy) - f(y0 - dy)) / 2),
                               rtol=1e-5, atol=1e-12)
    # the stator ring modes do not move the bearing seats: unchanged by the rotor
    for f_ring in (1997.0, 3180.0):
        # 0.5 Hz: half the thesis' 1 Hz reporting grid (the pole itself is exact, see below)
        assert np.min(np.abs(np.asarray(lin.natural_hz) - f_ring * np.sqrt(1 - 0.02**2))) < 0.5


def test_linear_frf_matches_an_independent_modal_superposition(modal_model):
    """Armature 3:y → accelerometer. (1) The FRF by direct solve of (iωI − A) x = B equals
    the state-space modal superposition C V diag(1/(iω − λ)) V⁻¹ B + D from the
    eigenvectors of A, to rounding (1e-9, against 4e-13 measured). (2) The stator ring
    pair's poles, uncoupled from the rotor, are the housing's closed-form ones."""
    model = modal_model
    lin = mj.linearize(model, 1.0)
    hb = model.housing
    f = np.linspace(200.0, 3000.0, 15)
    h_motor = np.asarray(mj.simulate.linear_frf(model, lin, jnp.asarray(f), "armature 3", "y"))
    a = np.asarray(lin.a)
    lam, v = np.linalg.eig(a)
    n = 4 + model.n_modes
    b = np.zeros(2 * n)
    b[n + 4:] = np.asarray(hb.shapes[hb.node_index("armature 3"), 1])
    c_row = np.asarray(model.accelerometer_direction @ hb.shapes[model.accelerometer_node])
    c, d = c_row @ a[n + 4:], c_row @ b[n + 4:]
    modal_b = np.linalg.solve(v, b)
    h_ss = np.array([(c @ v) @ (modal_b / (1j * w - lam)) + d for w in 2 * np.pi * f])
    np.testing.assert_allclose(h_ss, h_motor, rtol=1e-9)

    # the ring pair leaves the seats still, so the rotor cannot touch it: its poles are
    # the housing's own, −ζω_r ± iω_r√(1 − ζ²), exactly (to the eigensolver's rounding)
    ring = [i for i, m in enumerate(hb.mode_names) if m.startswith("stator ring n=2")]
    for r in ring:
        pole = -hb.zeta[r] * hb.omega[r] + 1j * hb.omega[r] * np.sqrt(1 - hb.zeta[r] ** 2)
        assert np.min(np.abs(lam - complex(pole))) < 1e-9 * float(hb.omega[r])


def test_gyroscopic_whirl_split_grows_with_speed(modal_model):
    """At rest the motor's rocking pair on the suspension is (nearly) degenerate; with
    spin the flywheel's polar inertia splits it, forward branch rising with speed (the
    free-free nutation frequency tends to I_p Ω / I_d of the whole motor)."""
    model = modal_model
    rpms, f = mj.simulate.natural_frequencies_vs_speed(model, [1.0, 5000.0, 10000.0])
    forward = f[:, 5]            # the branch above the 5 Hz suspension modes
    assert forward[0] < 6.0 < forward[1] < forward[2]
    cfg = mj.load_config(mj.default_config_path())
    h, r = cfg.housing, model.rotor
    m_h, m_r = h.mass_kg, float(r.mass)
    z_c = (m_h * h.cg_z_m + m_r * float(r.cg_z)) / (m_h + m_r)
    i_d_total = (h.inertia_xx_kg_m2 + m_h * (h.cg_z_m - z_c) ** 2
                 + float(r.diametral_inertia) + m_r * (float(r.cg_z) - z_c) ** 2)
    omega = 10000 * 2 * np.pi / 60
    assert forward[2] == pytest.approx(float(model.rotor.polar_inertia) * omega / i_d_total
                                       / (2 * np.pi), rel=0.05)   # the asymptote
    # neglects the 5 Hz suspension and the bearings' flexibility: a few per cent


def test_seat_kinematics_is_the_station_motion_less_the_seat_motion(model):
    """δ = x_r(z) − Φ_s q_h with x_r(z) = (x + θy (z − z_g), y − θx (z − z_g)) (motorjax.rotor
    docstring), written out per bearing against the one matrix the simulator uses; its
    transpose puts +f on the rotor as (F_x, F_y, −(z − z_g) F_y, (z − z_g) F_x) and −f on
    the seats' modal coordinates (virtual work)."""
    rng = np.random.default_rng(3)
    q = rng.normal(size=4 + model.n_modes) * 1e-5
    f = rng.normal(size=(2, 2)) * 100.0
    d = np.asarray(model.seat_kinematics())
    r, seats = model.rotor, np.asarray(model.housing.shapes)[list(model.seat_nodes), :2]
    for b in range(2):
        arm = float(model.bearing_z[b] - r.cg_z)
        station = np.array([q[0] + q[3] * arm, q[1] - q[2] * arm])
        np.testing.assert_allclose(d[2 * b:2 * b + 2] @ q, station - seats[b] @ q[4:],
                                   rtol=1e-12, atol=1e-18)
    arms = np.asarray(model.bearing_z - r.cg_z)
    rotor_force = np.array([f[:, 0].sum(), f[:, 1].sum(), -(arms * f[:, 1]).sum(),
                            (arms * f[:, 0]).sum()])
    np.testing.assert_allclose(f.reshape(4) @ d, np.concatenate(
        [rotor_force, -np.einsum("bdm,bd->m", seats, f)]), rtol=1e-12, atol=1e-12)


def test_rotor_acceleration_is_the_docstring_equations(model):
    """m ẍ = F_x, m ÿ = F_y − m g, I_d θ̈x + I_p Ω θ̇y = M_x, I_d θ̈y − I_p Ω θ̇x = M_y."""
    r, g, omega = model.rotor, 9.81, 1047.0
    v, gen = np.array([0.1, -0.2, 3.0, -5.0]), np.array([10.0, 20.0, 0.3, -0.4])
    m, i_d, i_p = float(r.mass), float(r.diametral_inertia), float(r.polar_inertia)
    expected = [gen[0] / m, gen[1] / m - g, (gen[2] - i_p * omega * v[3]) / i_d,
                (gen[3] + i_p * omega * v[2]) / i_d]
    np.testing.assert_allclose(np.asarray(r.acceleration(jnp.asarray(v), jnp.asarray(gen),
                                                         omega, g)), expected, rtol=1e-13)


def test_em_modal_force_is_the_projection_of_the_armature_forces(model):
    """The simulator's modal EM force equals Φᵀ F of the forces at the armature centres."""
    arm = model.housing.shapes[jnp.asarray(model.armature_nodes)]
    t, omega = 0.0123, 1047.0
    direct = jnp.einsum("kdm,kd->m", arm, model.excitation.forces(t, omega))
    np.testing.assert_allclose(np.asarray(model.excitation.modal_force(t, omega, arm)),
                               np.asarray(direct), rtol=1e-12, atol=1e-12)


@pytest.mark.slow
def test_seat_compliance_restores_the_bearing_modes_of_the_full_housing():
    """60 kept modes against all 150 below 55 kHz (linearised at 10000 RPM): the left-out
    modes soften the bearing seats, so without their compliance the rotor-on-bearing
    modes come out high; with it in series with the contacts they agree to the one
    fixed-point pass's error, (k R₀)²/2 ≤ 0.3 % in frequency (k R₀ ≤ 0.077, the
    MotorModel.bearing_forces docstring)."""
    cfg = mj.load_config(mj.default_config_path())

    def natural_hz(n_modes, seat_compliance):
        c = cfg.replace("flexbody", n_modes=n_modes, seat_compliance=seat_compliance
                        ).replace("simulation", step_hz=131072.0)
        f = np.asarray(mj.linearize(mj.motor_from_config(c), RPM).natural_hz)
        return f[(f > 20.0) & (f < 3500.0)]

    full = natural_hz(150, False)
    bare, seated = natural_hz(60, False), natural_hz(60, True)
    assert bare.size == seated.size == full.size
    assert np.max(bare / full - 1) > 0.015            # the bearing modes, 1.7-2.7 % high
    np.testing.assert_allclose(seated, full, rtol=0.003)


def test_seat_compliance_needs_the_fe_housing():
    cfg = mj.load_config(mj.default_config_path())
    cfg = cfg.replace("housing", model="modes").replace("flexbody", seat_compliance=True)
    with pytest.raises(ConfigError, match="seat_compliance = true needs the FE housing"):
        mj.motor_from_config(cfg)


def test_a_repeated_steady_state_compiles_nothing(caplog):
    """The fixed-step steady state is compiled once per model structure: a second call
    with a new speed and new parameter values (same shapes) compiles nothing."""
    import logging

    import equinox as eqx

    model = mj.motor_from_config(mj.atlas_config())
    mj.steady_state(model, 9000.0, settle_s=0.01, record_s=0.05)
    other = eqx.tree_at(lambda m: m.excitation.amplitudes, model,
                        model.excitation.amplitudes * 1.1)
    jax.config.update("jax_log_compiles", True)
    try:
        with caplog.at_level(logging.WARNING):
            caplog.clear()
            mj.steady_state(other, 9100.0, settle_s=0.01, record_s=0.05)
    finally:
        jax.config.update("jax_log_compiles", False)
    compiled = [r.getMessage() for r in caplog.records if "Compiling" in r.getMessage()
                and "_steady_fixed" in r.getMessage()]
    assert not compiled, compiled
