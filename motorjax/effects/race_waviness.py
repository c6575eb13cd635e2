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
from dataclasses import dataclass, field

import equinox as eqx

from motorjax.config import _spec
from motorjax.effects import is_null
from motorjax.effects.races import with_races


@dataclass(frozen=True)
class Params:
    amplitude_m: float = field(default=0.0, metadata=_spec(0.0, 1e-5))
    waves: int = field(default=8, metadata=_spec(1, 64))
    phase_rad: float = field(default=0.0, metadata=_spec(-2 * math.pi, 2 * math.pi))
    race: str = field(default="outer", metadata=_spec(choices=("outer", "inner")))
    bearing: str = field(default="both", metadata=_spec(choices=("KT", "KTA", "both")))


def apply(model, p: Params, ctx):
    if is_null(p.amplitude_m):
        return model
    prefix = p.race

    def update(r):
        return eqx.tree_at(lambda x: (getattr(x, f"{prefix}_amplitude"),
                                      getattr(x, f"{prefix}_phase")), r,
                           (getattr(r, f"{prefix}_amplitude") + p.amplitude_m,
                            getattr(r, f"{prefix}_phase") * 0 + p.phase_rad))
    return with_races(model, p.bearing, update, ctx, "race_waviness",
                      **{f"{prefix}_waves": p.waves})
