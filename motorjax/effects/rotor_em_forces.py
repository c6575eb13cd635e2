"""``rotor_em_forces``: the electromagnetic forces act on the rotor too, and an
eccentric air gap pulls the rotor sideways.

The base model applies the EM harmonic forces to the stator armatures only (as the
thesis did, Section 4.3.1). By Newton's third law the rotor carries the opposite of
their resultant, at the stator plane z_s:

    F_rotor = −s Σ_k F_k(t) + k_u (d + e₀),   and −F_rotor shared by the 12 armatures,

with s the reacting share (1 physically; the base model is s = 0), k_u the
unbalanced-magnetic-pull stiffness, a negative spring (k_u > 0 pushes the rotor
further off centre) acting on the rotor–stator offset d at z_s, and e₀ a static
eccentricity along angle γ. Linearised Maxwell stress gives k_u ≈ π R L B²/(2 μ₀ g)
(Dorrell, IEEE Trans. Ind. Appl. 47, 2011): about 1e6 N/m for R = 27 mm, L = 30 mm,
B = 0.8 T and a 0.5 mm gap (an estimate; the thesis gives no magnetic data).
Null: s = k_u = e₀ = 0.
"""

from __future__ import annotations

from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp

from motorjax.coupling import AbstractCoupling
from motorjax.effects.base import AbstractEffect
from motorjax.flexbody.nodes import armature_node
from motorjax.schema import spec


class RotorEMForces(AbstractEffect):
    """The EM reaction on the rotor and the unbalanced magnetic pull (module docstring)."""

    name: ClassVar[str] = "rotor_em_forces"
    null_fields: ClassVar[tuple[str, ...]] = ("reaction_share", "pull_stiffness_n_per_m",
                                              "eccentricity_m")
    stage: ClassVar[str] = "running"
    reaction_share: float = eqx.field(default=0.0, metadata=spec(0.0, 1.0))
    pull_stiffness_n_per_m: float = eqx.field(default=0.0, metadata=spec(0.0, 1e8))
    eccentricity_m: float = eqx.field(default=0.0, metadata=spec(0.0, 5e-4))
    eccentricity_angle_rad: float = eqx.field(default=0.0, metadata=spec(-7.0, 7.0))

    def apply(self, model, ctx):
        if self.is_null():
            return model
        names = model.housing.node_names
        z = float(ctx.positions[names.index(armature_node(0))][2])
        e0 = self.eccentricity_m * jnp.asarray([jnp.cos(self.eccentricity_angle_rad),
                                                jnp.sin(self.eccentricity_angle_rad)])
        f = lambda v: jnp.asarray(v, dtype=jnp.float64)  # noqa: E731
        element = RotorEMForce(f(self.reaction_share), f(self.pull_stiffness_n_per_m), f(e0),
                               f(z))
        return eqx.tree_at(lambda m: m.couplings, model, model.couplings + (element,))


class RotorEMForce(AbstractCoupling):
    """The rotor–stator force pair of the module docstring."""

    share: jax.Array
    pull_stiffness: jax.Array
    eccentricity: jax.Array      # (2,) e₀ [m]
    stator_z: jax.Array

    def __call__(self, model, t, state, omega, ramp):
        q_r, q_h = state[0], state[1]
        arm = jnp.asarray(model.armature_nodes)
        shapes = model.housing.shapes[arm, :2]                      # (k, 2, n)
        exc = model.excitation
        resultant = jnp.einsum("ok,okd->d", exc.magnitudes(t, omega),
                               exc.directions()[:, :, :2])
        stator = jnp.mean(shapes, axis=0) @ q_h
        offset = model.rotor.motion_at(q_r, self.stator_z) - stator
        force = -self.share * ramp * resultant + self.pull_stiffness * (offset + self.eccentricity)
        per_armature = -force / arm.shape[0]
        return (model.rotor.generalised_force(force, self.stator_z),
                jnp.einsum("kdm,d->m", shapes, per_armature))

