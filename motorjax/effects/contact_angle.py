"""``contact_angle``: the bearings' contact angle and clearance in the contact circles.

The contact circles of Fig. 4.2 (thesis Section 4.1.1) depend on the contact angle α
and the radial clearance c: they set the cage speed, hence the ball-pass frequency
and the sideband spacing, and the preload gap. The base model already uses the
thesis' α = 0.3 rad and c = 18 µm; this effect shifts both, on the chosen bearings,
by Δα [rad] and Δc [m] (what an unknown fit or wear would change). Null: Δα = Δc = 0.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import equinox as eqx

from motorjax.config import ConfigError, _spec
from motorjax.effects import bearing_index, is_null


@dataclass(frozen=True)
class Params:
    delta_angle_rad: float = field(default=0.0, metadata=_spec(-0.3, 0.4))
    delta_clearance_m: float = field(default=0.0, metadata=_spec(-1.8e-5, 5e-5))
    bearing: str = field(default="both", metadata=_spec(choices=("KT", "KTA", "both")))


def apply(model, p: Params, ctx):
    if is_null(p.delta_angle_rad, p.delta_clearance_m):
        return model
    bearings = list(model.bearings)
    for i in bearing_index(p.bearing):
        b = bearings[i]
        if not hasattr(b, "contact_angle"):
            raise ConfigError(f"{ctx.cfg.source}: effects.contact_angle needs Hertz bearings "
                              "(bearing.model = \"hertz\")")
        bearings[i] = eqx.tree_at(lambda x: (x.contact_angle, x.clearance), b,
                                  (b.contact_angle + p.delta_angle_rad,
                                   b.clearance + p.delta_clearance_m))
    return eqx.tree_at(lambda m: m.bearings, model, tuple(bearings))
