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

from motorjax.effects.races import AbstractRaceBump
from motorjax.schema import spec


class OuterRaceDefect(AbstractRaceBump):
    """A bump of ``depth_m`` on the outer race of ``bearing`` (module docstring)."""

    name: ClassVar[str] = "outer_race_defect"
    race_fields: ClassVar[tuple[str, str, str]] = ("defect_depth", "defect_angle", "defect_width")
    angle_rad: float = eqx.field(default=-math.pi / 2,      # the bottom of the race (docstring)
                                 metadata=spec(-2 * math.pi, 2 * math.pi))
