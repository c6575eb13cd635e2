"""The one Levenberg–Marquardt: its EDM stopping rule (motorjax.least_squares)."""

import jax
import jax.numpy as jnp
import numpy as np

from motorjax.least_squares import MINUIT_EDM, levenberg_marquardt

jax.config.update("jax_enable_x64", True)

T = np.linspace(0.0, 4.0, 200)
RNG = np.random.default_rng(3)
Y = 5.0 * np.exp(-0.7 * T) + 0.05 * RNG.standard_normal(T.size)   # σ = 0.05


def standardised(u):
    """Residuals of y = a exp(−k t) divided by their σ: the cost is ½χ²."""
    return (u[0] * jnp.exp(-u[1] * T) - Y) / 0.05


def test_the_edm_rule_stops_within_its_distance_of_the_minimum():
    """From a start 40 % and 60 % off, the run stops on EDM < 2e-4 before the relative
    rule at 1e-15 would, at a point whose distance to the least-squares minimum,
    measured in the standard errors (Δuᵀ JᵀJ Δu, χ² units), is the EDM's: below
    2e-4 up to the problem's curvature (10 % margin)."""
    start = np.array([3.0, 1.1])
    tight, _ = levenberg_marquardt(standardised, start, tol=1e-15, max_iterations=100)
    edm, jac = levenberg_marquardt(standardised, start, tol=1e-15, edm_tol=MINUIT_EDM,
                                   max_iterations=100)
    assert edm.reason == "estimated distance to the minimum below tolerance"
    assert edm.iteration < tight.iteration
    du = np.asarray(edm.u) - np.asarray(tight.u)
    assert du @ (jac.T @ jac) @ du < 1.1 * MINUIT_EDM
    assert 0.0 <= edm.cost - tight.cost < 0.55 * MINUIT_EDM
