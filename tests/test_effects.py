"""Candidate effects: each null value is the base model; one physical check per effect."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import motorjax as mj
import motorjax.signal
from motorjax import ConfigError
from motorjax.effects import EFFECTS, NAMES, EffectContext, fitted_in
from motorjax.fit.job import stages
from motorjax.parameters import PARAMETERS
from motorjax.fit.features import LINE_HALF_WIDTH_HZ
from motorjax.flexbody.housing import fe_housing, load_part
from motorjax.flexbody.modal import add_point_mass
from motorjax.signal import order_amplitudes, to_db

SHORT = dict(settle_s=0.15, record_s=0.25)


@pytest.fixture(scope="module")
def cfg():
    return mj.load_config(mj.default_config_path())


@pytest.fixture(scope="module")
def base(cfg):
    model = mj.motor_from_config(cfg)
    return model, np.asarray(mj.steady_state(model, 10000.0, **SHORT).acceleration)


@pytest.fixture(scope="module")
def states(base):
    """Random states about the static equilibrium (µm, µrad and mm/s scales) and times
    within the forcing ramp and after it: where the vector field is compared."""
    model = base[0]
    y0 = np.asarray(mj.static_equilibrium(model))
    rng = np.random.default_rng(7)
    n = y0.size // 2
    scale = np.concatenate([np.full(n, 1e-6), np.full(n, 1e-3)])
    ys = [jnp.asarray(y0 + scale * rng.standard_normal(y0.size)) for _ in range(4)]
    return list(zip((0.01, 0.37, 0.61, 1.23), ys))


def _outputs(model, states):
    args = {"omega": 10000.0 * 2 * np.pi / 60}
    return [np.concatenate([np.asarray(model.vector_field(t, y, args)),
                            np.atleast_1d(np.asarray(model.accelerometer(t, y, args)))])
            for t, y in states]


def _traced_null(name):
    """The effect at its null value with every numeric field as a JAX array, so that
    it takes its full path (no shortcut for concrete zeros)."""
    p = EFFECTS[name]()
    return dataclasses.replace(p, **{f.name: jnp.asarray(getattr(p, f.name))
                                     for f in dataclasses.fields(p)
                                     if isinstance(getattr(p, f.name), float)})


@pytest.mark.parametrize("name", NAMES)
def test_switching_an_effect_on_at_its_null_value_is_the_base_model_bit_for_bit(
        cfg, base, states, name):
    """Vector field and accelerometer at random states, to the last bit."""
    m = mj.motor_from_config(mj.with_effect(cfg, name))
    for a, b in zip(_outputs(m, states), _outputs(base[0], states)):
        assert np.array_equal(a, b), name


@pytest.mark.parametrize("name", NAMES)
def test_the_full_path_at_the_null_value_reproduces_the_base_model(cfg, base, states, name):
    """The effect's traced path (what a fit differentiates) at its null value: the same
    vector field to rounding (1e-12 of its scale; the softened joint layer is rebuilt
    through the eigen-solution, where float64 rounding enters)."""
    model = base[0]
    fe = fe_housing(cfg)
    m = _traced_null(name).apply(model, EffectContext(cfg, fe, fe.positions))
    for a, b in zip(_outputs(m, states), _outputs(model, states)):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * np.abs(b).max())


def test_the_null_checks_can_fail(cfg, base, states):
    """A defect of 0.1 nm, far below anything measurable, already breaks equality."""
    m = mj.motor_from_config(mj.with_effect(cfg, "outer_race_defect", depth_m=1e-10))
    assert not all(np.array_equal(a, b) for a, b in zip(_outputs(m, states),
                                                         _outputs(base[0], states)))


def test_unknown_effect_and_bad_parameter_are_config_errors(cfg):
    with pytest.raises(ConfigError, match="unknown effect 'bearing_rust'"):
        mj.with_effect(cfg, "bearing_rust")
    with pytest.raises(ConfigError, match="effects.outer_race_defect.depth_m"):
        mj.with_effect(cfg, "outer_race_defect", depth_m=-1e-6)


def _kt_bpfo(model, rpm):
    """BPFO = N f_r r_i/(r_i + r_o) from the KT bearing's contact circles (Eq. 2.10)."""
    kt = model.bearings[1]
    return kt.n_balls * rpm / 60.0 * float(kt.cage_ratio())


@pytest.mark.slow
def test_outer_race_defect_line_sits_at_bpfo_and_grows_with_depth(cfg):
    levels = []
    for depth in (0.0, 1e-6, 2e-6):
        model = mj.motor_from_config(mj.with_effect(cfg, "outer_race_defect", depth_m=depth))
        res = mj.steady_state(model, 10000.0, record_s=0.5)       # 2 Hz lines: enough here
        bpfo = _kt_bpfo(model, 10000.0)
        f, a = np.asarray(res.freq_hz), np.asarray(res.amplitude_db)
        if depth > 0:
            f_peak, _ = mj.signal.peak_frequency(f, a, 0.97 * bpfo, 1.03 * bpfo)
            assert f_peak == pytest.approx(bpfo, rel=0.005)     # 2.6 Hz: the ±2.5 Hz line window
        levels.append(float(to_db(mj.signal.amplitude_at(res.acceleration, res.sample_hz,
                                                         jnp.array([bpfo])))[0]))
    assert levels[0] < levels[1] < levels[2]


def _kt_rates(model, rpm):
    """(f_r, FTF, BPFI, BSF) [Hz] of the KT bearing from its contact circles: FTF = f_r c,
    BPFI = N f_r (1 − c) (Eqs. 2.8–2.12), BSF = (f_r − FTF) r_i / r_b (rolling without
    slip), c = r_i/(r_i + r_o) the cage ratio."""
    kt = model.bearings[1]
    circles = kt.circles()
    f_r = rpm / 60.0
    c = float(circles.cage_ratio)
    spin = float(circles.inner_radius / (0.5 * circles.effective_ball_diameter))
    return f_r, f_r * c, kt.n_balls * f_r * (1 - c), f_r * (1 - c) * spin


def _line_levels(cfg, effect, depths, lines_of):
    """Per depth, (the peak frequency near each line [Hz] or None at depth 0, the level at
    each line [dB]) of the 10000 RPM steady state with ``effect`` at that depth; the
    lines from ``lines_of(model)``."""
    out = []
    for depth in depths:
        model = mj.motor_from_config(mj.with_effect(cfg, effect, depth_m=depth))
        res = mj.steady_state(model, 10000.0, record_s=0.5)       # 2 Hz lines
        lines = lines_of(model)
        f, a = np.asarray(res.freq_hz), np.asarray(res.amplitude_db)
        peaks = [mj.signal.peak_frequency(f, a, 0.99 * c, 1.01 * c)[0] for c in lines] \
            if depth > 0 else None
        levels = np.asarray(to_db(mj.signal.amplitude_at(res.acceleration, res.sample_hz,
                                                         jnp.asarray(lines))))
        out.append((lines, peaks, levels))
    return out


@pytest.mark.slow
def test_inner_race_defect_lines_sit_at_bpfi_and_its_shaft_sidebands(cfg):
    """The bump turning with the shaft: a line at BPFI and, the load zone modulating it
    once a revolution, at BPFI ± f_r (McFadden & Smith 1984), each within the ±2.5 Hz
    window a line's level is read in (motorjax.fit.features) and rising with the depth
    over the round bearing's level."""
    def lines(model):
        f_r, _, bpfi, _ = _kt_rates(model, 10000.0)
        return [bpfi, bpfi - f_r, bpfi + f_r]
    (_, _, l0), (c, peaks, l1) = _line_levels(cfg, "inner_race_defect", (0.0, 2e-6), lines)
    np.testing.assert_allclose(peaks, c, rtol=0, atol=LINE_HALF_WIDTH_HZ)
    assert np.all(l1 > l0)


@pytest.mark.slow
def test_ball_defect_lines_sit_at_twice_the_ball_spin_and_its_cage_sidebands(cfg):
    """A bump on one ball meets both races once a spin: a line at 2·BSF and, the ball
    carried round by the cage through the load zone, at 2·BSF ± FTF (Randall & Antoni
    2011), each within the ±2.5 Hz line window and rising with the depth."""
    def lines(model):
        _, ftf, _, bsf = _kt_rates(model, 10000.0)
        return [2 * bsf, 2 * bsf - ftf, 2 * bsf + ftf]
    (_, _, l0), (c, peaks, l1) = _line_levels(cfg, "ball_defect", (0.0, 2e-6), lines)
    np.testing.assert_allclose(peaks, c, rtol=0, atol=LINE_HALF_WIDTH_HZ)
    assert np.all(l1 > l0)


def test_sensor_mass_lowers_the_modes_as_rayleighs_quotient_predicts(cfg):
    _, body, e, rho = load_part(cfg, "KT")
    b0 = body.modal_body(e, rho, jnp.full(12, 0.02), n_modes=12)
    m = 0.005
    b1 = add_point_mass(b0, "KT hammer", m)
    s = np.asarray(b0.shapes[b0.node_index("KT hammer")])        # (3, n)
    f0, f1 = np.asarray(b0.omega[6:]), np.asarray(b1.omega[6:])
    rayleigh = f0 / np.sqrt(1.0 + m * np.sum(s[:, 6:] ** 2, axis=0))
    assert np.all(f1 <= f0 * (1 + 1e-12))
    # 1 %: Rayleigh's quotient with the unloaded shape errs by O((m|s|²)²), under 1 % here
    np.testing.assert_allclose(f1, rayleigh, rtol=0.01)
    assert np.max(1 - f1 / f0) > 0.005      # the mass matters for some mode


def test_stiff_joints_tend_to_the_welded_assembly_and_soft_ones_lower_the_modes(cfg):
    welded = np.asarray(mj.motor_from_config(cfg).housing.omega[6:12])
    stiff = mj.motor_from_config(mj.with_effect(cfg, "joint_compliance",
                                                kt_compliance_m3_per_n=1e-19,
                                                kta_compliance_m3_per_n=1e-19))
    soft = mj.motor_from_config(mj.with_effect(cfg, "joint_compliance",
                                               kt_compliance_m3_per_n=1e-12,
                                               kta_compliance_m3_per_n=1e-12))
    np.testing.assert_allclose(np.asarray(stiff.housing.omega[6:12]), welded, rtol=1e-5)
    assert np.all(np.asarray(soft.housing.omega[6:12]) < welded)


def test_lamination_damping_damps_the_axial_modes_more_than_the_in_plane_ones(cfg):
    from motorjax.effects.lamination_damping import axial_share
    base = mj.motor_from_config(cfg)
    damped = mj.motor_from_config(mj.with_effect(cfg, "lamination_damping", loss_factor=0.05))
    a = np.asarray(axial_share(base.housing, base.armature_nodes))[6:]
    dz = np.asarray(damped.housing.zeta - base.housing.zeta)[6:]
    # exact but for the rounding of ζ_base + extra − ζ_base (a few ulp of ζ = 0.02)
    eps = 4 * np.finfo(float).eps * float(np.max(base.housing.zeta))
    np.testing.assert_allclose(dz, 0.025 * a, rtol=1e-12, atol=eps)
    assert dz[np.argmax(a)] > 10 * dz[np.argmin(a)]
    np.testing.assert_array_equal(np.asarray(damped.housing.zeta[:6]),
                                  np.asarray(base.housing.zeta[:6]))


@pytest.mark.slow
def test_misalignment_raises_2x(cfg, base):
    model, signal = base
    mis = mj.motor_from_config(mj.with_effect(cfg, "misalignment", force_2x_n=2.0))
    sig = mj.steady_state(mis, 10000.0, **SHORT).acceleration
    fs = model.settings.sample_hz
    a0 = to_db(order_amplitudes(jnp.asarray(signal), fs, 10000 / 60, [2]))[0]
    a1 = to_db(order_amplitudes(sig, fs, 10000 / 60, [2]))[0]
    assert a1 > a0 + 6.0


def test_contact_angle_shift_moves_the_cage_speed_as_the_contact_circles_say(cfg):
    from motorjax.bearing.geometry import contact_circles
    model = mj.motor_from_config(mj.with_effect(cfg, "contact_angle", delta_angle_rad=-0.1,
                                                 delta_clearance_m=2e-6))
    b, c = cfg.bearing("KT"), model.bearings[1]
    expected = contact_circles(b.inner_groove_radius_m, b.inner_groove_curvature_radius_m,
                               b.outer_groove_radius_m, b.outer_groove_curvature_radius_m,
                               b.ball_radius_m, b.contact_angle_rad - 0.1,
                               b.clearance_m + 2e-6).cage_ratio
    assert float(c.cage_ratio()) == pytest.approx(float(expected), rel=1e-12)


@pytest.mark.slow
def test_inner_race_waviness_with_n_balls_waves_excites_bpfi(cfg):
    def bpfi_level(model):
        res = mj.steady_state(model, 10000.0, record_s=0.5)
        kt = model.bearings[1]
        bpfi = 10000 / 60 * kt.n_balls - _kt_bpfo(model, 10000.0)
        return float(to_db(mj.signal.amplitude_at(res.acceleration, res.sample_hz,
                                                  jnp.array([bpfi])))[0])
    base = mj.motor_from_config(cfg)
    wavy = mj.motor_from_config(mj.with_effect(cfg, "race_waviness", amplitude_m=0.5e-6,
                                                waves=8, race="inner", bearing="KT"))
    assert bpfi_level(wavy) > bpfi_level(base) + 20.0


def test_rotor_em_forces_are_an_action_reaction_pair(cfg, base):
    model, _ = base
    m = mj.motor_from_config(mj.with_effect(cfg, "rotor_em_forces", reaction_share=1.0,
                                             pull_stiffness_n_per_m=1e6, eccentricity_m=5e-5))
    coupling = m.couplings[-1]
    y = mj.static_equilibrium(m)
    state = m.split(y)
    g_r, g_h = coupling(m, 0.0123, state, 2 * np.pi * 10000 / 60, 1.0)
    housing_resultant = np.asarray(m.housing.participation[:, :2].T @ g_h)
    np.testing.assert_allclose(housing_resultant, -np.asarray(g_r[:2]), rtol=1e-9,
                               atol=1e-12 * float(jnp.max(jnp.abs(g_r))))


@pytest.mark.parametrize("name", NAMES)
def test_an_effects_stage_says_whether_it_changes_the_housing(cfg, base, name):
    """An effect first seen on the running motor leaves the housing's modal body bit for
    bit; one first seen on a hammer test (a structural effect) changes it. Each is
    switched on at the geometric mean of its null fields' log ranges (the top of a
    linear one)."""
    ranges = {f: PARAMETERS[f"{name}.{f}"] for f in EFFECTS[name].null_fields}
    on = {f: float(np.sqrt(p.lo * p.hi)) if p.transform == "log" else p.hi
          for f, p in ranges.items()}
    model = base[0]
    fe = fe_housing(cfg)
    changed = EFFECTS[name](**on).apply(model, EffectContext(cfg, fe, fe.positions))
    same = jax.tree_util.tree_all(jax.tree_util.tree_map(
        lambda a, b: np.array_equal(np.asarray(a), np.asarray(b)),
        changed.housing, model.housing))
    assert same == (EFFECTS[name].stage == "running"), (name, EFFECTS[name].stage)
    assert name in fitted_in(EFFECTS[name].stage)
    assert sum(name in s.effects for s in stages()) == 1
