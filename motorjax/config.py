"""The motor's configuration: frozen dataclasses in SI units, one per TOML section.

Every key of a config file maps to one dataclass field. A field's unit is either SI
or spelled in the key name (``clearance_m``, ``frequency_hz``); its admissible range
is a :func:`motorjax.schema.spec` in the field's metadata. Reading, merging the
``base`` chain and validation are :mod:`motorjax.schema`'s; the one loader that
assembles a whole config with its effects and fit settings is
:func:`motorjax.load.load_config`.

Example:
    >>> from motorjax.load import load_config
    >>> cfg = load_config(default_config_path())
    >>> cfg.bearing("KT").n_balls
    8
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from motorjax.schema import Builder, ConfigError, build, positive, spec, validate


@dataclass(frozen=True)
class BearingConfig:
    """One ``[[bearings]]`` table: a deep-groove ball bearing at its position on the
    shaft, its geometry and material (the Atlas: SKF 6202, thesis Table 4.1). Its
    ``name`` is the position's ("KT", "DE"): the housing's seat node is ``<name> seat``
    and effects name the bearing by it."""

    name: str = field(metadata=spec(doc="the position's name; its seat node is '<name> seat'"))
    z_m: float = field(metadata=spec(doc="axial station on the shaft (model frame)"))
    inner_groove_radius_m: float = positive("inner raceway radius")
    inner_groove_curvature_radius_m: float = positive("inner groove curvature radius")
    outer_groove_radius_m: float = positive("outer raceway radius")
    outer_groove_curvature_radius_m: float = positive("outer groove curvature radius")
    ball_radius_m: float = positive("ball radius")
    n_balls: int = field(metadata=spec(3, 64))
    youngs_modulus_pa: float = positive()
    poisson_ratio: float = field(metadata=spec(0.0, 0.5, hi_open=True))
    contact_angle_rad: float = field(metadata=spec(0.0, math.pi / 4))
    clearance_m: float = field(metadata=spec(0.0, 1e-4))
    axial_preload_n: float = field(metadata=spec(0.0, 1e4, doc="0: free bearing, gap = clearance"))
    geometry: str = field(metadata=spec(choices=("contact_circles", "nominal")))
    model: str = field(metadata=spec(choices=("hertz", "bushing")))
    smoothing_width_m: float = positive("width of the smooth positive part")
    damping_time_s: float = field(metadata=spec(0.0, 1e-3))


@dataclass(frozen=True)
class RigidPartConfig:
    """A rigid part on the shaft, inertia about its own centre of mass."""

    mass_kg: float = positive()
    diametral_inertia_kg_m2: float = positive()
    polar_inertia_kg_m2: float = positive()
    z_m: float = field(metadata=spec())


@dataclass(frozen=True)
class UnbalanceConfig:
    """Unbalance as a point mass on the flywheel: force m·r·Ω² at the flywheel."""

    mass_kg: float = field(metadata=spec(0.0, 0.1))
    radius_m: float = field(metadata=spec(0.0, 0.5))
    phase_rad: float = field(metadata=spec(-2 * math.pi, 2 * math.pi))



@dataclass(frozen=True)
class HousingModeConfig:
    """One assumed elastic mode of the housing (replaced by the FE flexbody later).

    ``kind = "ring"``: in-plane inextensional mode of order ``order`` of the stator
    ring, radial shape cos(n(θ−θ0)) and tangential sin(n(θ−θ0))/n; the bearing seats
    do not move. ``kind = "seat"``: the named cover's bearing seat translates along
    ``angle_rad`` with unit amplitude and the stator nodes follow with
    ``ring_participation``.
    """

    name: str = field(metadata=spec())
    kind: str = field(metadata=spec(choices=("ring", "seat")))
    frequency_hz: float = field(metadata=spec(1.0, 20000.0))
    damping_ratio: float = field(metadata=spec(0.0, 1.0, lo_open=True, hi_open=True))
    modal_mass_kg: float = positive()
    angle_rad: float = field(metadata=spec(-2 * math.pi, 2 * math.pi))
    order: int = field(metadata=spec(0, 12))
    part: str = field(metadata=spec(choices=("none", "KT", "KTA")))
    ring_participation: float = field(metadata=spec(-1.0, 1.0))


@dataclass(frozen=True)
class HousingConfig:
    """Covers + stator as a free-free modal body on soft suspension springs.

    ``model = "fe"``: the welded FE assembly of ``[flexbody]`` (the default; nodes,
    mass and inertia come from the FE model, and the config's accelerometer angle must
    match the FE accelerometer node). ``model = "modes"``: the assumed rigid body
    (mass, inertias, CG) and the ``modes`` table below.
    """

    model: str = field(metadata=spec(choices=("fe", "modes")))
    mass_kg: float = positive()
    inertia_xx_kg_m2: float = positive()
    inertia_yy_kg_m2: float = positive()
    inertia_zz_kg_m2: float = positive()
    cg_z_m: float = field(metadata=spec())
    stator_z_m: float = field(metadata=spec())
    armature_radius_m: float = positive()
    n_armatures: int = field(metadata=spec(1, 48))
    stator_outer_radius_m: float = positive()
    accelerometer_angle_rad: float = field(metadata=spec(-2 * math.pi, 2 * math.pi))
    accelerometer_direction: str = field(metadata=spec(
        choices=("radial", "tangential", "x", "y", "z")))
    suspension_hz: float = positive()
    suspension_damping_ratio: float = field(metadata=spec(0.0, 1.0, lo_open=True))
    modes: tuple[HousingModeConfig, ...] = ()


@dataclass(frozen=True)
class EMOrderConfig:
    """One electromagnetic force order (:mod:`motorjax.excitation`): its frequency, a
    shaft order or a multiple of the supply frequency; its direction; its amplitude per
    armature centre; random phases (the thesis) or a forward force wave of
    ``wave_order`` lobes. Its amplitude is the parameter ``<name>_n``."""

    name: str = field(metadata=spec(doc="a lower-case identifier: the parameter <name>_n"))
    direction: str = field(metadata=spec(choices=("tangential", "radial")))
    amplitude_n: float = field(metadata=spec(0.0, 1e3))
    shaft_order: float = field(default=0.0, metadata=spec(0.0, 200.0))
    supply_multiple: float = field(default=0.0, metadata=spec(0.0, 200.0))
    phases: str = field(default="random", metadata=spec(choices=("random", "wave")))
    wave_order: int = field(default=0, metadata=spec(0, 96))


@dataclass(frozen=True)
class ExcitationConfig:
    """Electromagnetic harmonic forces per armature centre (thesis Section 4.3.1)."""

    orders: tuple[EMOrderConfig, ...]
    phase_seed: int = field(metadata=spec(0, 2**31 - 1))
    # the supply (line) frequency of orders given as its multiples; 0: none given
    supply_hz: float = field(default=0.0, metadata=spec(0.0, 1e4))
    # 1σ of the per-armature amplitude factors (manufacturing scatter); 0: uniform
    amplitude_scatter: float = field(default=0.0, metadata=spec(0.0, 0.3))


OLD_EXCITATION_KEYS = ("tangential_6x_n", "tangential_12x_n", "tangential_18x_n",
                       "radial_8x_n", "radial_16x_n")


def excitation_from_table(table, file: str) -> ExcitationConfig:
    """The ``[excitation]`` table with its ``[[excitation.orders]]``; the fixed amplitude
    keys of the first schema are refused with the tables to write instead."""
    if not isinstance(table, dict):
        raise ConfigError(f"{file}: key 'excitation' must be a table")
    old = [k for k in table if k in OLD_EXCITATION_KEYS]
    if old:
        example = old[0][:-2]
        direction, order = example.split("_")
        raise ConfigError(
            f"{file}: key 'excitation.{old[0]}': fixed order keys are gone; write one "
            f"[[excitation.orders]] table per order, e.g. name = \"{example}\", direction = "
            f"\"{direction}\", shaft_order = {order[:-1]}, amplitude_n = {table[old[0]]!r}")
    cfg = build(ExcitationConfig, table, "excitation", file)
    names = [o.name for o in cfg.orders]
    for i, o in enumerate(cfg.orders):
        key = f"excitation.orders[{i}]"
        if not ORDER_NAME.fullmatch(o.name):
            raise ConfigError(f"{file}: key '{key}.name': expected a lower-case identifier "
                              f"(letters, digits, _), got {o.name!r}")
        if names.count(o.name) > 1:
            raise ConfigError(f"{file}: key '{key}.name': {o.name!r} names two orders")
        if (o.shaft_order > 0) == (o.supply_multiple > 0):
            raise ConfigError(f"{file}: key '{key}': give its frequency as shaft_order or "
                              f"as supply_multiple (one of them, > 0)")
        if o.supply_multiple > 0 and cfg.supply_hz <= 0:
            raise ConfigError(f"{file}: key '{key}.supply_multiple': needs "
                              "excitation.supply_hz, the supply frequency [Hz]")
        if (o.phases == "wave") != (o.wave_order > 0):
            raise ConfigError(f"{file}: key '{key}': phases = \"wave\" takes a wave_order "
                              "> 0 (its lobes), random phases none")
    return cfg


ORDER_NAME = re.compile(r"[a-z][a-z0-9_]*")


@dataclass(frozen=True)
class SimulationConfig:
    """Time integration and record settings of a steady-state run."""

    step_hz: float = field(metadata=spec(1e3, 1e7))
    output_decimation: int = field(metadata=spec(1, 64))
    settle_s: float = field(metadata=spec(0.0, 10.0))
    ramp_s: float = field(metadata=spec(0.0, 10.0))
    record_s: float = field(metadata=spec(0.01, 100.0, doc="1 s or more for spectra"))
    band_hz: float = positive("upper frequency of reported spectra")
    gravity_m_s2: float = field(metadata=spec(0.0, 100.0))


@dataclass(frozen=True)
class FlexbodyConfig:
    """The FE-based parametric housing: reduced models and their material moduli.

    ``reduced_model_dir`` holds ``<part>.npz`` (``python -m motorjax.flexbody.build``);
    densities come from those files (set by the part masses). Paths are relative to
    the config file that sets them.
    """

    reduced_model_dir: str = field(metadata=spec())
    kt_modulus_pa: float = positive()
    kta_modulus_pa: float = positive()
    kt_skirt_modulus_pa: float = positive()
    kta_skirt_modulus_pa: float = positive()
    steel_modulus_pa: float = positive()
    armature_modulus_pa: float = positive()
    lamination_shear_modulus_pa: float = positive("the stack's transverse shear modulus G_t")
    screw_modulus_pa: float = positive()
    damping_ratio: float = field(metadata=spec(0.0, 1.0, lo_open=True, hi_open=True))
    n_modes: int = field(metadata=spec(1, 200))
    # the left-out modes' static compliance at the bearing seats, in series with the
    # contacts (MotorModel.bearing_forces); off: the seats move with the kept modes only
    seat_compliance: bool = field(default=False, metadata=spec())
    # log-normal scatter of the elastic modes' damping ratios: ζ_i = ζ·exp(σ z_i), z
    # standard normal from damping_seed (median ζ, mean ζ·exp(σ²/2)); 0: uniform ζ
    damping_scatter: float = field(default=0.0, metadata=spec(0.0, 1.0))
    damping_seed: int = field(default=0, metadata=spec(0, 2**31 - 1))
    # the parts' densities come from their weighed masses; these factors move them within
    # the weighing's uncertainty (a truth config's nuisance parameters); 1: as reduced
    kt_density_scale: float = field(default=1.0, metadata=spec(0.8, 1.2))
    kta_density_scale: float = field(default=1.0, metadata=spec(0.8, 1.2))
    stator_density_scale: float = field(default=1.0, metadata=spec(0.8, 1.2))


@dataclass(frozen=True)
class MotorConfig:
    """The whole motor: one validated, SI-unit description."""

    bearings: tuple[BearingConfig, ...]
    rotor: RigidPartConfig
    flywheel: RigidPartConfig
    unbalance: UnbalanceConfig
    housing: HousingConfig
    excitation: ExcitationConfig
    simulation: SimulationConfig
    flexbody: FlexbodyConfig
    # candidate effects switched on: name → its parameter dataclass (motorjax.effects);
    # absent = off. TOML: [effects.outer_race_defect] depth_m = 2e-6
    effects: dict = field(default_factory=dict)
    # the updating job's settings (motorjax.fit.settings.FitSettings); None: defaults
    fit: Any = None
    source: str = ""

    def replace(self, section: str, **changes) -> "MotorConfig":
        """Return a copy with fields of one section replaced (re-validated); for
        ``"bearings"`` the fields of every bearing."""
        if section == "bearings":
            new = tuple(dataclasses.replace(b, **changes) for b in self.bearings)
            for i, b in enumerate(new):
                validate(b, f"bearings[{i}]", self.source or "<replace>")
            return dataclasses.replace(self, bearings=new)
        sec = getattr(self, section)
        new = dataclasses.replace(sec, **changes)
        validate(new, section, self.source or "<replace>")
        return dataclasses.replace(self, **{section: new})

    def bearing(self, name: str) -> BearingConfig:
        """The bearing at position ``name``."""
        for b in self.bearings:
            if b.name == name:
                return b
        raise ConfigError(f"{self.source}: no bearing named {name!r}; the config's "
                          f"[[bearings]]: {[b.name for b in self.bearings]}")

    def without_effects(self) -> "MotorConfig":
        """The base model: the same config with every effect off."""
        return dataclasses.replace(self, effects={})


def default_config_path() -> Path:
    """Path of the embedded default Atlas config (``configs/atlas.toml``)."""
    here = Path(__file__).resolve().parent
    for candidate in (here / "configs" / "atlas.toml", here.parent / "configs" / "atlas.toml"):
        if candidate.exists():
            return candidate
    raise FileNotFoundError("the embedded configs/atlas.toml is missing from the install")


N_BEARINGS = 2           # the rigid rotor runs in two bearings (motorjax.motor)


def bearings_from_table(value, file: str) -> tuple[BearingConfig, ...]:
    """The ``[[bearings]]`` tables: one per position, two, of distinct names."""
    if not isinstance(value, list):
        raise ConfigError(f"{file}: key 'bearings' must be an array of tables "
                          "([[bearings]], one per position)")
    out = tuple(build(BearingConfig, v, f"bearings[{i}]", file) for i, v in enumerate(value))
    if len(out) != N_BEARINGS:
        raise ConfigError(f"{file}: key 'bearings': the rotor runs in {N_BEARINGS} bearings, "
                          f"the config gives {len(out)}")
    names = [b.name for b in out]
    if len(set(names)) != len(names) or "both" in names:
        raise ConfigError(f"{file}: key 'bearings': names {names} must differ (and not be "
                          "'both', which effects use for every bearing)")
    return out


OLD_SECTIONS = {
    "bearing": "the one [bearing] table is gone: write one [[bearings]] table per position, "
               "each with its name, z_m (its axial station) and the fields of [bearing]",
    "shaft": "the [shaft] table is gone: each [[bearings]] table gives its own z_m",
}


def motor_config(table: dict, file: str, builders: dict[str, Builder]) -> MotorConfig:
    """A :class:`MotorConfig` from a merged TOML table (:func:`motorjax.schema.read_toml`).

    ``builders`` builds the ``effects`` and ``fit`` tables, which belong to upper
    layers; :func:`motorjax.load.load_config` passes them. Sections of the first schema
    are refused with what to write instead.
    """
    for key, message in OLD_SECTIONS.items():
        if key in table:
            raise ConfigError(f"{file}: key '{key}': {message}")
    cfg = build(MotorConfig, table, "", file, {"excitation": excitation_from_table,
                                               "bearings": bearings_from_table, **builders})
    return dataclasses.replace(cfg, source=str(file))
