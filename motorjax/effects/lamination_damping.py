"""``lamination_damping``: friction between the stator laminations damps its
out-of-plane (axial) modes far more than its in-plane ones.

Slip between the sheets of a laminated stack dissipates energy when the stack bends
out of its plane; in-plane (ring) modes barely shear the interfaces. Modelled as an
added damping ratio proportional to each mode's axial share at the stator:

    ζ_i ← ζ_i + (η / 2) · a_i,   a_i = Σ_k s_z,ik² / Σ_k |s_ik|²  over the armature nodes,

with η the loss factor of the stack in bending (laminated cores: η ≈ 0.01–0.1;
Wang & Lai, J. Sound Vib. 224, 1999). Rigid modes are untouched. Null: η = 0.
"""

from __future__ import annotations

from typing import ClassVar

import equinox as eqx
import jax.numpy as jnp

from motorjax.effects.base import AbstractEffect
from motorjax.schema import spec


class LaminationDamping(AbstractEffect):
    """Loss factor η of the stack in bending on the axial modes (module docstring)."""

    name: ClassVar[str] = "lamination_damping"
    null_fields: ClassVar[tuple[str, ...]] = ("loss_factor",)
    stage: ClassVar[str] = "assembly"
    loss_factor: float = eqx.field(default=0.0, metadata=spec(0.0, 1.0))

    def apply(self, model, ctx):
        if self.is_null():
            return model
        return eqx.tree_at(lambda m: m.housing, model, damp_axial_modes(
            model.housing, model.armature_nodes, self.loss_factor))


def axial_share(housing, nodes) -> jnp.ndarray:
    """a_i (n_modes,): share of mode i's squared motion at ``nodes`` that is axial."""
    s = housing.shapes[jnp.asarray(nodes)]                     # (k, 3, n)
    return jnp.sum(s[:, 2] ** 2, axis=0) / jnp.sum(s**2, axis=(0, 1))


def damp_axial_modes(body, nodes, loss_factor):
    """The modal body with ζ_i + (η/2)·a_i on its elastic modes (module docstring)."""
    elastic = jnp.arange(body.n_modes) >= body.n_rigid
    extra = jnp.where(elastic, 0.5 * loss_factor * axial_share(body, nodes), 0.0)
    return eqx.tree_at(lambda b: b.zeta, body, body.zeta + extra)

