"""``sensor_mass``: the accelerometer's mass loading the measured structure.

A transducer of mass m at node a adds m to the three translations there; the modes
drop as :func:`motorjax.flexbody.modal.add_point_mass` computes (Rayleigh's quotient
ω̃² = ω²/(1 + m|s_a|²) for an isolated mode; Ewins, Modal Testing, 2000, Sec. 4.2).
A typical IEPE accelerometer weighs 2–10 g (the thesis does not state its sensor).
Null: m = 0.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import equinox as eqx

from motorjax.config import _spec
from motorjax.effects import is_null
from motorjax.flexbody.modal import add_point_mass


@dataclass(frozen=True)
class Params:
    mass_kg: float = field(default=0.0, metadata=_spec(0.0, 0.5))
    node: str = field(default="accelerometer", metadata=_spec())


def apply(model, p: Params, ctx):
    if is_null(p.mass_kg):
        return model
    return eqx.tree_at(lambda m: m.housing, model,
                       add_point_mass(model.housing, p.node, p.mass_kg))
