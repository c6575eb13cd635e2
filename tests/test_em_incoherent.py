"""The EM lines' expected power over unknown phases (motorjax.fit.em_incoherent)."""

from pathlib import Path

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from motorjax.effects import with_effect
from motorjax.fit.em_incoherent import (EMLines, draw_statistics_db, level_spread_db,
                                        model_key, order_frequencies_hz,
                                        simulate_spectrum)
from motorjax.fit.features import line_power
from motorjax.fit.job import RUNNING_RPM, RunningTarget, spectrum_record
from motorjax.fit.model import FitModel
from motorjax.io import FIT, read_set
from motorjax.load import load_config

ROOT = Path(__file__).resolve().parents[1]

SPECKLE_DB = 10 / np.log(10) * np.pi / np.sqrt(6)     # 5.57 dB (Goodman 2015, Sec. 3.10)
SPECKLE_BIAS_DB = -10 / np.log(10) * np.euler_gamma   # -2.51 dB: E[10 log10 P] - 10 log10 E[P]


def test_many_equal_phasors_spread_as_a_speckle_intensity():
    """2000 draws: the std of a std estimate is σ/√(2·2000) ≈ 0.09 dB, of the mean
    σ/√2000 = 0.12 dB; 4 of each."""
    sigma, bias = level_spread_db(0.0, [np.ones(200)])
    assert sigma == pytest.approx(SPECKLE_DB, abs=0.36)
    assert bias == pytest.approx(SPECKLE_BIAS_DB, abs=0.5)


def test_a_dominant_path_or_a_fixed_power_leaves_little_spread():
    one = np.r_[1.0, np.full(11, 1e-4)]
    assert max(map(abs, level_spread_db(0.0, [one]))) < 0.2
    assert max(map(abs, level_spread_db(100.0, [np.ones(12) / 12]))) < 0.1


def test_feature_power_sums_its_orders_incoherent_powers():
    lines = EMLines({"a": np.array([1.0, 2.0]), "b": np.array([4.0])},
                    {"band": ("a", "b"), "order 6X": ("a",)}, {}, {},
                    {"a": 600.0, "b": 800.0}, {"a": 0.0, "b": 0.0})
    assert lines.power("band", {"a": 2.0, "b": 0.5}) == pytest.approx(4 * 3 + 0.25 * 4)
    assert lines.power("order 6X", {"a": 2.0, "b": 0.5}) == pytest.approx(12.0)
    assert lines.power("order 7X", {"a": 2.0, "b": 0.5}) == 0


@pytest.mark.slow
def test_lines_superpose_over_armatures(atlas_fit_model, atlas_running_target):
    """|H1 + H2|² + |H1 − H2|² = 2(|H1|² + |H2|²) for each EM order: two armatures
    simulated alone and in and out of phase, at 10000 RPM (the linearity the
    incoherent sum rests on; measured: 0.1 %)."""
    fm, target = atlas_fit_model, atlas_running_target
    motor = fm.motor_at({"unbalance_kg_m": 1e-7})
    ex = motor.excitation
    n_orders, n_arm = ex.phases.shape
    motor = eqx.tree_at(lambda m: m.excitation.amplitudes, motor, jnp.ones(n_orders))
    freq = order_frequencies_hz(ex, target.rpm)

    def powers(factors, phases):
        m = eqx.tree_at(lambda x: x.excitation.armature_factors, motor, factors,
                        is_leaf=lambda x: x is None)
        m = eqx.tree_at(lambda x: x.excitation.phases, m, phases)
        f, a = simulate_spectrum(m, target)
        return np.array([float(line_power(f, a, freq[n])) for n in ex.names])

    zero = jnp.zeros((n_orders, n_arm))
    pair = zero.at[:, 0].set(1.0).at[:, 5].set(1.0)
    singles = powers(zero.at[:, 0].set(1.0), zero) + powers(zero.at[:, 5].set(1.0), zero)
    both = powers(pair, zero) + powers(pair, zero.at[:, 5].set(np.pi))
    np.testing.assert_allclose(both, 2 * singles, rtol=0.01)


@pytest.fixture(scope="module")
def atlas_fit_model():
    return FitModel.from_config(load_config(ROOT / "configs/atlas_fit.toml"))


@pytest.fixture(scope="module")
def atlas_running_target(atlas_fit_model):
    rec = spectrum_record(read_set(ROOT / "data" / "atlas_rig"), RUNNING_RPM, FIT)
    return RunningTarget.from_record(rec, features=atlas_fit_model.features)


def test_a_line_window_takes_the_phase_free_power_and_keeps_the_rest():
    """ΔP of a feature: each EM line's simulated power replaced by its unforced power
    plus A² S; a band keeps its other bins."""
    f = np.arange(0.0, 1000.0)
    amp = np.zeros_like(f)
    amp[600], amp[700] = 3.0, 1.0                   # an EM line and another line
    lines = EMLines({"a": np.array([1.0, 2.0])}, {"band": ("a",), "order 6X": ("a",)}, {},
                    {}, {"a": 600.0}, {"a": 0.5})
    band = float(np.sum(amp ** 2)) + lines.line_change("band", f, amp, {"a": 2.0})
    assert band == pytest.approx(0.5 + 4.0 * 3.0 + 1.0)
    assert float(lines.line_change("order 6X", f, amp, {"a": 2.0})) == pytest.approx(
        0.5 + 12.0 - 9.0)


def test_the_other_lines_shift_from_the_own_draw_to_the_draws_mean(atlas_running_target):
    """A 9X line 40 dB over the floor whose draws scale it by c_i: d = mean 20 log10 c_i
    (to the floor's share, < 0.01 dB), σ their std with the mean's error, √(1 + 1/n);
    a line no draw moves (1X) gets d = σ = 0."""
    t = atlas_running_target
    f = np.arange(t.n_freq) * t.step_hz
    own = np.zeros(t.n_freq)
    own[np.argmin(np.abs(f - 9 * t.rpm / 60))] = 100 * np.sqrt(t.floor_power)
    own[np.argmin(np.abs(f - t.rpm / 60))] = 1e3 * np.sqrt(t.floor_power)
    nine = np.argmin(np.abs(f - 9 * t.rpm / 60))
    c = np.array([0.5, 1.0, 2.0, 4.0, 0.25, 3.0, 1.5, 0.8])
    draws = np.tile(own, (c.size, 1))
    draws[:, nine] *= c
    sigma, shift = draw_statistics_db(f, own, draws, t)
    level = 20 * np.log10(c)
    assert shift["order 9X"] == pytest.approx(level.mean(), abs=0.01)
    assert sigma["order 9X"] == pytest.approx(level.std(ddof=1) * np.sqrt(1 + 1 / c.size),
                                              abs=0.01)
    assert shift["order 1X"] == 0.0 and sigma["order 1X"] == 0.0


def test_a_candidate_at_its_null_keeps_the_model_class_s_em_lines(atlas_fit_model):
    """A diagnosis' candidate switched on at its null leaves the motor as it is, bit for
    bit, so its model keeps the class's EM-lines key (and the lines are not simulated
    again); off its null, or given in the values, it has a key of its own."""
    fm = atlas_fit_model
    values = {"armature_modulus_pa": 6.4e9}
    null = FitModel.from_config(with_effect(fm.cfg, "inner_race_defect"))
    deep = FitModel.from_config(with_effect(fm.cfg, "inner_race_defect", depth_m=1e-6))
    leaves = jax.tree_util.tree_leaves(eqx.filter(fm.motor_at(values), eqx.is_array))
    null_leaves = jax.tree_util.tree_leaves(eqx.filter(null.motor_at(values), eqx.is_array))
    assert len(leaves) == len(null_leaves)
    assert all(np.array_equal(a, b) for a, b in zip(leaves, null_leaves))
    assert model_key(null, values) == model_key(fm, values)
    assert model_key(deep, values) != model_key(fm, values)
    assert model_key(null, {**values, "inner_race_defect.depth_m": 1e-6}) != \
        model_key(fm, values)
    assert model_key(fm, {"armature_modulus_pa": 6.5e9}) != model_key(fm, values)
