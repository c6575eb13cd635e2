"""Hertz point-contact stiffness of a ball on a raceway (thesis Eqs. 2.13–2.20).

For a ball of radius r_b on a raceway of radius R (circumferential) and groove
curvature radius r_g (transverse), the principal curvatures are
ρ11 = ρ12 = 1/r_b (ball) and ρ21 = ±1/R (+ inner race, convex; − outer race, concave),
ρ22 = −1/r_g (groove, concave). Then (Eqs. 2.13–2.14)

    Σρ = ρ11 + ρ12 + ρ21 + ρ22,     F(ρ) = [(ρ11 − ρ12) + (ρ21 − ρ22)] / Σρ,

δ* follows from F(ρ) by linear interpolation in the table of Fig. 2.17, and for two
steel bodies the approach is (Eq. 2.19)

    δ = (δ*/2) · (3Q/(2Σρ) · 2(1−ν²)/E)^(2/3) · Σρ,

so Q = K δ^1.5 with K = [ (δ*/2)^1.5 · 3(1−ν²) · Σρ^0.5 / E ]^(−1).

Example (SKF 6202 inner contact, Table 4.1; the thesis gives 5.53e5 N/mm^1.5):
    >>> k = contact_stiffness(3e-3, 9.648e-3, 3.25e-3, 210e9, 0.3, inner=True)
    >>> round(float(k) / 1e3 ** 1.5 / 1e5, 2)
    5.53
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

# Fig. 2.17 of the thesis: dimensionless approach δ* against curvature difference F(ρ).
DELTA_STAR_TABLE = np.array([
    [0.0, 1.0], [0.1075, 0.997], [0.3204, 0.9761], [0.4795, 0.9429], [0.5916, 0.9077],
    [0.6716, 0.8733], [0.7332, 0.8394], [0.7948, 0.7961], [0.83595, 0.7602],
    [0.87366, 0.7169], [0.90999, 0.6636], [0.93657, 0.6112], [0.95738, 0.5551],
    [0.97290, 0.4960], [0.983797, 0.4352], [0.990902, 0.3745], [0.995112, 0.3176],
    [0.997300, 0.2705], [0.9981847, 0.2427], [0.9989156, 0.2106], [0.9994785, 0.17167],
    [0.9998527, 0.11995], [1.0, 0.0],
])


def curvatures(ball_radius, race_radius, groove_radius, *, inner: bool):
    """Curvature sum Σρ [1/m] and curvature difference F(ρ) [-] (Eqs. 2.13–2.14)."""
    rho_ball = 1.0 / ball_radius
    rho_race = (1.0 if inner else -1.0) / race_radius
    rho_groove = -1.0 / groove_radius
    sum_rho = 2.0 * rho_ball + rho_race + rho_groove
    f_rho = (rho_race - rho_groove) / sum_rho
    return sum_rho, f_rho


def delta_star(f_rho):
    """Dimensionless contact approach δ*(F(ρ)), linear interpolation of Fig. 2.17."""
    return jnp.interp(f_rho, DELTA_STAR_TABLE[:, 0], DELTA_STAR_TABLE[:, 1])


def contact_stiffness(ball_radius, race_radius, groove_radius, youngs_modulus,
                      poisson_ratio, *, inner: bool):
    """Hertz stiffness K [N/m^1.5] of one ball–race contact, Q = K δ^1.5 (Eq. 2.20)."""
    sum_rho, f_rho = curvatures(ball_radius, race_radius, groove_radius, inner=inner)
    ds = delta_star(f_rho)
    compliance = (ds / 2.0) ** 1.5 * 3.0 * (1.0 - poisson_ratio**2) * jnp.sqrt(sum_rho)
    return youngs_modulus / compliance


def ball_stiffness(k_inner, k_outer):
    """Series inner + outer contact: δ = (Q/K_i)^(2/3) + (Q/K_o)^(2/3) ⇒ Q = K δ^1.5.

    K = (K_i^(−2/3) + K_o^(−2/3))^(−3/2)  [N/m^1.5] (Harris, Rolling Bearing Analysis).
    """
    return (k_inner ** (-2.0 / 3.0) + k_outer ** (-2.0 / 3.0)) ** (-1.5)
