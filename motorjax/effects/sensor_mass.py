"""``sensor_mass``: the accelerometer's mass loading the measured structure.

A transducer of mass m at node a adds m to the three translations there; the modes
drop as :func:`motorjax.flexbody.modal.add_point_mass` computes (Rayleigh's quotient
ω̃² = ω²/(1 + m|s_a|²) for an isolated mode; Ewins, Modal Testing, 2000, Sec. 4.2).
A typical IEPE accelerometer weighs 2–10 g (the thesis does not state its sensor).
Null: m = 0.
"""

from __future__ import annotations

from typing import ClassVar

import equinox as eqx

from motorjax.effects.base import AbstractEffect
from motorjax.flexbody.modal import add_point_mass
from motorjax.flexbody.nodes import ACCELEROMETER
from motorjax.schema import spec


class SensorMass(AbstractEffect):
    """An accelerometer of ``mass_kg`` at housing node ``node`` (module docstring)."""

    name: ClassVar[str] = "sensor_mass"
    null_fields: ClassVar[tuple[str, ...]] = ("mass_kg",)
    stage: ClassVar[str] = "components"
    mass_kg: float = eqx.field(default=0.0, metadata=spec(0.0, 0.5))
    node: str = eqx.field(default=ACCELEROMETER, static=True, metadata=spec())

    def apply(self, model, ctx):
        if self.is_null():
            return model
        return eqx.tree_at(lambda m: m.housing, model,
                           add_point_mass(model.housing, self.node, self.mass_kg))

