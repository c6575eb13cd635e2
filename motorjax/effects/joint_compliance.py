"""``joint_compliance``: cover–stator interfaces with a contact compliance, not welded.

The welded assembly shares nodes between each cover's skirt and the yoke (thesis
Section 4.2.4). A real press-fit or screwed joint has a normal/tangential contact
compliance c per unit area [m³/N] (the inverse of the interface stiffness per unit
area; machined Al–steel joints: k ≈ 10¹²–10¹³ N/m³, Mayer & Gaul, Mech. Syst. Signal
Process. 21, 2007). It acts in series with the skirt layer that touches the yoke
(thickness h, modulus E_s): the layer's effective modulus is

    E_joint = E_s / (1 + E_s c / h),

so c = 0 (the null value) is the welded assembly exactly, and c → 0 tends to it.
Needs the FE housing (``housing.model = "fe"``).
"""

from __future__ import annotations

from typing import ClassVar

import equinox as eqx
import jax.numpy as jnp

from motorjax.effects.base import AbstractEffect, is_null
from motorjax.flexbody.fe import HousingGeometry
from motorjax.schema import ConfigError, spec


class JointCompliance(AbstractEffect):
    """Contact compliance c [m³/N] of each cover's joint with the yoke (module docstring)."""

    name: ClassVar[str] = "joint_compliance"
    null_fields: ClassVar[tuple[str, ...]] = ("kt_compliance_m3_per_n", "kta_compliance_m3_per_n")
    stage: ClassVar[str] = "assembly"
    kt_compliance_m3_per_n: float = eqx.field(default=0.0, metadata=spec(0.0, 1e-9))
    kta_compliance_m3_per_n: float = eqx.field(default=0.0, metadata=spec(0.0, 1e-9))

    def apply(self, model, ctx):
        if self.is_null():
            return model
        if ctx.fe is None:
            raise ConfigError(f"{ctx.cfg.source}: effects.joint_compliance needs the FE "
                              "housing (housing.model = \"fe\")")
        e = soften_joints(ctx.fe.body.materials, ctx.fe.modulus, self)
        return eqx.tree_at(lambda m: m.housing, model, ctx.fe.modal_body(e))


def layer_thickness(geometry: HousingGeometry = HousingGeometry()) -> float:
    """h [m]: the skirt cell layer on the yoke (see :mod:`motorjax.flexbody.fe`)."""
    return geometry.skirt_height / geometry.z_cells_skirt


def joint_modulus(skirt_modulus, compliance, thickness):
    """E_joint = E_s / (1 + E_s c / h) [Pa] (module docstring)."""
    return skirt_modulus / (1.0 + skirt_modulus * compliance / thickness)


def soften_joints(materials: tuple, modulus, p: JointCompliance):
    """The moduli vector with each cover's joint layer at E_joint (module docstring)."""
    h = layer_thickness()
    e = modulus
    for cover, c in (("KT", p.kt_compliance_m3_per_n), ("KTA", p.kta_compliance_m3_per_n)):
        if is_null(c) or f"{cover} joint" not in materials:
            continue
        i, j = materials.index(f"{cover} joint"), materials.index(f"{cover} skirt")
        e = e.at[i].set(joint_modulus(e[j], jnp.asarray(c), h))
    return e

