"""``race_waviness``: distributed waviness of a raceway.

Manufacturing leaves a race slightly out of round: n waves of amplitude a. On the
outer race (fixed) the balls meet the waves at n·FTF, giving lines at multiples of
the ball-pass frequency when n is a multiple of the ball count (N = 8 for the 6202)
and a varying stiffness otherwise; on the inner race the waves turn with the shaft
(Wardle, Proc. IMechE C 202, 1988; Harsha, Mech. Mach. Theory 41, 2006). The profile
adds a cos(n θ + φ) (outer) or a cos(n (θ − ψ) + φ) (inner, ψ the shaft angle) to each
ball's deflection. Typical amplitudes: 0.1–1 µm. Null: a = 0.
"""

from __future__ import annotations

import math
from typing import ClassVar

import equinox as eqx

from motorjax.effects.base import AbstractEffect
from motorjax.effects.races import with_races
from motorjax.schema import spec


class RaceWaviness(AbstractEffect):
    """``waves`` waves of ``amplitude_m`` on the ``race`` of ``bearing`` (module docstring)."""

    name: ClassVar[str] = "race_waviness"
    null_fields: ClassVar[tuple[str, ...]] = ("amplitude_m",)
    stage: ClassVar[str] = "running"
    amplitude_m: float = eqx.field(default=0.0, metadata=spec(0.0, 1e-5))
    waves: int = eqx.field(default=8, static=True, metadata=spec(1, 64))
    phase_rad: float = eqx.field(default=0.0, metadata=spec(-2 * math.pi, 2 * math.pi))
    race: str = eqx.field(default="outer", static=True, metadata=spec(choices=("outer", "inner")))
    bearing: str = eqx.field(default="both", static=True,
                             metadata=spec(doc="a [[bearings]] name or 'both'"))

    def apply(self, model, ctx):
        if self.is_null():
            return model
        prefix = self.race

        def update(r, _bearing):
            return eqx.tree_at(lambda x: (getattr(x, f"{prefix}_amplitude"),
                                          getattr(x, f"{prefix}_phase")), r,
                               (getattr(r, f"{prefix}_amplitude") + self.amplitude_m,
                                getattr(r, f"{prefix}_phase") * 0 + self.phase_rad))
        return with_races(model, self.bearing, update, ctx, self.name,
                          **{f"{prefix}_waves": self.waves})
