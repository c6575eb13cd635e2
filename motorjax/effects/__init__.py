"""Candidate effects: physics the base model leaves out, each off at its null value.

Each effect is an :class:`~motorjax.effects.base.AbstractEffect` in a module of its
own; its fields are its parameters (SI, units in the names, defaults = the null value
at which the effect vanishes exactly). A config switches one on with a table::

    [effects.outer_race_defect]
    depth_m = 2e-6

================================  ===================================================
module                            role
================================  ===================================================
``base``                          the contract (AbstractEffect), EffectContext, helpers
``joint_compliance``              cover–stator interface compliance (structural)
``sensor_mass``                   accelerometer mass on the measured part (structural)
``lamination_damping``            friction damping of the stator's axial modes (structural)
``contact_angle``                 contact angle and clearance of the contact circles
``outer_race_defect``             localized bump on an outer race
``inner_race_defect``             localized bump on an inner race, turning with the shaft
``ball_defect``                   localized bump on a ball, meeting both races per spin
``race_waviness``                 distributed waviness of a race
``misalignment``                  1X/2X/3X force pair at a bearing
``rotor_em_forces``               EM reaction on the rotor, unbalanced magnetic pull
``races``                         race profiles shared by the race and ball effects
================================  ===================================================

Effects are applied in the order of :data:`NAMES`: those that rebuild the housing
(joint compliance from the FE moduli, sensor mass, lamination damping) first, then
the bearing and force effects, so that later effects see the final housing.
"""

from __future__ import annotations

import dataclasses

from motorjax.effects.ball_defect import BallDefect
from motorjax.effects.base import BOTH, FIT_STAGES, AbstractEffect, EffectContext, bearing_index, \
    is_null, numeric_fields
from motorjax.effects.contact_angle import ContactAngle
from motorjax.effects.joint_compliance import JointCompliance, soften_joints
from motorjax.effects.lamination_damping import LaminationDamping, damp_axial_modes
from motorjax.effects.inner_race_defect import InnerRaceDefect
from motorjax.effects.misalignment import Misalignment
from motorjax.effects.outer_race_defect import OuterRaceDefect
from motorjax.effects.race_waviness import RaceWaviness
from motorjax.effects.rotor_em_forces import RotorEMForces
from motorjax.effects.sensor_mass import SensorMass
from motorjax.flexbody.modal import add_point_mass
from motorjax.flexbody.nodes import is_armature
from motorjax.schema import ConfigError, build, validate

EFFECTS: dict[str, type[AbstractEffect]] = {cls.name: cls for cls in (
    JointCompliance, SensorMass, LaminationDamping, ContactAngle, OuterRaceDefect,
    InnerRaceDefect, BallDefect, RaceWaviness, Misalignment, RotorEMForces)}
"""The registry: effect name → class, in the order effects are applied."""

NAMES = tuple(EFFECTS)

CONTRACT_NAMES = ("contact_angle", "joint_compliance", "lamination_damping",
                  "outer_race_defect", "race_waviness", "misalignment", "rotor_em_forces",
                  "sensor_mass")
"""The effect names fixed by the project's contract (configs, diagnosis.json): each
must be registered; more may be added."""

if not set(CONTRACT_NAMES) <= set(EFFECTS):
    raise ImportError(f"effects registry lacks {sorted(set(CONTRACT_NAMES) - set(EFFECTS))}")

for _cls in EFFECTS.values():
    if _cls.stage not in FIT_STAGES:
        raise ImportError(f"effect {_cls.name}: stage {_cls.stage!r} is not one of {FIT_STAGES}")


def fitted_in(stage: str) -> tuple[str, ...]:
    """The effects the updating stage ``stage`` (one of :data:`FIT_STAGES`) fits: those
    whose ``stage`` it is, in the order of :data:`NAMES`."""
    return tuple(n for n, cls in EFFECTS.items() if cls.stage == stage)


STRUCTURAL = tuple(n for n, cls in EFFECTS.items() if cls.stage != "running")
"""Effects that change the housing structure (so the hammer FRFs too): those first seen
before the running motor."""

__all__ = ["AbstractEffect", "EffectContext", "EFFECTS", "NAMES", "CONTRACT_NAMES",
           "STRUCTURAL", "FIT_STAGES", "fitted_in", "effect_class", "effects_from_table",
           "with_effect", "apply_effects", "part_moduli", "on_structure", "numeric_fields", "is_null", "bearing_index"]


def effect_class(name: str, where: str = "") -> type[AbstractEffect]:
    """The class of effect ``name``; an error naming the known effects otherwise."""
    if name not in EFFECTS:
        raise ConfigError(f"{where}: unknown effect '{name}'; expected one of {list(NAMES)}")
    return EFFECTS[name]


def effects_from_table(table, file: str) -> dict:
    """[effects.NAME] tables → {name: effect} (unknown names and bad values are errors)."""
    if not isinstance(table, dict):
        raise ConfigError(f"{file}: key 'effects' must be a table of [effects.NAME] tables")
    return {name: build(effect_class(name, file), sub, f"effects.{name}", file)
            for name, sub in table.items()}


def candidates_from_table(table, file: str) -> dict:
    """[candidates.NAME] tables → {name: effect at its null}: the fields a candidate of
    the diagnosis is screened and refitted at, other than the ones it fits (its
    ``null_fields``, which a candidate table may not set)."""
    if not isinstance(table, dict):
        raise ConfigError(f"{file}: key 'candidates' must be a table of [candidates.NAME] "
                          "tables")
    out = {}
    for name, sub in table.items():
        cls = effect_class(name, file)
        kept = [k for k in sub if k in (*cls.null_fields, "bearing", "node")] \
            if isinstance(sub, dict) else []
        if kept:
            raise ConfigError(f"{file}: key 'candidates.{name}.{kept[0]}': the diagnosis "
                              f"fits {list(cls.null_fields)} from the null, at the config's "
                              "monitored bearing and first sensor; set the other fields only")
        out[name] = build(cls, sub, f"candidates.{name}", file)
    return out


def with_effect(cfg, name: str, **params):
    """A copy of config ``cfg`` with effect ``name`` switched on (null values where not
    given; an effect already on keeps its other values). A new effect that sits at one
    bearing or node takes the config's own where not given: its ``measurement.monitored_bearing``
    (the Atlas' KT) and its first ``[[sensors]]`` node; its other fields are its
    ``[candidates.NAME]`` table's where the config has one, else the class defaults."""
    where = cfg.source or "<with_effect>"
    if name in cfg.effects:
        base = cfg.effects[name]
    else:
        cls = effect_class(name, where)
        fields = {f.name: f.default for f in dataclasses.fields(cls)}
        if fields.get("bearing", BOTH) != BOTH:
            params.setdefault("bearing", cfg.measurement.monitored_bearing)
        if "node" in fields:
            params.setdefault("node", cfg.sensors[0].name)
        base = getattr(cfg, "candidates", {}).get(name) or cls()
    new = dataclasses.replace(base, **params)
    validate(new, f"effects.{name}", where)
    return dataclasses.replace(cfg, effects={**cfg.effects, name: new})


def apply_effects(model, effects: dict, ctx: EffectContext, names=NAMES):
    """Apply every effect in ``effects`` (name → effect) whose name is in ``names``,
    in the registry's order."""
    for name in names:
        if name in effects:
            model = effects[name].apply(model, ctx)
    return model


def part_moduli(effects: dict, materials: tuple, modulus):
    """A lone structure's moduli under ``effects["joint_compliance"]`` if on (assembly only).

    ``effects``: name → effect, as ``cfg.effects`` (fields may be traced values)."""
    if "joint_compliance" not in effects:
        return modulus
    return soften_joints(materials, modulus, effects["joint_compliance"])


def on_structure(body, effects: dict, response_node: str):
    """A free-free structure's ModalBody under the structural ``effects``, applied in the
    registry's order (:data:`NAMES`) as on the motor's housing: the sensor mass at the
    response node (a hammer test's accelerometer sits where the response is measured),
    then the lamination damping where the structure has armatures."""
    arm = tuple(i for i, n in enumerate(body.node_names) if is_armature(n))
    for name in NAMES:
        if name not in effects:
            continue
        if name == "sensor_mass" and not is_null(effects[name].mass_kg):
            body = add_point_mass(body, response_node, effects[name].mass_kg)
        elif name == "lamination_damping" and arm:
            body = damp_axial_modes(body, arm, effects[name].loss_factor)
    return body
