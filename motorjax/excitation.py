"""Electromagnetic harmonic forces on the stator armature centres (thesis Section 4.3.1).

A config lists the machine's force orders (``[[excitation.orders]]``, :class:`motorjax.
config.EMOrderConfig`; ``python -m motorjax.em_orders`` proposes them from the slot and
pole numbers). Order n of frequency f_n acts at armature k (angle θ_k) as

    F_k(t) = A_n cos(2π f_n t + φ_{n,k}) · e_n(θ_k),   e = e_t (tangential) or e_r (radial),

    f_n = h_n Ω/2π + s_n f_supply,

a shaft order h_n (the Atlas' torque ripple 6X, 12X, 18X and radial 8X, 16X) or a
multiple s_n of the supply frequency (an induction motor's magnetic forces at 2 f_supply,
which do not follow the shaft speed). The amplitudes A_n [N] are parameters. The phases
are either random, drawn uniformly in [0, 2π) from a seeded key as the thesis did, or
a spatial force wave of m lobes travelling forward, φ_{n,k} = −m θ_k (Gieras, Wang &
Lai, Noise of Polyphase Electric Motors, 2006, Ch. 5). A real stator's armatures differ
by a few per cent (windings, air gap): ``amplitude_scatter`` σ gives each armature and
order a factor s_{n,k} = 1 + σ z_{n,k}, z standard normal from the same seed, so that
F_k = A_n s_{n,k} cos(…); σ = 0 (the default) is the uniform stator exactly.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp


class EMForcing(eqx.Module):
    """Harmonic EM forces: amplitudes (n_orders,) [N], phases (n_orders, n_armatures)
    [rad], and optionally per-armature amplitude factors (n_orders, n_armatures) [-]
    (None: all 1). ``names``: each order's name (its amplitude parameter is
    ``<name>_n``, :mod:`motorjax.parameters`); ``orders``: shaft orders h_n;
    ``fixed_hz``: frequencies s_n f_supply [Hz] independent of the speed."""

    amplitudes: jax.Array
    phases: jax.Array
    armature_angles: jax.Array
    names: tuple[str, ...] = eqx.field(static=True)
    orders: tuple[float, ...] = eqx.field(static=True)
    tangential: tuple[bool, ...] = eqx.field(static=True)
    fixed_hz: tuple[float, ...] = eqx.field(static=True, default=())
    armature_factors: jax.Array | None = None

    def angular_frequencies(self, omega):
        """2π f_n (n_orders,) [rad/s] at shaft speed ω (module docstring)."""
        w = jnp.asarray(self.orders, dtype=jnp.float64) * omega
        if any(self.fixed_hz):
            w = w + 2 * jnp.pi * jnp.asarray(self.fixed_hz, dtype=jnp.float64)
        return w

    def magnitudes(self, t, omega):
        """Signed force magnitudes (n_orders, n_armatures) [N] along each order's direction.

        cos(ω_n t + φ_{n,k}) = cos ω_n t cos φ_{n,k} − sin ω_n t sin φ_{n,k}: two
        transcendental functions per order instead of one per order and armature (as
        the Numba baseline, bench/numba_motor.py); the phases' own do not depend on
        time or speed.
        """
        angle = self.angular_frequencies(omega)[:, None] * t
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
        w = self.angular_frequencies(omega)[:, None]
        mag, dirs = self.magnitudes(t, omega), self.directions()
        return jnp.stack([_along((-(w ** 2)) ** (n // 2) * mag, dirs) for n in ns])

    def modal_force(self, t, omega, armature_shapes):
        """Generalised force Φᵀ F (n_modes,) for shapes (n_armatures, 3, n_modes): the
        forces (n_armatures·3,) times the armatures' shape rows, one matrix–vector
        product. (Contracting the magnitudes with pre-projected shapes (orders,
        armatures, modes) instead cost 1.35× the forward time and 1.6× the reverse pass
        per evaluation on the XLA CPU backend, bench/RESULTS.md at 6bb3e22.)"""
        f = self.forces(t, omega)
        return f.reshape(-1) @ armature_shapes.reshape(-1, armature_shapes.shape[-1])


def _along(magnitudes, directions):
    """Σ_n m_{n,k} e_{n,k}: forces (n_armatures, 3) from signed magnitudes (orders,
    armatures) along directions (orders, armatures, 3). Elementwise and summed: as an
    einsum it is a dot batched over the armatures, several times slower on the XLA
    CPU backend inside the step (bench/RESULTS.md at 6bb3e22)."""
    return jnp.sum(magnitudes[:, :, None] * directions, axis=0)


def em_forcing_from_config(cfg, armature_angles) -> EMForcing:
    """EM forcing of the config's ``[[excitation.orders]]``: amplitudes, random phases and
    (if ``amplitude_scatter`` > 0) per-armature factors from its seed, or wave phases
    (module docstring).

    armature_angles: (n_armatures,) angular positions θ_k [rad] of the armature centres.
    The random phases of order i are row i of one (n_orders, n_armatures) uniform draw,
    whichever orders are waves, so that switching one order to a wave leaves the
    others' phases as they were.
    """
    angles = jnp.asarray(armature_angles, dtype=jnp.float64)
    orders = cfg.orders
    key = jax.random.PRNGKey(cfg.phase_seed)
    shape = (len(orders), angles.shape[0])
    phases = jax.random.uniform(key, shape, jnp.float64, 0.0, 2 * jnp.pi)
    waves = [i for i, o in enumerate(orders) if o.phases == "wave"]
    if waves:
        lobes = jnp.asarray([float(orders[i].wave_order) for i in waves])
        phases = phases.at[jnp.asarray(waves)].set(-lobes[:, None] * angles[None, :])
    amps = jnp.asarray([o.amplitude_n for o in orders], dtype=jnp.float64)
    if cfg.phase_scatter > 0.0:
        phases = phases + cfg.phase_scatter * jax.random.normal(
            jax.random.fold_in(key, 2), shape, jnp.float64)
    factors = None
    if cfg.amplitude_scatter > 0.0:
        z = jax.random.normal(jax.random.fold_in(key, 1), shape, jnp.float64)
        factors = 1.0 + cfg.amplitude_scatter * z
    return EMForcing(amps, phases, angles, names=tuple(o.name for o in orders),
                     orders=tuple(float(o.shaft_order) for o in orders),
                     tangential=tuple(o.direction == "tangential" for o in orders),
                     fixed_hz=tuple(float(o.supply_multiple * cfg.supply_hz) for o in orders),
                     armature_factors=factors)
