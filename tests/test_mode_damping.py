"""Damping per mode from the test (motorjax.fit.mode_damping), the debiased coherence
that weights the FRF lines, and the fit's evidence for an effect at its null and for
a split the data do not determine."""

from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from motorjax import ConfigError, load_config
from motorjax.fit.features import debiased_coherence, frf_noise_cost, frf_standardised_residuals
from motorjax.fit.job import combination_text, determined_combinations, jvals
from motorjax.fit.mode_damping import (MAC_MIN, ModeDamping, MeasuredMode, housing_damping,
                                       measured_damping, pairing, pairing_table,
                                       with_measured_damping)
from motorjax.fit.model import FitModel
from motorjax.fit.settings import fit_settings_from_table
from motorjax.io.manifest import Record
from motorjax.rig import part_body

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def truth():
    return load_config(ROOT / "configs" / "atlas_truth.toml")


@pytest.fixture(scope="module")
def stator(truth):
    """The rig truth's stator as hammer-tested: scattered damping per mode, 5 g sensor."""
    return part_body(truth, "stator", "accelerometer")


def test_the_debiased_coherence_inverts_the_estimates_bias():
    """E[γ̂²] ≈ γ² + (1 − γ²)²/n (Bendat & Piersol, Sec. 9.3.3): the inverse returns γ²,
    and uncorrelated noise averaged n times reads γ̂² ≈ 1/n, which debiases to 0."""
    n = 10
    x = np.linspace(0.0, 1.0, 11)
    assert debiased_coherence(x + (1 - x) ** 2 / n, n) == pytest.approx(x, abs=1e-12)
    rng = np.random.default_rng(0)
    f = rng.standard_normal((20000, n)) + 1j * rng.standard_normal((20000, n))
    y = rng.standard_normal((20000, n)) + 1j * rng.standard_normal((20000, n))
    g = np.abs(np.sum(np.conj(f) * y, 1)) ** 2 / (np.sum(np.abs(f) ** 2, 1)
                                                    * np.sum(np.abs(y) ** 2, 1))
    assert np.mean(g) == pytest.approx(1 / n, rel=0.03)
    assert np.median(debiased_coherence(g, n)) == 0.0


def test_lines_without_coherent_signal_carry_no_weight_and_the_noise_cost_counts_the_rest():
    f = np.arange(0.0, 400.0)
    coh = np.where(f < 200, 0.05, 0.99)
    r = frf_standardised_residuals(np.full(f.size, 10.0), np.ones(f.size), coh, f, 10, 0.05)
    assert r.shape == (200,)                               # 200–399 Hz only
    g = debiased_coherence(0.99, 10)
    sr2 = (1 - g) / (20 * g)
    assert frf_noise_cost(coh, f, 10, 0.05) == pytest.approx(0.5 * 200 * sr2 / (0.05**2 + sr2))


def _stator_modes(stator, n=4, lo=800.0):
    f = np.asarray(stator.omega) / (2 * np.pi)
    z = np.asarray(stator.zeta)
    return [(i, f[i], z[i]) for i in np.flatnonzero(f > lo)[:n]]


def test_frequency_pairing_takes_the_nearest_visible_mode_within_the_tolerance(stator):
    """Measured modes 0.5 % off the body's pair with them; one 5 % off (beyond 3 %) and
    one where no mode is visible at the record stay unpaired; the paired modes take the
    measured ζ, every other mode keeps its own."""
    dofs = (("accelerometer", "y", "accelerometer", "y"),)
    (i0, f0, _), (i1, f1, _) = [m for m in _stator_modes(stator, 8)
                                if abs(float(stator.shapes[stator.node_index("accelerometer"),
                                                           1, m[0]])) > 1e-3][:2]
    modes = (MeasuredMode(f0 * 1.005, 0.031, dofs), MeasuredMode(f1 * 0.995, 0.012, dofs),
             MeasuredMode(f1 * 1.05, 0.02, dofs))
    index, paired, mac = pairing(stator, ModeDamping(modes))
    assert mac is None
    assert [bool(p) for p in paired] == [True, True, False]
    assert [int(i) for i in index[:2]] == [i0, i1]
    damped = with_measured_damping(stator, ModeDamping(modes))
    z = np.asarray(damped.zeta)
    assert z[i0] == 0.031 and z[i1] == 0.012
    others = np.setdiff1d(np.arange(stator.n_modes), [i0, i1])
    assert np.array_equal(z[others], np.asarray(stator.zeta)[others])
    rows = pairing_table(stator, ModeDamping(modes))
    assert rows[2]["model_mode"] is None and rows[0]["rule"] == "frequency"


def test_one_model_mode_pairs_with_one_measured_mode_the_nearer():
    from motorjax.flexbody.modal import ModalBody
    w = 2 * np.pi * np.array([5.0] * 6 + [1000.0, 2000.0])
    shapes = np.ones((1, 3, 8))
    body = ModalBody(jnp.asarray(w), jnp.full(8, 0.02), jnp.asarray(shapes), jnp.zeros((8, 3)),
                     ("p",), tuple(f"m{i}" for i in range(8)))
    dofs = (("p", "x", "p", "x"),)
    md = ModeDamping((MeasuredMode(1010.0, 0.03, dofs), MeasuredMode(1002.0, 0.04, dofs)))
    index, paired, _ = pairing(body, md)
    assert [int(i) for i in index] == [6, 6] and [bool(p) for p in paired] == [False, True]
    assert float(with_measured_damping(body, md).zeta[6]) == 0.04


def test_a_mode_whose_half_power_band_overlaps_a_visible_neighbours_stays_unpaired():
    """Modes 2400 and 2500 Hz at ζ 0.03 overlap (72 + 75 Hz > 100 Hz apart): an LSCF
    pole there (one merged pole, or a spurious one between them) is neither mode's, so
    both keep their own ζ. At ζ 0.01 (24 + 25 Hz < 100 Hz) the same pole pairs; and a
    neighbour invisible in the record (no shape there) does not count."""
    from motorjax.flexbody.modal import ModalBody
    w = 2 * np.pi * np.array([5.0] * 6 + [2400.0, 2500.0])
    dofs = (("p", "x", "p", "x"),)
    md = ModeDamping((MeasuredMode(2505.0, 0.004, dofs),))

    def body(zeta, shape_of_first=1.0):
        shapes = np.ones((1, 3, 8))
        shapes[0, :, 6] = shape_of_first
        return ModalBody(jnp.asarray(w), jnp.full(8, zeta), jnp.asarray(shapes),
                         jnp.zeros((8, 3)), ("p",), tuple(f"m{i}" for i in range(8)))

    overlapped = body(0.03)
    assert not bool(pairing(overlapped, md)[1][0])
    assert np.array_equal(np.asarray(with_measured_damping(overlapped, md).zeta),
                          np.full(8, 0.03))
    assert bool(pairing(body(0.01), md)[1][0])
    assert float(with_measured_damping(body(0.01), md).zeta[7]) == 0.004
    assert bool(pairing(body(0.03, shape_of_first=0.0), md)[1][0])


def test_the_fitted_damping_acts_on_the_visible_modes_no_measured_mode_pairs_with():
    """Modes at 1000 and 2000 Hz visible, one at 3000 Hz without shape at the record:
    a measured mode at 1005 Hz takes the first, so the fitted ζ acts on the second."""
    from motorjax.fit.mode_damping import unpaired_visible
    from motorjax.flexbody.modal import ModalBody
    w = 2 * np.pi * np.array([5.0] * 6 + [1000.0, 2000.0, 3000.0])
    shapes = np.ones((1, 3, 9))
    shapes[0, :, 8] = 0.0
    body = ModalBody(jnp.asarray(w), jnp.full(9, 0.02), jnp.asarray(shapes), jnp.zeros((9, 3)),
                     ("p",), tuple(f"m{i}" for i in range(9)))
    dofs = ("p", "x", "p", "x")
    md = ModeDamping((MeasuredMode(1005.0, 0.03, (dofs,)),))
    assert unpaired_visible(body, md, [dofs]) == [7]
    assert unpaired_visible(body, None, [dofs]) == [6, 7]


@pytest.mark.slow          # 16–23 s: the fast tier stays under 5 minutes
def test_mac_pairing_on_a_roving_hammer_set_recovers_each_modes_damping(stator):
    """Four records of one response (the accelerometer) and roving hammer points on the
    armatures: the structure's shapes are the modes' LSFD residues, each measured mode
    pairs by MAC ≥ 0.8 with the body mode it is, and takes ζ within 3 % of the truth's
    (noise-free FRFs, no window)."""
    f = np.arange(0.0, 3300.0, 0.5)
    pairs = []
    for k in (0, 2, 3, 5):
        h = np.asarray(stator.frf(2 * np.pi * jnp.asarray(f), "accelerometer", "y",
                                  f"armature {k}", "x"))
        resp, ref = ("accelerometer", "y"), (f"armature {k}", "x")
        pairs.append((Record(f"frf/{k}", "frf", "stator", resp, ref, None, "fit", f, h),
                      Record(f"coherence/{k}", "coherence", "stator", resp, ref, None, "fit", f,
                             np.ones(f.size))))
    md = measured_damping(pairs, None)["stator"]
    assert md.rule == "MAC" and len(md.shape_dofs) == 4 and md.modes
    index, paired, mac = pairing(stator, md)
    truth_z = np.asarray(stator.zeta)
    for k, m in enumerate(md.modes):
        assert bool(paired[k]) and float(mac[k]) >= MAC_MIN
        i = int(index[k])
        assert m.frequency_hz == pytest.approx(float(stator.omega[i]) / (2 * np.pi), rel=1e-3)
        assert m.damping_ratio == pytest.approx(truth_z[i], rel=0.03)
    assert ModeDamping.from_json(md.to_json()) == md


@pytest.mark.slow          # 16–23 s: the fast tier stays under 5 minutes
def test_the_housing_takes_the_assembly_modes_damping_by_mac_across_the_seats_shift():
    """The motor housing's modes are the assembly's with the bearing seats: at their 16
    shared nodes each assembly mode has one housing counterpart (MAC ≥ 0.9), however far
    the seats move it (the first axial mode: ~2295 → ~3009 Hz, +31 %)."""
    cfg = load_config(ROOT / "configs" / "atlas_fit.toml")
    fm = FitModel.from_config(cfg)
    v = jvals(fm.initial_values())
    asm = fm.part_body("assembly", v, "accelerometer")
    f = np.asarray(asm.omega) / (2 * np.pi)
    dofs = (("accelerometer", "y", "KT hammer", "z"),)
    modes = tuple(MeasuredMode(float(f[i]), 0.01 * (k + 2), dofs)
                  for k, i in enumerate((6, 8)))
    md = ModeDamping(modes)
    housing = fm.part_body("housing", v, "accelerometer", n_modes=cfg.flexbody.n_modes)
    carried = housing_damping(asm, housing, md)
    rows = pairing_table(housing, carried)
    assert all(r["mac"] >= 0.9 for r in rows)
    assert rows[0]["model_hz"] / f[6] == pytest.approx(1.04, abs=0.02)
    assert rows[1]["model_hz"] / f[8] == pytest.approx(1.31, abs=0.03)
    z = np.asarray(with_measured_damping(housing, carried).zeta)
    assert sorted(z[[int(i) for i in pairing(housing, carried)[0]]]) == [0.02, 0.03]


def test_a_structure_without_measured_modes_pairs_nothing_and_keeps_its_damping(stator):
    """No measured mode (a drawn truth of bench/fit_recovery.py whose assembly modes did
    not carry over to the housing): an empty pairing table, the body's ζ unchanged."""
    md = ModeDamping((), shape_dofs=(("accelerometer", "y"),), rtol=None)
    assert pairing_table(stator, md) == []
    assert with_measured_damping(stator, md) is stator


def test_frf_gradients_are_finite_with_damping_per_mode(truth, stator):
    """The pairing is a choice (stop_gradient), so the FRF stays differentiable in the
    moduli and the fitted ζ of the unpaired modes."""
    cfg = load_config(ROOT / "configs" / "atlas_fit.toml")
    dofs = ("accelerometer", "y", "accelerometer", "y")
    modes = tuple(MeasuredMode(f, z, (dofs,)) for _, f, z in _stator_modes(stator, 2))
    fm = FitModel.from_config(cfg).with_damping({"stator": ModeDamping(modes)})
    rec = Record("frf/s", "frf", "stator", ("accelerometer", "y"), ("accelerometer", "y"), None,
                 "fit", np.arange(100.0, 3200.0, 10.0), np.ones(310))
    base = jvals(fm.initial_values())

    def level(u):
        v = dict(base, armature_modulus_pa=u[0], damping_ratio=u[1])
        return jnp.sum(jnp.log(jnp.abs(fm.hammer_frf(rec, v))))

    g = jax.grad(level)(jnp.asarray([8.35e9, 0.02]))
    assert np.all(np.isfinite(np.asarray(g))) and float(g[0]) != 0.0 and float(g[1]) != 0.0


def test_the_damping_setting_is_validated():
    assert fit_settings_from_table({}, "f.toml").damping == "per_mode"
    assert fit_settings_from_table({"damping": "single"}, "f.toml").damping == "single"
    with pytest.raises(ConfigError, match=r"f.toml: key 'fit.damping': expected one of"):
        fit_settings_from_table({"damping": "modal"}, "f.toml")


def test_a_split_the_data_do_not_determine_is_reported_by_its_combinations():
    """Two log-parameters whose sum is known to 1 % but whose difference to 50 %: the
    determined combination is ln a + ln b, the undetermined ln a − ln b."""
    s_sum, s_diff = 0.01, 0.5
    cov = 0.5 * np.array([[s_sum**2 + s_diff**2, s_sum**2 - s_diff**2],
                          [s_sum**2 - s_diff**2, s_sum**2 + s_diff**2]])
    std = np.sqrt(np.diag(cov))
    rho = cov[0, 1] / (std[0] * std[1])
    values = {"a": 2.0, "b": 3.0}
    out = determined_combinations(["a", "b"], values, {"a": std[0] * 2.0, "b": std[1] * 3.0},
                                  [[1.0, rho], [rho, 1.0]])
    assert len(out) == 1
    assert out[0]["determined"]["std"] == pytest.approx(s_sum, rel=1e-9)
    assert out[0]["undetermined"]["std"] == pytest.approx(s_diff, rel=1e-9)
    assert combination_text(out[0]["determined"]) == "ln a + 1 ln b"
    assert combination_text(out[0]["undetermined"]) == "ln a − 1 ln b"
    assert determined_combinations(["a", "b"], values, {"a": 0.1, "b": 0.1},
                                   [[1.0, 0.5], [0.5, 1.0]]) == []
