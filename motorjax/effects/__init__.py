"""Candidate effects: physics the base model leaves out, each off at its null value.

Each effect is a module with a ``Params`` dataclass (SI fields, units in the names,
defaults = the null value at which the effect vanishes exactly) and
``apply(model, params, ctx) -> MotorModel``. A config switches one on with a table::

    [effects.outer_race_defect]
    depth_m = 2e-6

Effects are applied in the order of :data:`NAMES`: those that rebuild the housing
(joint compliance from the FE moduli, sensor mass, lamination damping) first, then
the bearing and force effects, so that later effects see the final housing.
"""

from __future__ import annotations

import dataclasses
import importlib
from dataclasses import dataclass

import numpy as np

NAMES = ("joint_compliance", "sensor_mass", "lamination_damping", "contact_angle",
         "outer_race_defect", "race_waviness", "misalignment", "rotor_em_forces")


@dataclass(frozen=True)
class EffectContext:
    """What effects may need beyond the model: the config, the FE housing (or None
    for the assumed modal housing) and the housing's node positions (n, 3) [m]."""

    cfg: object
    fe: object
    positions: np.ndarray


def effect_module(name: str, where: str = ""):
    """The module of effect ``name``; an error naming the known effects otherwise."""
    from motorjax.config import ConfigError

    if name not in NAMES:
        raise ConfigError(f"{where}: unknown effect '{name}'; expected one of {list(NAMES)}")
    return importlib.import_module(f"motorjax.effects.{name}")


def apply_effects(model, cfg, ctx: EffectContext):
    """Apply every effect switched on in ``cfg.effects`` (order: :data:`NAMES`)."""
    for name in NAMES:
        if name in cfg.effects:
            model = effect_module(name).apply(model, cfg.effects[name], ctx)
    return model


STRUCTURAL = ("joint_compliance", "sensor_mass", "lamination_damping")
"""Effects that change the housing structure (and so the parts' hammer FRFs too)."""


def part_moduli(effects: dict, materials: tuple, modulus):
    """A lone structure's moduli under ``effects["joint_compliance"]`` if on (assembly only).

    ``effects``: name → Params, as ``cfg.effects`` (fields may be traced values)."""
    if "joint_compliance" not in effects:
        return modulus
    from motorjax.effects.joint_compliance import soften_joints
    return soften_joints(materials, modulus, effects["joint_compliance"])


def on_structure(body, effects: dict, response_node: str):
    """A free-free structure's ModalBody under the structural ``effects``: the
    lamination damping where it has armatures, the sensor mass at the response node
    (a hammer test's accelerometer sits where the response is measured)."""
    from motorjax.effects.lamination_damping import damp_axial_modes
    from motorjax.flexbody.modal import add_point_mass

    arm = tuple(i for i, n in enumerate(body.node_names) if n.startswith("armature "))
    if "lamination_damping" in effects and arm:
        body = damp_axial_modes(body, arm, effects["lamination_damping"].loss_factor)
    if "sensor_mass" in effects and not is_null(effects["sensor_mass"].mass_kg):
        body = add_point_mass(body, response_node, effects["sensor_mass"].mass_kg)
    return body


def numeric_fields(params) -> tuple[str, ...]:
    """Names of the float fields of an effect's ``Params`` (class or instance): the
    ones a fit may free (:mod:`motorjax.fit.params`)."""
    return tuple(f.name for f in dataclasses.fields(params) if f.type in (float, "float"))


def is_null(*values) -> bool:
    """True when every value is a concrete zero (then an effect returns the model
    untouched, bit for bit); traced values (a fit) always take the full path."""
    return all(isinstance(v, (int, float)) and v == 0.0 for v in values)


def bearing_index(which: str) -> tuple[int, ...]:
    """Bearings an effect acts on: "KTA" → (0,), "KT" → (1,), "both" → (0, 1)."""
    return {"KTA": (0,), "KT": (1,), "both": (0, 1)}[which]
