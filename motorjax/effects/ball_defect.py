"""``ball_defect``: a localized bump on one ball of a bearing.

A ball spins about its own axis relative to the cage at the ball-spin frequency

    BSF = (D_p / 2d) f_r (1 − (d/D_p cos α)²),

which rolling without slip on the contact circles gives as (f_r − f_cage) r_i / r_b.
A bump on its surface meets the inner race and, half a spin later, the outer race, so
the ball's contact force pulses at 2·BSF; the ball travels round with the cage, in and
out of the load zone and along the direction its force acts, which modulates the
pulses at the cage rate FTF and puts sidebands at 2·BSF ± k·FTF (Randall & Antoni,
"Rolling element bearing diagnostics — a tutorial", MSSP 25, 2011, Sec. 2.1; Smith &
Randall, MSSP 64–65, 2015, for how weakly the CWRU ball faults show it). The bump adds
d [b(φ) + b(φ − π)] to ball 0's deflection, b(x) = exp((cos x − 1)/w²) and φ its spin
angle (:class:`~motorjax.bearing.contact.RaceProfile`), w the bump's angular width on
the ball (default 0.1 rad: 0.4 mm on a 6205's 7.9 mm ball). Null: d = 0.
"""

from __future__ import annotations

from typing import ClassVar

import equinox as eqx

from motorjax.effects.base import AbstractEffect
from motorjax.effects.races import BUMP_LADDER, with_races
from motorjax.schema import spec


class BallDefect(AbstractEffect):
    """A bump of ``depth_m`` on one ball of ``bearing`` (module docstring)."""

    name: ClassVar[str] = "ball_defect"
    null_fields: ClassVar[tuple[str, ...]] = ("depth_m",)
    stage: ClassVar[str] = "running"
    ladder: ClassVar[tuple[float, ...]] = BUMP_LADDER
    depth_m: float = eqx.field(default=0.0, metadata=spec(0.0, 2e-5))
    width_rad: float = eqx.field(default=0.1, metadata=spec(1e-3, 1.0))
    bearing: str = eqx.field(default="KT", static=True,
                             metadata=spec(doc="a [[bearings]] name or 'both'"))

    def apply(self, model, ctx):
        if self.is_null():
            return model

        def update(r, bearing):
            circles = bearing.circles()
            spin_ratio = circles.inner_radius / (0.5 * circles.effective_ball_diameter)
            return eqx.tree_at(
                lambda x: (x.ball_defect_depth, x.ball_defect_width, x.spin_ratio), r,
                (r.ball_defect_depth + self.depth_m, r.ball_defect_width * 0 + self.width_rad,
                 r.spin_ratio * 0 + spin_ratio))
        return with_races(model, self.bearing, update, ctx, self.name)
