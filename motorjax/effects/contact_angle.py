"""``contact_angle``: the bearings' contact angle and clearance in the contact circles.

The contact circles of Fig. 4.2 (thesis Section 4.1.1) depend on the contact angle α
and the radial clearance c: they set the cage speed, hence the ball-pass frequency
and the sideband spacing, and the preload gap. The base model already uses the
thesis' α = 0.3 rad and c = 18 µm; this effect shifts both, on the chosen bearings,
by Δα [rad] and Δc [m] (what an unknown fit or wear would change). Null: Δα = Δc = 0.
"""

from __future__ import annotations

from typing import ClassVar

import equinox as eqx

from motorjax.bearing.contact import HertzBearing
from motorjax.effects.base import AbstractEffect, bearing_index
from motorjax.schema import ConfigError, spec


class ContactAngle(AbstractEffect):
    """Shifts Δα [rad] and Δc [m] of the contact circles on ``bearing`` (module docstring)."""

    name: ClassVar[str] = "contact_angle"
    null_fields: ClassVar[tuple[str, ...]] = ("delta_angle_rad", "delta_clearance_m")
    stage: ClassVar[str] = "running"
    delta_angle_rad: float = eqx.field(default=0.0, metadata=spec(-0.3, 0.4))
    delta_clearance_m: float = eqx.field(default=0.0, metadata=spec(-1.8e-5, 5e-5))
    bearing: str = eqx.field(default="both", static=True,
                             metadata=spec(doc="a [[bearings]] name or 'both'"))

    def apply(self, model, ctx):
        if self.is_null():
            return model
        bearings = list(model.bearings)
        for i in bearing_index(self.bearing, model.bearing_names):
            b = bearings[i]
            if not isinstance(b, HertzBearing):
                raise ConfigError(f"{ctx.cfg.source}: effects.contact_angle needs Hertz "
                                  "bearings (bearing.model = \"hertz\")")
            bearings[i] = eqx.tree_at(lambda x: (x.contact_angle, x.clearance), b,
                                      (b.contact_angle + self.delta_angle_rad,
                                       b.clearance + self.delta_clearance_m))
        return eqx.tree_at(lambda m: m.bearings, model, tuple(bearings))
