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

from dataclasses import dataclass, field

import equinox as eqx
import jax
import jax.numpy as jnp

from motorjax.config import _spec
from motorjax.effects import bearing_index, is_null


@dataclass(frozen=True)
class Params:
    force_1x_n: float = field(default=0.0, metadata=_spec(0.0, 1e3))
    force_2x_n: float = field(default=0.0, metadata=_spec(0.0, 1e3))
    force_3x_n: float = field(default=0.0, metadata=_spec(0.0, 1e3))
    direction_rad: float = field(default=0.0, metadata=_spec(-7.0, 7.0))
    phase_2x_rad: float = field(default=0.0, metadata=_spec(-7.0, 7.0))
    bearing: str = field(default="KT", metadata=_spec(choices=("KT", "KTA")))


class MisalignmentForce(eqx.Module):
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


def apply(model, p: Params, ctx):
    if is_null(p.force_1x_n, p.force_2x_n, p.force_3x_n):
        return model
    amps = jnp.asarray([p.force_1x_n, p.force_2x_n, p.force_3x_n], dtype=jnp.float64)
    phases = jnp.asarray([0.0, p.phase_2x_rad, 0.0], dtype=jnp.float64)
    direction = jnp.asarray([jnp.cos(p.direction_rad), jnp.sin(p.direction_rad)])
    element = MisalignmentForce(amps, phases, direction, bearing_index(p.bearing)[0])
    return eqx.tree_at(lambda m: m.couplings, model, model.couplings + (element,))
