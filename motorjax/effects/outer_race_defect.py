"""``outer_race_defect``: a localized bump on a bearing's outer race.

The thesis modelled a 0.001 mm and a 0.002 mm bump on the outer contact circle of
the KT bearing (Section 5.3): each ball passing it is pressed harder, so the contact
force pulses at the ball-pass frequency of the outer race,

    BPFO = N f_r r_i/(r_i + r_o)   (Eqs. 2.8–2.12, from the contact circles),

and its harmonics grow with the depth. The bump adds d·exp((cos(θ − θ_d) − 1)/w²) to
each ball's deflection (:class:`~motorjax.bearing.contact.RaceProfile`), at angle θ_d
(default −π/2: the bottom of the race, in the load zone under gravity) with angular
width w (default 0.05 rad ≈ 0.8 mm on the outer race, about a contact ellipse).
Null: d = 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import equinox as eqx

from motorjax.config import _spec
from motorjax.effects import is_null
from motorjax.effects.races import with_races


@dataclass(frozen=True)
class Params:
    depth_m: float = field(default=0.0, metadata=_spec(0.0, 2e-5))
    angle_rad: float = field(default=-math.pi / 2, metadata=_spec(-2 * math.pi, 2 * math.pi))
    width_rad: float = field(default=0.05, metadata=_spec(1e-3, 1.0))
    bearing: str = field(default="KT", metadata=_spec(choices=("KT", "KTA", "both")))


def apply(model, p: Params, ctx):
    if is_null(p.depth_m):
        return model

    def update(r):
        return eqx.tree_at(lambda x: (x.defect_depth, x.defect_angle, x.defect_width), r,
                           (r.defect_depth + p.depth_m, r.defect_angle * 0 + p.angle_rad,
                            r.defect_width * 0 + p.width_rad))
    return with_races(model, p.bearing, update, ctx, "outer_race_defect")
