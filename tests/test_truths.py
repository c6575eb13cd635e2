"""Truth mechanisms (motorjax.truths): race faults made otherwise than the candidates."""

import jax.numpy as jnp
import numpy as np
import pytest

import motorjax as mj
import motorjax.signal
from motorjax.errors import InputError
from motorjax.signal import to_db
from motorjax.truths.races import (BallSizeVariation, InnerRaceSpall, OuterRaceSpall,
                                   WavinessSpectrum, ball_drop, contact_quadrature,
                                   drawn_waviness)
from motorjax.truths.rotor import WEAK_MAGNET_ORDERS, with_weak_magnet

R_B = 3e-3                       # the 6202's ball radius in the Atlas config [m]
THETA = jnp.linspace(-np.pi, np.pi, 20001)


@pytest.fixture(scope="module")
def cfg():
    return mj.load_config(mj.default_config_path())


@pytest.fixture(scope="module")
def motor(cfg):
    return mj.motor_from_config(cfg)


def kt(model):
    return model.bearings[model.bearing_names.index("KT")]


def kta(model):
    return model.bearings[model.bearing_names.index("KTA")]


def test_a_ball_bridges_a_short_spall_and_reaches_the_floor_of_a_long_one():
    """h = min(d, r_b − √(r_b² − e²)): a 0.1 mm spall 10 µm deep holds a 3 mm ball
    0.4167 µm down (a²/2r_b to 1e-4), a 1 mm one 1 µm deep lets it reach the floor;
    nothing outside, and the drop tends to 0 at the edges."""
    drop = lambda x, d, a: float(ball_drop(jnp.asarray(x), d, a, R_B))  # noqa: E731
    assert drop(0.0, 10e-6, 0.05e-3) == pytest.approx(R_B - np.sqrt(R_B**2 - 0.05e-3**2),
                                                       rel=1e-12)
    assert drop(0.0, 10e-6, 0.05e-3) == pytest.approx(0.05e-3**2 / (2 * R_B), rel=1e-4)
    assert drop(0.0, 1e-6, 0.5e-3) == 1e-6
    assert drop(0.6e-3, 1e-6, 0.5e-3) == 0.0
    assert drop(0.5e-3 - 1e-7, 1e-6, 0.5e-3) == pytest.approx(1e-14 / (2 * R_B), rel=1e-3)


def test_the_contact_quadrature_weighs_by_the_hertz_pressure():
    """Σ w = 1 and Σ w ξ² = 1/4, the second moment of the semi-ellipse √(1 − ξ²)."""
    xi, w = contact_quadrature()
    assert w.sum() == pytest.approx(1.0, rel=1e-14)
    assert np.sum(w * xi**2) == pytest.approx(0.25, rel=1e-12)
    assert np.all(np.abs(xi) < 1)


def test_the_spall_relieves_the_balls_where_the_candidates_bump_presses_them(cfg, motor):
    """A 1 mm, 1 µm spall at the bottom of the KT outer race: −1 µm under its centre
    (longer than the 0.2 mm contact), 0 on the KTA bearing; the candidate bump of the
    same depth there adds +1 µm, and its shape's inner product with the spall's is
    negative, so no depth ≥ 0 of it reproduces any of the spall's profile."""
    spalled = OuterRaceSpall(depth_m=1e-6, length_m=1e-3).apply(motor)
    profile = np.asarray(kt(spalled).races(THETA, 0.0, 0.0))
    assert profile[np.argmin(np.abs(THETA + np.pi / 2))] == pytest.approx(-1e-6, rel=1e-12)
    assert np.all(profile <= 0) and np.all(np.asarray(kta(spalled).races(THETA, 0.0, 0.0)) == 0)
    bumped = mj.motor_from_config(mj.with_effect(cfg, "outer_race_defect", depth_m=1e-6))
    bump = np.asarray(kt(bumped).races(THETA, 0.0, 0.0))
    assert bump.max() == pytest.approx(1e-6, rel=1e-6)
    assert float(profile @ bump) < 0


def test_the_spall_spans_its_length_less_the_balls_rounded_path(motor):
    """Below half depth over L − 2 e½ (e½ = √(r_b d), where the path reaches d/2, on a
    flat race), to the contact's smoothing: 1 mm less 2 × 55 µm for d = 1 µm."""
    profile = np.asarray(kt(OuterRaceSpall(depth_m=1e-6, length_m=1e-3).apply(motor))
                         .races(THETA, 0.0, 0.0))
    r_o = float(kt(motor).circles().outer_radius)
    width = np.sum(profile < -0.5e-6) * float(THETA[1] - THETA[0]) * r_o
    assert width == pytest.approx(1e-3 - 2 * np.sqrt(R_B * 1e-6), rel=0.02)


def test_the_inner_race_spall_turns_with_the_shaft(motor):
    """At shaft angle ψ = 1 rad the inner-race spall at 0.3 rad on the ring is centred
    on the balls at 1.3 rad (to the 3e-4 rad grid)."""
    b = kt(InnerRaceSpall(depth_m=1e-6, length_m=1e-3, angle_rad=0.3).apply(motor))
    profile = np.asarray(b.races(THETA, 1.0, 0.0))
    assert float(np.mean(THETA[profile < -0.5e-6])) == pytest.approx(1.3, abs=4e-4)


def test_the_config_races_stay_under_the_mechanism(cfg):
    """A config's waviness and the truth's spall add: the profile is their sum."""
    waved = mj.motor_from_config(mj.with_effect(cfg, "race_waviness", amplitude_m=3e-7))
    both = OuterRaceSpall(depth_m=1e-6, length_m=1e-3).apply(waved)
    alone = OuterRaceSpall(depth_m=1e-6, length_m=1e-3).apply(mj.motor_from_config(cfg))
    np.testing.assert_allclose(kt(both).races(THETA, 0.2, 0.1),
                               kt(waved).races(THETA, 0.2, 0.1)
                               + kt(alone).races(THETA, 0.2, 0.1), rtol=0, atol=1e-21)


def test_the_drawn_waviness_has_the_candidates_mean_square_over_many_orders(motor):
    """Orders 2 … 24 with a_n ∝ 1/n and Σ a_n² = a²: the profile's rms over the ring is
    a/√2, the candidate's single order's; the same draw from the same seed."""
    w = drawn_waviness(np.random.default_rng(5), 3e-7)
    assert w.waves == tuple(range(2, 25))
    a = np.asarray(w.amplitudes_m)
    np.testing.assert_allclose(a * np.arange(2, 25), a[0] * 2, rtol=1e-12)
    profile = np.asarray(kt(w.apply(motor)).races(THETA[:-1], 0.0, 0.0))
    assert np.sqrt(np.mean(profile**2)) == pytest.approx(3e-7 / np.sqrt(2), rel=1e-9)
    assert drawn_waviness(np.random.default_rng(5), 3e-7) == w


def test_an_oversized_ball_presses_harder_wherever_the_cage_takes_it(motor):
    """Ball 3 of the KT bearing 1 µm oversized: +1 µm on that ball at any cage and shaft
    angle, nothing on the others or on the KTA bearing."""
    m = BallSizeVariation(oversize_m=1e-6, ball=3).apply(motor)
    for cage, shaft in ((0.0, 0.0), (1.1, 2.9)):
        theta = kt(m).ball_angles(cage)
        np.testing.assert_array_equal(np.asarray(kt(m).races(theta, shaft, cage)),
                                      1e-6 * (np.arange(8) == 3))
        assert not np.any(np.asarray(kta(m).races(theta, shaft, cage)))


def test_a_weak_magnet_adds_rotor_bound_radial_waves_at_its_orders(cfg):
    """A magnet weakened by 20 %: radial forward waves of k lobes at 1X, 3X, 5X and 7X,
    each its share × 0.2 × the 8X order's amplitude; the other orders untouched."""
    weak = with_weak_magnet(cfg, 0.2)
    added = {o.name: o for o in weak.excitation.orders[len(cfg.excitation.orders):]}
    a8 = next(o.amplitude_n for o in cfg.excitation.orders if o.name == "radial_8x")
    assert weak.excitation.orders[:len(cfg.excitation.orders)] == cfg.excitation.orders
    for k, share in WEAK_MAGNET_ORDERS.items():
        o = added[f"weak_magnet_{k}x"]
        assert (o.direction, o.shaft_order, o.phases, o.wave_order) == ("radial", k, "wave", k)
        assert o.amplitude_n == pytest.approx(share * 0.2 * a8, rel=1e-12)
    mj.motor_from_config(weak)                          # the motor builds with them


def test_bad_mechanism_fields_are_named(motor):
    with pytest.raises(InputError, match="OuterRaceSpall.depth_m"):
        OuterRaceSpall(depth_m=-1e-6, length_m=1e-3)
    with pytest.raises(InputError, match="bearing 'KX'"):
        OuterRaceSpall(depth_m=1e-6, length_m=1e-3, bearing="KX").apply(motor)
    with pytest.raises(InputError, match="one entry per order"):
        WavinessSpectrum((1e-7,), (8, 16), (0.0,))
    with pytest.raises(InputError, match="BallSizeVariation.ball = 8"):
        BallSizeVariation(oversize_m=1e-6, ball=8).apply(motor)
    with pytest.raises(InputError, match=r"BallSizeVariation.oversize_m = nan: expected a "
                                         r"finite length \[m\]"):
        BallSizeVariation(oversize_m=float("nan"))
    with pytest.raises(InputError, match="weakness 1.5"):
        with_weak_magnet(mj.load_config(mj.default_config_path()), 1.5)


@pytest.mark.slow
def test_the_spall_makes_ball_pass_lines_at_bpfo(motor):
    """The running twin with a 2 µm, 1 mm spall on the KT outer race: a line at BPFO =
    N f_r r_i/(r_i + r_o) (Eq. 2.10) within 0.5 % (2.6 Hz, the ±2.5 Hz line window),
    above the round bearing's level there."""
    short = dict(settle_s=0.15, record_s=0.5)                 # 2 Hz lines
    b = kt(motor)
    bpfo = b.n_balls * 10000.0 / 60.0 * float(b.cage_ratio())
    levels = []
    for model in (motor, OuterRaceSpall(depth_m=2e-6, length_m=1e-3).apply(motor)):
        res = mj.steady_state(model, 10000.0, **short)
        levels.append(float(to_db(mj.signal.amplitude_at(res.acceleration, res.sample_hz,
                                                         jnp.array([bpfo])))[0]))
    f, a = np.asarray(res.freq_hz), np.asarray(res.amplitude_db)
    f_peak, _ = mj.signal.peak_frequency(f, a, 0.97 * bpfo, 1.03 * bpfo)
    assert f_peak == pytest.approx(bpfo, rel=0.005)
    assert levels[1] > levels[0]
