"""Rigid rotor + flywheel with gyroscopic coupling, gravity and unbalance.

Coordinates q = (x, y, θx, θy) of the rotor assembly's centre of mass (z_g on the
shaft axis, y vertical up). A point at axial station z moves by

    u_x = x + θy (z − z_g),   u_y = y − θx (z − z_g),

so a force F at z gives the moments M_x = −(z − z_g) F_y, M_y = (z − z_g) F_x. With the
spin Ω imposed about +z and polar inertia I_p (small tilts, H = I_p Ω s + I_d ω⊥):

    m ẍ = F_x,   m ÿ = F_y − m g,
    I_d θ̈x + I_p Ω θ̇y = M_x,   I_d θ̈y − I_p Ω θ̇x = M_y.

The unbalance is a mass m_u at radius r_u on the flywheel (station z_f), phase φ_u:
F_u = m_u r_u Ω² (cos(Ωt + φ_u), sin(Ωt + φ_u)).
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np


class RigidRotor(eqx.Module):
    """Rotor + flywheel as one rigid body; SI fields, differentiable."""

    mass: jax.Array
    cg_z: jax.Array
    diametral_inertia: jax.Array
    polar_inertia: jax.Array
    unbalance_mass: jax.Array
    unbalance_radius: jax.Array
    unbalance_phase: jax.Array
    unbalance_z: jax.Array

    def station_matrix(self, z):
        """The map S(z) (…, 2, 4) from q to the lateral motion (u_x, u_y) at station(s) z:
        rows (1, 0, 0, z − z_g) and (0, 1, −(z − z_g), 0) (module docstring). Its
        transpose maps a force at z to (F_x, F_y, M_x, M_y).

        Written as matrices rather than stacked scalars: each stacked scalar's reverse
        derivative is a separate kernel on the XLA CPU backend, and the step's cost is
        the count of its kernels (bench/RESULTS.md at 6bb3e22)."""
        arm = jnp.asarray(z) - self.cg_z
        one, zero = jnp.ones_like(arm), jnp.zeros_like(arm)
        return jnp.stack([jnp.stack([one, zero, zero, arm], -1),
                          jnp.stack([zero, one, -arm, zero], -1)], -2)

    def motion_at(self, q, z):
        """Lateral displacement (u_x, u_y) [m] of the shaft at station z (or velocity
        when q holds velocities: the map is linear); (…, 2) for stations z (…)."""
        return self.station_matrix(z) @ q

    def generalised_force(self, force, z):
        """(F_x, F_y, M_x, M_y) of a lateral force (2,) applied at station z."""
        return force @ self.station_matrix(z)

    def unbalance_force(self, t, omega):
        """Unbalance force (2,) [N] at time t for spin Ω [rad/s]."""
        phase = omega * t + self.unbalance_phase
        amp = self.unbalance_mass * self.unbalance_radius * omega**2
        return amp * jnp.stack([jnp.cos(phase), jnp.sin(phase)])

    def acceleration(self, q_dot, gen_force, omega, gravity):
        """q̈ = M⁻¹ (Q − Ω G q̇) − g e_y with M = diag(m, m, I_d, I_d) and the
        gyroscopic G q̇ = I_p (0, 0, θ̇y, −θ̇x) (module docstring), elementwise."""
        m, i_d, i_p = self.mass, self.diametral_inertia, self.polar_inertia
        inverse_mass = 1.0 / jnp.stack([m, m, i_d, i_d])
        gyroscopic = i_p * omega * q_dot.reshape(2, 2)[:, ::-1].reshape(4) * _GYROSCOPIC_SIGNS
        return (gen_force - gyroscopic) * inverse_mass - gravity * _VERTICAL


_GYROSCOPIC_SIGNS = np.array([0.0, 0.0, 1.0, -1.0])   # q̇ swapped in pairs: (ẏ, ẋ, θ̇y, θ̇x)
_VERTICAL = np.array([0.0, 1.0, 0.0, 0.0])


def rotor_from_config(rotor, flywheel, unbalance) -> RigidRotor:
    """Combine the rotor core and the flywheel (parallel-axis theorem) into one body."""
    m = rotor.mass_kg + flywheel.mass_kg
    z_g = (rotor.mass_kg * rotor.z_m + flywheel.mass_kg * flywheel.z_m) / m
    i_d = (rotor.diametral_inertia_kg_m2 + rotor.mass_kg * (rotor.z_m - z_g) ** 2
           + flywheel.diametral_inertia_kg_m2 + flywheel.mass_kg * (flywheel.z_m - z_g) ** 2)
    i_p = rotor.polar_inertia_kg_m2 + flywheel.polar_inertia_kg_m2
    f = lambda v: jnp.asarray(v, dtype=jnp.float64)  # noqa: E731
    return RigidRotor(f(m), f(z_g), f(i_d), f(i_p), f(unbalance.mass_kg),
                      f(unbalance.radius_m), f(unbalance.phase_rad), f(flywheel.z_m))
