"""``misalignment``: shaft–housing misalignment, forcing at 1X, 2X and 3X.

A shaft running in misaligned seats (or through a misaligned coupling) is bent once
per revolution against the bearings, and the reaction is periodic with a strong 2X
component and weaker 1X and 3X (Sekhar & Prabhu, J. Sound Vib. 185, 1995; Patel &
Darpe, J. Sound Vib. 325, 2009). Modelled phenomenologically as a force pair between
the shaft at one bearing station and that bearing's seat, along a fixed direction e
(angle β in the bearing plane):

    F(t) = e Σ_{n=1..3} F_n cos(n Ω t + φ_n),  on the shaft; −F on the seat,

ramped in with the other forcing. Null: F_1 = F_2 = F_3 = 0.
"""

from __future__ import annotations

from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp

from motorjax.coupling import AbstractCoupling
from motorjax.effects.base import AbstractEffect, bearing_index
from motorjax.schema import spec


class Misalignment(AbstractEffect):
    """The 1X/2X/3X force pair at ``bearing`` (module docstring)."""

    name: ClassVar[str] = "misalignment"
    null_fields: ClassVar[tuple[str, ...]] = ("force_1x_n", "force_2x_n", "force_3x_n")
    stage: ClassVar[str] = "running"
    single_bearing: ClassVar[bool] = True
    force_1x_n: float = eqx.field(default=0.0, metadata=spec(0.0, 1e3))
    force_2x_n: float = eqx.field(default=0.0, metadata=spec(0.0, 1e3))
    force_3x_n: float = eqx.field(default=0.0, metadata=spec(0.0, 1e3))
    direction_rad: float = eqx.field(default=0.0, metadata=spec(-7.0, 7.0))
    phase_2x_rad: float = eqx.field(default=0.0, metadata=spec(-7.0, 7.0))
    bearing: str = eqx.field(default="KT", static=True, metadata=spec(doc="a [[bearings]] name"))

    def apply(self, model, ctx):
        if self.is_null():
            return model
        amps = jnp.asarray([self.force_1x_n, self.force_2x_n, self.force_3x_n],
                           dtype=jnp.float64)
        phases = jnp.asarray([0.0, self.phase_2x_rad, 0.0], dtype=jnp.float64)
        direction = jnp.asarray([jnp.cos(self.direction_rad), jnp.sin(self.direction_rad)])
        (index,) = bearing_index(self.bearing, model.bearing_names)
        element = MisalignmentForce(amps, phases, direction, index)
        return eqx.tree_at(lambda m: m.couplings, model, model.couplings + (element,))


class MisalignmentForce(AbstractCoupling):
    """The force pair of the module docstring at bearing ``index``."""

    amplitudes: jax.Array        # (3,) [N] at 1X, 2X, 3X
    phases: jax.Array            # (3,) [rad]
    direction: jax.Array         # (2,) unit vector
    index: int = eqx.field(static=True)

    def __call__(self, model, t, state, omega, ramp):
        n = jnp.arange(1.0, 4.0)
        f = ramp * jnp.sum(self.amplitudes * jnp.cos(n * omega * t + self.phases))
        force = f * self.direction
        z = model.bearing_z[self.index]
        seat = model.housing.shapes[model.seat_nodes[self.index], :2]     # (2, n)
        return model.rotor.generalised_force(force, z), -(force @ seat)

