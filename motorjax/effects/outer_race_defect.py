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
from typing import ClassVar

import equinox as eqx

from motorjax.effects.base import AbstractEffect
from motorjax.effects.races import BUMP_LADDER, add_bump, with_races
from motorjax.schema import spec


class OuterRaceDefect(AbstractEffect):
    """A bump of ``depth_m`` on the outer race of ``bearing`` (module docstring)."""

    name: ClassVar[str] = "outer_race_defect"
    null_fields: ClassVar[tuple[str, ...]] = ("depth_m",)
    structural: ClassVar[bool] = False
    ladder: ClassVar[tuple[float, ...]] = BUMP_LADDER
    depth_m: float = eqx.field(default=0.0, metadata=spec(0.0, 2e-5))
    angle_rad: float = eqx.field(default=-math.pi / 2, metadata=spec(-2 * math.pi, 2 * math.pi))
    width_rad: float = eqx.field(default=0.05, metadata=spec(1e-3, 1.0))
    bearing: str = eqx.field(default="KT", static=True,
                             metadata=spec(doc="a [[bearings]] name or 'both'"))

    def apply(self, model, ctx):
        if self.is_null():
            return model

        def update(r, _bearing):
            return add_bump(r, ("defect_depth", "defect_angle", "defect_width"),
                            self.depth_m, self.angle_rad, self.width_rad)
        return with_races(model, self.bearing, update, ctx, self.name)
