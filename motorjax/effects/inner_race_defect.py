"""``inner_race_defect``: a localized bump on a bearing's inner race, turning with the
shaft.

Each ball passing the bump is pressed harder, so the contact force pulses at the
ball-pass frequency of the inner race,

    BPFI = N f_r r_o/(r_i + r_o)   (Eqs. 2.8–2.12, from the contact circles),

and as the bump turns with the shaft it passes through the load zone once a revolution:
the pulses are amplitude-modulated at the shaft rate, which puts sidebands at
BPFI ± k f_r (McFadden & Smith, "Model for the vibration produced by a single point
defect in a rolling element bearing", J. Sound Vib. 96, 1984; Randall & Antoni, MSSP 25,
2011, Sec. 2.1). The bump adds d·exp((cos(θ_j − ψ − θ_d) − 1)/w²) to each ball's
deflection (:class:`~motorjax.bearing.contact.RaceProfile`), ψ the shaft angle, θ_d its
angle on the ring, w its angular width (default 0.05 rad: 0.8 mm on the inner contact
circle of a 6205, about a contact ellipse). Null: d = 0.
"""

from __future__ import annotations

from typing import ClassVar


from motorjax.effects.races import AbstractRaceBump


class InnerRaceDefect(AbstractRaceBump):
    """A bump of ``depth_m`` on the inner race of ``bearing`` (module docstring)."""

    name: ClassVar[str] = "inner_race_defect"
    race_fields: ClassVar[tuple[str, str, str]] = ("inner_defect_depth", "inner_defect_angle",
                                                   "inner_defect_width")
