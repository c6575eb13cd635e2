"""Model construction: a loaded config → a :class:`~motorjax.motor.MotorModel`.

Kept apart from the module that defines the model, so that the model and the
simulations know nothing of configs. :func:`motor_from_config` checks that the FE
housing's nodes sit where the config says, builds the bearings (the linearised
bushing M2 by :func:`with_bushing_bearings`), applies the config's effects and
refuses a step the RK4 path cannot resolve.

Example:
    >>> from motorjax.load import load_config
    >>> from motorjax.config import default_config_path
    >>> model = motor_from_config(load_config(default_config_path()))
    >>> model.n_modes
    66
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from motorjax.bearing.bushing import linearise_bearing
from motorjax.bearing.contact import hertz_bearing_from_config
from motorjax.config import MotorConfig
from motorjax.effects import EffectContext, apply_effects
from motorjax.excitation import em_forcing_from_config
from motorjax.flexbody.housing import fe_housing
from motorjax.flexbody.modal import housing_from_config, housing_node_positions
from motorjax.flexbody.nodes import ACCELEROMETER, armature_node, is_armature, is_seat, seat_node
from motorjax.motor import MotorModel, SimSettings
from motorjax.rotor import rotor_from_config
from motorjax.schema import ConfigError
from motorjax.simulate import static_equilibrium


def sensor_direction(direction: str, position) -> np.ndarray:
    """(3,) unit vector of a sensing ``direction`` at a node ``position`` [m]: a global
    axis, or radial / tangential at the node's angle θ = atan2(y, x) about the shaft."""
    th = np.arctan2(position[1], position[0])
    vectors = {"radial": [np.cos(th), np.sin(th), 0.0],
               "tangential": [-np.sin(th), np.cos(th), 0.0],
               "x": [1.0, 0.0, 0.0], "y": [0.0, 1.0, 0.0], "z": [0.0, 0.0, 1.0]}
    return np.asarray(vectors[direction], dtype=np.float64)


def _check_layout(cfg: MotorConfig, names, positions) -> None:
    """The housing's nodes must sit where the config's bearings and sensors say."""
    for i, b in enumerate(cfg.bearings):
        node = seat_node(b.name)
        if node not in names:
            raise ConfigError(f"{cfg.source}: bearings[{i}] {b.name!r} needs the housing node "
                              f"{node!r}; the housing's seats: "
                              f"{[n for n in names if is_seat(n)]}")
        z = positions[names.index(node)][2]
        if abs(b.z_m - z) > 1e-9:
            raise ConfigError(f"{cfg.source}: bearings[{i}].z_m = {b.z_m} m but the "
                              f"housing's {node} is at z = {z:.6g} m")
    for i, s in enumerate(cfg.sensors):
        if s.name not in names:
            raise ConfigError(f"{cfg.source}: sensors[{i}] {s.name!r} is on no housing node; "
                              f"its nodes: {[n for n in names if not is_armature(n)]}")
    if not any(is_armature(n) for n in names):
        raise ConfigError(f"{cfg.source}: the housing has no EM application node "
                          "('armature 0', ...): the EM orders act on none")
    if cfg.is_mesh:
        return
    acc = positions[names.index(ACCELEROMETER)]
    angle = np.arctan2(acc[1], acc[0])
    if abs(np.angle(np.exp(1j * (cfg.housing.accelerometer_angle_rad - angle)))) > 1e-9:
        raise ConfigError(f"{cfg.source}: housing.accelerometer_angle_rad = "
                          f"{cfg.housing.accelerometer_angle_rad} but the FE accelerometer "
                          f"node is at {angle:.6g} rad")
    n_fe = sum(is_armature(n) for n in names)
    if n_fe != cfg.housing.n_armatures:
        raise ConfigError(f"{cfg.source}: housing.n_armatures = {cfg.housing.n_armatures} "
                          f"but the FE housing has {n_fe} armature nodes")


def motor_from_config(cfg: MotorConfig) -> MotorModel:
    """Assemble the :class:`~motorjax.motor.MotorModel` described by a loaded config
    (:func:`motorjax.load.load_config`), its effects applied in the registry's order."""
    if not isinstance(cfg, MotorConfig):
        raise TypeError(f"motor_from_config takes a loaded MotorConfig, got {type(cfg).__name__}"
                        f"; load a file with motorjax.load_config(path) first")
    rotor = rotor_from_config(cfg.rotor, cfg.flywheel, cfg.unbalance)
    fe = None
    if cfg.housing.model in ("fe", "mesh"):
        fe = fe_housing(cfg)
        housing, positions = fe.modal_body(), fe.positions
    else:
        housing = housing_from_config(cfg.housing, cfg.bearings)
        positions = housing_node_positions(cfg.housing, cfg.bearings)[1]
    names = housing.node_names
    _check_layout(cfg, names, positions)
    n_arm = sum(is_armature(n) for n in names)
    arm_nodes = tuple(names.index(armature_node(k)) for k in range(n_arm))
    arm = positions[list(arm_nodes)]
    sim = cfg.simulation
    model = MotorModel(
        rotor=rotor,
        housing=housing,
        bearings=tuple(hertz_bearing_from_config(b) for b in cfg.bearings),
        bearing_z=jnp.asarray([b.z_m for b in cfg.bearings]),
        bearing_names=tuple(b.name for b in cfg.bearings),
        excitation=em_forcing_from_config(cfg.excitation, np.arctan2(arm[:, 1], arm[:, 0])),
        sensor_directions=jnp.asarray(np.stack([
            sensor_direction(s.direction, positions[names.index(s.name)]) for s in cfg.sensors])),
        gravity=jnp.asarray(sim.gravity_m_s2, dtype=jnp.float64),
        seat_nodes=tuple(names.index(seat_node(b.name)) for b in cfg.bearings),
        armature_nodes=arm_nodes,
        sensor_nodes=tuple(names.index(s.name) for s in cfg.sensors),
        sensor_names=tuple(s.name for s in cfg.sensors),
        settings=SimSettings(sim.step_hz, sim.output_decimation, sim.settle_s, sim.ramp_s,
                             sim.record_s, sim.band_hz),
        seat_compliance=cfg.flexbody.seat_compliance,
    )
    if model.seat_compliance and housing.residual_flexibility is None:
        raise ConfigError(f"{cfg.source}: flexbody.seat_compliance = true needs the FE housing "
                          f"with modes left out (housing.model = \"fe\"), which has the "
                          f"residual flexibility; this housing has none")
    bushings = tuple(i for i, b in enumerate(cfg.bearings) if b.model == "bushing")
    if bushings:
        model = with_bushing_bearings(model, bushings)
    model = apply_effects(model, cfg.effects, EffectContext(cfg, fe, positions))
    _check_rk4_stability(cfg, model)
    return model


RK4_STABILITY_LIMIT = 2.0 * np.sqrt(2.0)
"""|ω Δt| below which classical RK4 is stable for an undamped oscillator (its
stability region meets the imaginary axis at ±2√2; Hairer & Wanner, Solving ODEs II)."""


def _check_rk4_stability(cfg, model) -> None:
    """The fixed-step path must resolve the stiffest housing mode (clear error otherwise)."""
    w_max = float(np.max(np.asarray(model.housing.omega)))
    z = w_max / cfg.simulation.step_hz
    if z > RK4_STABILITY_LIMIT:
        raise ConfigError(
            f"{cfg.source}: the highest kept housing mode ({w_max / (2 * np.pi):.0f} Hz) makes "
            f"RK4 at simulation.step_hz = {cfg.simulation.step_hz:g} unstable (omega dt = "
            f"{z:.2f} > {RK4_STABILITY_LIMIT:.2f}): lower flexbody.n_modes or raise step_hz")


def with_bushing_bearings(model: MotorModel, which: tuple[int, ...] = (0, 1)) -> MotorModel:
    """Model M2: the Hertz bearings ``which`` (indices into ``model.bearings``) replaced by
    their linearisations at the static load."""
    y0 = static_equilibrium(model)
    q_r, q_h, _, _ = model.split(y0)
    bearings = list(model.bearings)
    for b in which:
        seat = model.housing.shapes[model.seat_nodes[b], :2]
        delta0 = model.rotor.motion_at(q_r, model.bearing_z[b]) - seat @ q_h
        bearings[b] = linearise_bearing(bearings[b], delta0)
    return eqx.tree_at(lambda m: m.bearings, model, tuple(bearings))
