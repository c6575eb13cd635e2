"""Bearing: Hertz stiffness, contact circles, frequencies, smooth contact law, bushing."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax.test_util import check_grads

from motorjax.bearing import (bearing_frequencies, ball_contact_force, contact_circles,
                              contact_stiffness, linearise_bearing, smooth_positive)
from motorjax.bearing.contact import hertz_bearing_from_config
from motorjax import load_config

N_PER_MM15 = 1e3**1.5


def test_hertz_stiffness_matches_thesis_table_4_1(reference):
    ref = reference["hertz"]
    k_i = contact_stiffness(3e-3, 9.648e-3, 3.25e-3, 210e9, 0.3, inner=True) / N_PER_MM15
    k_o = contact_stiffness(3e-3, 15.648e-3, 3.25e-3, 210e9, 0.3, inner=False) / N_PER_MM15
    assert float(k_i) == pytest.approx(ref["k_inner_n_per_mm15"], rel=ref["tolerance_rel"])
    assert float(k_o) == pytest.approx(ref["k_outer_n_per_mm15"], rel=ref["tolerance_rel"])


def test_bpfo_matches_thesis_section_5_4(reference):
    ref = reference["bpfo"]
    fr = bearing_frequencies(ref["rpm"] / 60, 8, 6e-3, 25.296e-3, ref["contact_angle_rad"])
    assert float(fr.bpfo_hz) == pytest.approx(ref["bpfo_hz"], rel=ref["tolerance_rel"])


@pytest.mark.parametrize("rpm,alpha", [(10000.0, 0.2), (6537.0, 0.3), (1234.5, 0.0)])
def test_bpfo_plus_bpfi_is_n_times_shaft_exactly(rpm, alpha):
    f = rpm / 60
    fr = bearing_frequencies(f, 8, 6e-3, 25.296e-3, alpha)
    assert float(fr.bpfo_hz + fr.bpfi_hz) == 8 * f


def test_contact_circles_reduce_to_nominal_radii_without_angle_or_clearance():
    cc = contact_circles(9.648e-3, 3.25e-3, 15.648e-3, 3.25e-3, 3e-3, 0.0, 0.0)
    assert float(cc.inner_radius) == pytest.approx(9.648e-3, rel=1e-14)
    assert float(cc.outer_radius) == pytest.approx(15.648e-3, rel=1e-14)


def test_contact_circle_points_lie_on_the_grooves():
    """The Fig. 4.2 intersection points are on the groove circles, on the rotated line."""
    alpha, r_b, r_g = 0.3, 3e-3, 3.25e-3
    cc = contact_circles(9.648e-3, r_g, 15.648e-3, r_g, r_b, alpha, 0.0)
    r_p = 9.648e-3 + r_b
    for r, centre in ((cc.inner_radius, 9.648e-3 + r_g), (cc.outer_radius, 15.648e-3 - r_g)):
        s = abs(float(r) - r_p) / np.cos(alpha)          # distance along the contact line
        z = s * np.sin(alpha)
        assert np.hypot(float(r) - centre, z) == pytest.approx(r_g, rel=1e-12)


def test_clearance_enlarges_only_the_outer_circle():
    a = contact_circles(9.648e-3, 3.25e-3, 15.648e-3, 3.25e-3, 3e-3, 0.3, 0.0)
    b = contact_circles(9.648e-3, 3.25e-3, 15.648e-3, 3.25e-3, 3e-3, 0.3, 18e-6)
    assert float(b.outer_radius - a.outer_radius) == pytest.approx(18e-6, rel=1e-9)
    assert float(b.inner_radius) == float(a.inner_radius)


def test_smooth_positive_part_is_close_to_max_and_width_within_one_percent(config_path):
    cfg = load_config(config_path).bearing("KT")
    assert cfg.smoothing_width_m <= 0.01 * cfg.clearance_m
    w = cfg.smoothing_width_m
    x = jnp.linspace(-50 * w, 50 * w, 201)
    err = jnp.abs(smooth_positive(x, w) - jnp.maximum(x, 0.0))
    assert float(err.max()) <= w * np.log(2) * (1 + 1e-12)


def test_hertz_law_far_inside_the_contact():
    k, d = 6.4e9, 1e-6
    assert float(ball_contact_force(d, 0.0, k, 0.0, 1e-10)) == pytest.approx(k * d**1.5, rel=1e-6)


@pytest.mark.parametrize("deflection", [0.0, -1e-8, 1e-8, -3e-6, 2e-6])
def test_contact_force_gradients_at_onset_and_zero_deflection(deflection):
    """check_grads with a step (1e-11 m) far below the 10 nm smoothing width."""
    f = lambda d, r: ball_contact_force(d, r, 6.4e9, 1e-5, 1e-8)  # noqa: E731
    # rtol 1e-4: (eps/w)² = 1e-6 truncation of the central difference, plus its round-off
    check_grads(f, (jnp.asarray(deflection), jnp.asarray(1e-3)), order=1, modes=["fwd", "rev"],
                eps=1e-11, atol=1e-6, rtol=1e-4)
    g = jax.grad(f)(jnp.asarray(deflection), 1e-3)
    assert np.isfinite(float(g))


def test_gradient_far_outside_contact_is_finite():
    g = jax.grad(lambda d: ball_contact_force(d, 1e-2, 6.4e9, 1e-5, 1e-8))(jnp.asarray(-5e-5))
    assert np.isfinite(float(g))


def _bearing(config_path, **changes):
    cfg = load_config(config_path)
    return hertz_bearing_from_config(cfg.replace("bearings", **changes).bearing("KT"))


def test_bearing_force_gradient_at_zero_clearance_matches_finite_differences(config_path):
    b0 = _bearing(config_path, clearance_m=0.0, axial_preload_n=0.0)
    delta = jnp.array([0.0, -3e-7])

    def fy(c):
        b = eqx.tree_at(lambda t: t.clearance, b0, c)
        return b.force(delta, jnp.zeros(2), 0.1)[1]

    g = float(jax.grad(fy)(jnp.asarray(0.0)))
    h = 1e-10
    fd = (float(fy(jnp.asarray(h))) - float(fy(jnp.asarray(-h)))) / (2 * h)
    # 1e-4: h = 0.1 nm is 1 % of the 10 nm smoothing width, (h/w)² = 1e-4 truncation
    assert np.isfinite(g) and g == pytest.approx(fd, rel=1e-4)


def test_previous_model_switch_ignores_angle_and_clearance(config_path):
    b = _bearing(config_path, geometry="nominal")
    alpha, gap = b.effective_angle_and_clearance()
    assert float(alpha) == 0.0 and float(gap) == 0.0
    assert float(b.cage_ratio()) == pytest.approx(9.648 / (9.648 + 15.648), rel=1e-12)


def test_preload_presses_each_ball_by_the_hertz_deflection(config_path):
    b = _bearing(config_path)
    alpha, gap = b.effective_angle_and_clearance()
    q = 30.0 / (8 * np.sin(0.3))                 # axial preload shared by 8 balls
    assert float(-gap) == pytest.approx((q / float(b.stiffness)) ** (2 / 3), rel=1e-12)


def test_bushing_is_the_tangent_of_the_hertz_bearing(config_path):
    b = _bearing(config_path)
    d0 = jnp.array([0.0, -4e-7])
    bush = linearise_bearing(b, d0)
    # the cage-averaged Hertz force and the bushing agree to first order
    angles = 2 * jnp.pi / 8 * jnp.arange(16) / 16
    dd = jnp.array([2e-10, -1e-10])
    mean_force = lambda d: jnp.mean(jax.vmap(lambda a: b.force(d, jnp.zeros(2), a))(angles), 0)  # noqa: E731
    expected = mean_force(d0 + dd) - mean_force(d0)
    got = bush.force(d0 + dd, jnp.zeros(2), 0.0) - bush.force(d0, jnp.zeros(2), 0.0)
    # 1e-3: the step is 5e-4 of the static deflection; Hertz's second-order term is that big
    np.testing.assert_allclose(np.asarray(got), np.asarray(expected), rtol=1e-3, atol=1e-12)
