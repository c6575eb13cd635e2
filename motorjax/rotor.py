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

    def motion_at(self, q, z):
        """Lateral displacement (u_x, u_y) [m] of the shaft at station z (or velocity
        when q holds velocities: the map is linear)."""
        arm = z - self.cg_z
        return jnp.stack([q[0] + q[3] * arm, q[1] - q[2] * arm])

    def generalised_force(self, force, z):
        """(F_x, F_y, M_x, M_y) of a lateral force (2,) applied at station z."""
        arm = z - self.cg_z
        return jnp.stack([force[0], force[1], -arm * force[1], arm * force[0]])

    def unbalance_force(self, t, omega):
        """Unbalance force (2,) [N] at time t for spin Ω [rad/s]."""
        phase = omega * t + self.unbalance_phase
        amp = self.unbalance_mass * self.unbalance_radius * omega**2
        return amp * jnp.stack([jnp.cos(phase), jnp.sin(phase)])

    def acceleration(self, q_dot, gen_force, omega, gravity):
        """q̈ from the generalised force (gravity and gyroscopics added here)."""
        m, i_d, i_p = self.mass, self.diametral_inertia, self.polar_inertia
        return jnp.stack([
            gen_force[0] / m,
            gen_force[1] / m - gravity,
            (gen_force[2] - i_p * omega * q_dot[3]) / i_d,
            (gen_force[3] + i_p * omega * q_dot[2]) / i_d,
        ])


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
