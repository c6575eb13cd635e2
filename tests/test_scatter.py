"""The virtual rig's manufacturing scatter: per-mode damping and per-armature EM forces.

Both are off (σ = 0) in the model classes, where they must leave the model exactly as it
was, and on in a truth config, where they must have the declared statistics.
"""

import dataclasses

import jax.numpy as jnp
import numpy as np
import pytest

import motorjax as mj
from motorjax.excitation import em_forcing_from_config
from motorjax.flexbody.housing import modal_damping

ANGLES = 2 * np.pi * (np.arange(12) + 0.5) / 12


@pytest.fixture(scope="module")
def cfg():
    return mj.load_config(mj.default_config_path())


def test_no_scatter_is_the_uniform_model_exactly(cfg):
    assert cfg.flexbody.damping_scatter == 0.0 and cfg.excitation.amplitude_scatter == 0.0
    zeta = np.asarray(modal_damping(cfg.flexbody, 150))
    assert np.all(zeta == cfg.flexbody.damping_ratio)
    assert em_forcing_from_config(cfg.excitation, ANGLES).armature_factors is None


def test_modal_damping_scatter_is_log_normal_with_the_declared_sigma(cfg):
    """ln(ζ_i/ζ) ~ N(0, σ²): over 150 modes the sample std is σ within 5 standard errors
    (σ/√(2n) = 0.012 for σ = 0.2), the median within 5 σ/√n."""
    fb = dataclasses.replace(cfg.flexbody, damping_scatter=0.2, damping_seed=3)
    zeta = np.asarray(modal_damping(fb, 150))
    z = np.log(zeta / fb.damping_ratio)
    assert abs(np.std(z) - 0.2) < 5 * 0.2 / np.sqrt(2 * 150)
    assert abs(np.median(z)) < 5 * 0.2 / np.sqrt(150)
    np.testing.assert_array_equal(zeta, np.asarray(modal_damping(fb, 150)))   # seeded
    assert not np.array_equal(zeta[:20], np.asarray(modal_damping(fb, 20, "stator")))


def test_em_armature_scatter_scales_each_armature_and_order(cfg):
    """F_k = A_n s_{n,k} cos(…): the magnitudes are the uniform ones times the factors,
    and the factors have mean 1 and the declared spread (60 draws: within 5 standard
    errors)."""
    exc = dataclasses.replace(cfg.excitation, amplitude_scatter=0.03)
    base = em_forcing_from_config(cfg.excitation, ANGLES)
    em = em_forcing_from_config(exc, ANGLES)
    s = np.asarray(em.armature_factors)
    assert s.shape == (5, 12)
    assert abs(s.mean() - 1) < 5 * 0.03 / np.sqrt(60)
    assert abs(s.std() - 0.03) < 5 * 0.03 / np.sqrt(120)
    np.testing.assert_array_equal(np.asarray(em.phases), np.asarray(base.phases))
    t, omega = 0.0123, 1047.2
    np.testing.assert_allclose(np.asarray(em.magnitudes(t, omega)),
                               np.asarray(base.magnitudes(t, omega)) * s, rtol=1e-14)
    assert not np.allclose(np.asarray(jnp.sum(em.forces(t, omega), 0)),
                           np.asarray(jnp.sum(base.forces(t, omega), 0)))


def test_density_scale_lowers_a_parts_modes_by_its_square_root(cfg):
    """ρ → 1.02 ρ on every material of the stator: every mode × 1/√1.02 exactly (K is
    unchanged, M scales), the covers untouched."""
    from motorjax.flexbody.housing import load_part

    heavy = dataclasses.replace(cfg, flexbody=dataclasses.replace(cfg.flexbody,
                                                                  stator_density_scale=1.02))
    for part, factor in (("stator", 1 / np.sqrt(1.02)), ("KT", 1.0)):
        _, body, e, rho = load_part(cfg, part)
        _, _, e2, rho2 = load_part(heavy, part)
        f0 = np.asarray(body.natural_frequencies_hz(e, rho, 8))
        f1 = np.asarray(body.natural_frequencies_hz(e2, rho2, 8))
        np.testing.assert_allclose(f1, f0 * factor, rtol=1e-9)
