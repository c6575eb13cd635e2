"""The contract of a candidate effect, and what every effect shares.

An effect is an :class:`AbstractEffect`: an equinox module whose fields are its
parameters (SI, units in the names, each with a :func:`motorjax.schema.spec` of its
admissible range, defaults = the null value at which the effect vanishes exactly) and
whose :meth:`~AbstractEffect.apply` returns the motor with the effect added. Numeric
fields are the ones a fit may free; string and integer fields are static structure
(which bearing, how many waves).
"""

from __future__ import annotations

import abc
import dataclasses
from typing import ClassVar
from dataclasses import dataclass

import equinox as eqx
import numpy as np


@dataclass(frozen=True)
class EffectContext:
    """What effects may need beyond the model: the config, the FE housing (or None
    for the assumed modal housing) and the housing's node positions (n, 3) [m]."""

    cfg: object
    fe: object
    positions: np.ndarray


class AbstractEffect(eqx.Module):
    """One candidate effect (module docstring).

    Subclasses set the class variables ``name`` (the fixed contract name, e.g.
    ``"outer_race_defect"``), ``null_fields`` (the fields that are all zero exactly
    when the effect is off) and ``stage`` (the first test that sees it, one of
    :data:`FIT_STAGES`, and so the updating job's stage that fits it), and implement
    :meth:`apply`; ``ladder``
    (optional): values of its one null field [SI] at which the diagnosis evaluates the
    cost when the first-order screen is blind to it (a signature whose power grows as
    the field squared: :func:`motorjax.diagnose.profile.ladder_profile`). An effect
    with a ``bearing`` field names one of the config's ``[[bearings]]`` there, or
    :data:`BOTH` unless ``single_bearing``.
    """

    name: eqx.AbstractClassVar[str]
    null_fields: eqx.AbstractClassVar[tuple[str, ...]]
    stage: eqx.AbstractClassVar[str]
    single_bearing: ClassVar[bool] = False
    ladder: ClassVar[tuple[float, ...]] = ()

    @abc.abstractmethod
    def apply(self, model, ctx: EffectContext):
        """The MotorModel with this effect added; ``model`` itself when it is null."""

    def is_null(self) -> bool:
        """True when every null field is a concrete zero (see :func:`is_null`)."""
        return is_null(*(getattr(self, f) for f in self.null_fields))


FIT_STAGES = ("components", "assembly", "running")
"""The updating job's stages in order, each named by the test it fits: the parts' hammer
FRFs, the assembled housing's FRFs, the running motor's spectra. An effect's ``stage``
is the first of them that sees it; one before ``"running"`` changes the housing's
structure (a structural effect), and every later test sees it too."""


def numeric_fields(effect) -> tuple[str, ...]:
    """Names of the float fields of an effect (class or instance): the ones a fit may
    free (:mod:`motorjax.parameters`)."""
    return tuple(f.name for f in dataclasses.fields(effect) if f.type in (float, "float"))


def is_null(*values) -> bool:
    """True when every value is a concrete zero (then an effect returns the model
    untouched, bit for bit); traced values (a fit) always take the full path."""
    return all(isinstance(v, (int, float)) and v == 0.0 for v in values)


BOTH = "both"
"""An effect's ``bearing`` for every bearing; otherwise it names one ``[[bearings]]``."""


def bearing_index(which: str, names: tuple[str, ...]) -> tuple[int, ...]:
    """Bearings an effect acts on (indices into MotorModel.bearings, whose positions are
    ``names``): one by its name, or every one for "both"."""
    return tuple(range(len(names))) if which == BOTH else (names.index(which),)
