"""Linear "bushing" bearing (the thesis' model M2), for comparison with M3.

The Hertzian bearing is linearised about its static deflection Δ0 (gravity load):

    F(Δ, Δ̇) = F0 − K (Δ − Δ0) − τ_d K Δ̇,     K = −∂F_M3/∂Δ |Δ0,

with F0 the M3 force at Δ0. K and F0 are averaged over one ball pitch of cage angle
(16 positions), so the bushing is time-invariant: it has no ball-pass modulation,
hence no sidebands, and being linear it makes no harmonics beyond the forcing orders.
The damping keeps the M3 stiffness-proportional form with the same τ_d.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from motorjax.bearing.base import AbstractBearing
from motorjax.bearing.contact import HertzBearing

_PITCH_SAMPLES = 16


class BushingBearing(AbstractBearing):
    """A linear 2×2 spring–damper carrying the static load F0 at Δ0."""

    stiffness: jax.Array      # (2, 2) N/m
    static_force: jax.Array   # (2,) N on the inner ring at Δ0
    static_delta: jax.Array   # (2,) m
    damping_time: jax.Array   # s

    def cage_ratio(self):
        """The bushing has no cage: the cage angle does not enter its force."""
        return jnp.zeros(())

    def force(self, delta, delta_rate, cage_angle):
        """Force [N] (2,) on the inner ring; the cage angle is ignored (no ball pass)."""
        del cage_angle
        k = self.stiffness
        return self.static_force - k @ (delta - self.static_delta) - self.damping_time * (k @ delta_rate)


def linearise_bearing(bearing: HertzBearing, static_delta, cage_angle=0.0) -> BushingBearing:
    """Linearise a Hertz bearing at Δ0, averaging over one ball pitch of cage angle."""
    pitch = 2.0 * jnp.pi / bearing.n_balls
    angles = cage_angle + pitch * jnp.arange(_PITCH_SAMPLES) / _PITCH_SAMPLES
    zero = jnp.zeros(2)
    f_of = lambda d, a: bearing.force(d, zero, a)  # noqa: E731
    forces = jax.vmap(lambda a: f_of(static_delta, a))(angles)
    jacs = jax.vmap(lambda a: jax.jacfwd(f_of)(static_delta, a))(angles)
    return BushingBearing(-jnp.mean(jacs, axis=0), jnp.mean(forces, axis=0),
                          jnp.asarray(static_delta), bearing.damping_time)
