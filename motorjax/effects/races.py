"""Shared by the race and ball effects (``outer_race_defect``, ``inner_race_defect``,
``ball_defect``, ``race_waviness``): give the chosen bearings a
:class:`~motorjax.bearing.contact.RaceProfile` (both bearings get one, zero where the
effect does not act, so that they stay one vmapped batch)."""

from __future__ import annotations

import dataclasses
import math
from typing import ClassVar

import equinox as eqx

from motorjax.bearing.contact import HertzBearing, round_races
from motorjax.effects.base import AbstractEffect, bearing_index
from motorjax.schema import ConfigError, spec


def with_races(model, which: str, update, ctx, effect: str, **waves):
    """Apply ``update(profile, bearing) -> profile`` to the race profiles of bearings
    ``which``; ``waves`` (outer_waves / inner_waves) sets the waviness orders on both
    bearings."""
    bearings = list(model.bearings)
    for i, b in enumerate(bearings):
        if not isinstance(b, HertzBearing):
            raise ConfigError(f"{ctx.cfg.source}: effects.{effect} needs Hertz bearings "
                              "(bearing.model = \"hertz\")")
        profile = dataclasses.replace(b.races or round_races(), **waves)
        if i in bearing_index(which, model.bearing_names):
            profile = update(profile, b)
        bearings[i] = eqx.tree_at(lambda x: x.races, b, profile, is_leaf=lambda x: x is None)
    return eqx.tree_at(lambda m: m.bearings, model, tuple(bearings))


# a bump's depths the diagnosis tries (AbstractEffect.ladder): the thesis' bumps of 1 and
# 2 um (Section 5.3) and beyond either end. The lines of a bump's impacts grow as its
# depth squared, so the screen at depth 0 is blind to them
BUMP_LADDER = (0.25e-6, 1e-6, 2e-6, 5e-6)


def add_bump(profile, fields: tuple[str, str, str], depth, angle, width):
    """``profile`` with ``depth`` added to its bump's depth field and the bump's angle and
    width set: ``fields`` names the (depth, angle, width) fields of one bump (the outer
    race's or the inner race's, :class:`~motorjax.bearing.contact.RaceProfile`)."""
    def get(x):
        return tuple(getattr(x, f) for f in fields)
    d, a, w = get(profile)
    return eqx.tree_at(get, profile, (d + depth, a * 0 + angle, w * 0 + width))


class AbstractRaceBump(AbstractEffect):
    """A bump of ``depth_m`` on one race of ``bearing``, at ``angle_rad`` on the ring, of
    angular width ``width_rad`` (:func:`add_bump`); ``race_fields`` names the race's
    (depth, angle, width) fields of :class:`~motorjax.bearing.contact.RaceProfile`.
    Null: depth 0."""

    race_fields: eqx.AbstractClassVar[tuple[str, str, str]]
    null_fields: ClassVar[tuple[str, ...]] = ("depth_m",)
    stage: ClassVar[str] = "running"
    ladder: ClassVar[tuple[float, ...]] = BUMP_LADDER
    depth_m: float = eqx.field(default=0.0, metadata=spec(0.0, 2e-5))
    angle_rad: float = eqx.field(default=0.0, metadata=spec(-2 * math.pi, 2 * math.pi))
    width_rad: float = eqx.field(default=0.05, metadata=spec(1e-3, 1.0))
    bearing: str = eqx.field(default="KT", static=True,
                             metadata=spec(doc="a [[bearings]] name or 'both'"))

    def apply(self, model, ctx):
        if self.is_null():
            return model

        def update(r, _bearing):
            return add_bump(r, self.race_fields, self.depth_m, self.angle_rad, self.width_rad)
        return with_races(model, self.bearing, update, ctx, self.name)
