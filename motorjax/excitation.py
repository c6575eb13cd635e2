"""Electromagnetic harmonic forces on the stator armature centres (thesis Section 4.3.1).

Torque ripple at 6X, 12X and 18X acts tangentially, radial force fluctuation at 8X and
16X radially (cogging at 24X lies outside 0–3200 Hz and is neglected, as in the
thesis). At armature k (angle θ_k) order n gives

    F_k(t) = A_n cos(n Ω t + φ_{n,k}) · e_n(θ_k),   e = e_t (tangential) or e_r (radial),

with amplitudes A_n [N] as parameters and random phases φ_{n,k} drawn uniformly in
[0, 2π) from a seeded key, as the thesis did. A real stator's armatures differ by a few
per cent (windings, air gap): ``amplitude_scatter`` σ gives each armature and order a
factor s_{n,k} = 1 + σ z_{n,k}, z standard normal from the same seed, so that
F_k = A_n s_{n,k} cos(…); σ = 0 (the default) is the uniform stator exactly.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp

ORDERS = (6, 12, 18, 8, 16)
TANGENTIAL = (True, True, True, False, False)
AMPLITUDE_KEYS = ("tangential_6x_n", "tangential_12x_n", "tangential_18x_n",
                  "radial_8x_n", "radial_16x_n")


class EMForcing(eqx.Module):
    """Harmonic EM forces: amplitudes (5,) [N], phases (5, n_armatures) [rad], and
    optionally per-armature amplitude factors (5, n_armatures) [-] (None: all 1)."""

    amplitudes: jax.Array
    phases: jax.Array
    armature_angles: jax.Array
    orders: tuple[int, ...] = eqx.field(static=True, default=ORDERS)
    tangential: tuple[bool, ...] = eqx.field(static=True, default=TANGENTIAL)
    armature_factors: jax.Array | None = None

    def magnitudes(self, t, omega):
        """Signed force magnitudes (n_orders, n_armatures) [N] along each order's direction.

        cos(nΩt + φ_{n,k}) = cos nΩt cos φ_{n,k} − sin nΩt sin φ_{n,k}: two
        transcendental functions per order instead of one per order and armature (as
        the Numba baseline, bench/numba_motor.py); the phases' own do not depend on
        time or speed.
        """
        angle = jnp.asarray(self.orders, dtype=jnp.float64)[:, None] * omega * t
        amps = self.amplitudes[:, None]
        if self.armature_factors is not None:
            amps = amps * self.armature_factors
        return amps * (jnp.cos(angle) * jnp.cos(self.phases)
                       - jnp.sin(angle) * jnp.sin(self.phases))

    def directions(self):
        """Unit force directions (n_orders, n_armatures, 3): e_t or e_r at each armature."""
        c, s = jnp.cos(self.armature_angles), jnp.sin(self.armature_angles)
        tang = jnp.asarray(self.tangential)[:, None]
        return jnp.stack([jnp.where(tang, -s, c), jnp.where(tang, c, s),
                          jnp.zeros((len(self.orders), c.shape[0]))], axis=-1)

    def forces(self, t, omega):
        """Forces (n_armatures, 3) [N] at the armature centres."""
        return _along(self.magnitudes(t, omega), self.directions())

    def forces_derivatives(self, t, omega, ns: tuple[int, ...]):
        """dⁿF/dtⁿ for each even n in ``ns``, (len(ns), n_armatures, 3), at constant speed:
        each order's force × (−(kω)²)^(n/2); one evaluation of the magnitudes."""
        orders = jnp.asarray(self.orders, dtype=jnp.float64)[:, None]
        mag, dirs = self.magnitudes(t, omega), self.directions()
        return jnp.stack([_along((-((orders * omega) ** 2)) ** (n // 2) * mag, dirs)
                          for n in ns])

    def modal_force(self, t, omega, armature_shapes):
        """Generalised force Φᵀ F (n_modes,) for shapes (n_armatures, 3, n_modes): the
        forces (n_armatures·3,) times the armatures' shape rows, one matrix–vector
        product. (Contracting the magnitudes with pre-projected shapes (orders,
        armatures, modes) instead cost 1.35× the forward time and 1.6× the reverse pass
        per evaluation on the XLA CPU backend, bench/RESULTS.md.)"""
        f = self.forces(t, omega)
        return f.reshape(-1) @ armature_shapes.reshape(-1, armature_shapes.shape[-1])


def _along(magnitudes, directions):
    """Σ_n m_{n,k} e_{n,k}: forces (n_armatures, 3) from signed magnitudes (orders,
    armatures) along directions (orders, armatures, 3). Elementwise and summed: as an
    einsum it is a dot batched over the armatures, several times slower on the XLA
    CPU backend inside the step (bench/RESULTS.md)."""
    return jnp.sum(magnitudes[:, :, None] * directions, axis=0)


def em_forcing_from_config(cfg, armature_angles) -> EMForcing:
    """EM forcing with amplitudes from the config, phases and (if ``amplitude_scatter``
    > 0) per-armature factors from its seed (module docstring).

    armature_angles: (n_armatures,) angular positions θ_k [rad] of the armature centres.
    """
    angles = jnp.asarray(armature_angles, dtype=jnp.float64)
    key = jax.random.PRNGKey(cfg.phase_seed)
    shape = (len(ORDERS), angles.shape[0])
    phases = jax.random.uniform(key, shape, jnp.float64, 0.0, 2 * jnp.pi)
    amps = jnp.asarray([getattr(cfg, k) for k in AMPLITUDE_KEYS], dtype=jnp.float64)
    factors = None
    if cfg.amplitude_scatter > 0.0:
        z = jax.random.normal(jax.random.fold_in(key, 1), shape, jnp.float64)
        factors = 1.0 + cfg.amplitude_scatter * z
    return EMForcing(amps, phases, angles, armature_factors=factors)
