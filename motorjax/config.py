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

from motorjax.part_config import MeshPart, named_tables, parts_from_table
from motorjax.schema import Builder, ConfigError, build, check_value, positive, spec, \
    validate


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
    (mass, inertias, CG) and the ``modes`` table below. A housing reduced from the
    user's mesh is a :class:`MeshHousingConfig` (``model = "mesh"``).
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
    suspension_hz: float = positive()
    suspension_damping_ratio: float = field(metadata=spec(0.0, 1.0, lo_open=True))
    modes: tuple[HousingModeConfig, ...] = ()


@dataclass(frozen=True)
class MeshHousingConfig:
    """A housing reduced from the user's mesh (``model = "mesh"``): its one
    ``[[housing.parts]]`` table (:mod:`motorjax.part_config`), whose reduced model
    ``<flexbody.reduced_model_dir>/<name>.npz`` is both the hammer-tested structure and
    the motor's housing, free-free on soft suspension springs. Its nodes give the
    seats (``<bearing> seat``), the sensors and the EM application nodes
    (``armature 0`` …)."""

    model: str = field(metadata=spec(choices=("mesh",)))
    parts: tuple[MeshPart, ...]
    suspension_hz: float = positive()
    suspension_damping_ratio: float = field(metadata=spec(0.0, 1.0, lo_open=True))

    @property
    def part(self) -> MeshPart:
        return self.parts[0]


def mesh_housing_from_table(value, file: str) -> MeshHousingConfig:
    """``[housing]`` with ``model = "mesh"``: one part (a housing of several meshed parts
    joined at shared interfaces is not built; one mesh of the whole housing is)."""
    cfg = build(MeshHousingConfig, value, "housing", file, {"parts": parts_from_table})
    if len(cfg.parts) != 1:
        raise ConfigError(f"{file}: key 'housing.parts': a mesh housing is one part (the "
                          f"whole housing in one mesh); the config gives "
                          f"{[p.name for p in cfg.parts]}")
    if cfg.part.name in RESERVED_PARTS:
        raise ConfigError(f"{file}: key 'housing.parts[0].name': {cfg.part.name!r} is "
                          f"reserved ({', '.join(RESERVED_PARTS)} name the motor's "
                          "structures); name the part after what it is, e.g. \"frame\"")
    return cfg


RESERVED_PARTS = ("housing", "assembly", "motor")


SENSOR_DIRECTIONS = ("radial", "tangential", "x", "y", "z")


@dataclass(frozen=True)
class SensorConfig:
    """One ``[[sensors]]`` table: an accelerometer on the housing node ``name``, sensing
    along ``direction`` (a global axis, or radial / tangential at the node's angle
    about the shaft axis z)."""

    name: str = field(metadata=spec(doc="the housing node it sits on; the channel's name"))
    direction: str = field(metadata=spec(choices=SENSOR_DIRECTIONS))


def sensors_from_table(value, file: str) -> tuple[SensorConfig, ...]:
    """The ``[[sensors]]`` tables: at least one, of distinct names."""
    if not isinstance(value, list) or not value:
        raise ConfigError(f"{file}: key 'sensors' must be a non-empty array of tables "
                          "([[sensors]], one per accelerometer)")
    return named_tables(value, file, "sensors",
                        lambda v, f, key: build(SensorConfig, v, key, f))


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
    # 1σ [rad] of the per-armature phase errors about the orders' phases; 0: none
    phase_scatter: float = field(default=0.0, metadata=spec(0.0, 1.0))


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
class MeasurementConfig:
    """What the test campaign measures: the speeds (the fit's steady state, the Atlas'
    S1 at 10000 RPM; the held-out steady states; the run-up as start, stop, step) and
    the hammer tests' band (the Atlas': 0–3200 Hz, Section 3.1), and the monitored
    bearing: the [[bearings]] position whose defect lines the diagnosis searches the
    spectra at and whose BPFO alias sets the 2X sideband spacing (the Atlas' KT, the
    thesis' Eq. 2.10 and Fig. 5.4). ``running_records`` says whether the running fit
    compares the set's motor spectra or its motor time records (with their envelope
    from ``envelope_min_hz`` up, and the healthy record's ``background_file``:
    :mod:`motorjax.fit.running_records`)."""

    rpm: float = field(metadata=spec(1.0, 1e6, doc="the fitted steady state [RPM]"))
    monitored_bearing: str = field(metadata=spec(doc="a [[bearings]] name"))
    frf_band_hz: float = field(metadata=spec(100.0, 1e5, doc="hammer FRFs from 100 Hz to it"))
    max_order: int = field(metadata=spec(1, 500, doc="the running fit's orders: 1X to it"))
    heldout_rpm: tuple = ()
    runup_rpm: tuple = ()          # (start, stop, step) [RPM]; () : no run-up
    resonance_bands_hz: tuple = ()  # ((lo, hi), ...) [Hz]: band levels the running fit compares
    running_records: str = field(default="spectrum", metadata=spec(
        choices=("spectrum", "time"), doc="what the running fit compares: the set's motor "
        "spectra, or its motor time records (their spectra and envelope spectra)"))
    envelope_min_hz: float = field(default=0.0, metadata=spec(
        0.0, 1e6, doc="time records: the envelope band's lowest edge [Hz] (> 0 required)"))
    background_file: str = ""      # time records: the healthy record's background (fit --background)

    @property
    def runup_speeds(self) -> tuple[float, ...]:
        """The run-up's speeds [RPM]: start, start + step, …, stop."""
        if not self.runup_rpm:
            return ()
        start, stop, step = self.runup_rpm
        n = int(round((stop - start) / step))
        return tuple(float(start + k * step) for k in range(n + 1))


def measurement_from_table(value, file: str) -> MeasurementConfig:
    """``[measurement]``: ``rpm``, ``heldout_rpm`` (a list), ``runup_rpm`` (start, stop,
    step), every speed > 0, and ``frf_band_hz``."""
    def speeds(key, n=None):
        v = value.get(key, [])
        if not isinstance(v, list) or (n is not None and v and len(v) != n):
            raise ConfigError(f"{file}: key 'measurement.{key}' must be an array of "
                              f"{n or 'some'} speeds [RPM], got {v!r}")
        return tuple(check_value(x, float, spec(0.0, 1e6, lo_open=True),
                                 f"measurement.{key}", file) for x in v)
    if not isinstance(value, dict):
        raise ConfigError(f"{file}: key 'measurement' must be a table")
    lists = ("heldout_rpm", "runup_rpm", "resonance_bands_hz")
    cfg = build(MeasurementConfig, {k: v for k, v in value.items() if k not in lists},
                "measurement", file)
    runup = speeds("runup_rpm", 3)
    if runup and not runup[0] < runup[1]:
        raise ConfigError(f"{file}: key 'measurement.runup_rpm': expected start < stop, got "
                          f"{list(runup)}")
    bands = value.get("resonance_bands_hz", [])
    if not isinstance(bands, list) or not all(
            isinstance(b, list) and len(b) == 2 and all(isinstance(x, (int, float)) for x in b)
            and 0 < b[0] < b[1] for b in bands):
        raise ConfigError(f"{file}: key 'measurement.resonance_bands_hz' must be an array of "
                          f"[lo, hi] pairs [Hz], 0 < lo < hi; got {bands!r}")
    if cfg.running_records == "time" and not cfg.envelope_min_hz > 0:
        raise ConfigError(f"{file}: key 'measurement.envelope_min_hz' must be > 0 [Hz] when "
                          "measurement.running_records = \"time\": the envelope band starts "
                          "there, above the shaft orders")
    return dataclasses.replace(cfg, heldout_rpm=speeds("heldout_rpm"), runup_rpm=runup,
                               resonance_bands_hz=tuple((float(a), float(b)) for a, b in bands))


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
class MeshFlexbodyConfig:
    """``[flexbody]`` of a mesh housing: where its reduced part is and how the motor
    keeps its modes; the moduli are the part's materials' (``[[housing.parts]]``)."""

    reduced_model_dir: str = field(metadata=spec())
    damping_ratio: float = field(metadata=spec(0.0, 1.0, lo_open=True, hi_open=True))
    n_modes: int = field(metadata=spec(1, 200))
    seat_compliance: bool = field(default=False, metadata=spec())
    damping_scatter: float = field(default=0.0, metadata=spec(0.0, 1.0))
    damping_seed: int = field(default=0, metadata=spec(0, 2**31 - 1))


@dataclass(frozen=True)
class MotorConfig:
    """The whole motor: one validated, SI-unit description."""

    bearings: tuple[BearingConfig, ...]
    rotor: RigidPartConfig
    flywheel: RigidPartConfig
    unbalance: UnbalanceConfig
    housing: HousingConfig | MeshHousingConfig
    sensors: tuple[SensorConfig, ...]
    excitation: ExcitationConfig
    measurement: MeasurementConfig
    simulation: SimulationConfig
    flexbody: FlexbodyConfig | MeshFlexbodyConfig
    # candidate effects switched on: name → its parameter dataclass (motorjax.effects);
    # absent = off. TOML: [effects.outer_race_defect] depth_m = 2e-6
    effects: dict = field(default_factory=dict)
    # the diagnosis' candidates as it adds them: name → the effect at its null with the
    # other fields set (motorjax.effects.candidates_from_table). TOML:
    # [candidates.outer_race_defect] width_rad = 0.0076
    candidates: dict = field(default_factory=dict)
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

    @property
    def is_mesh(self) -> bool:
        """True for a housing reduced from the user's mesh (``housing.model = "mesh"``),
        False for the built-in Atlas housing (the lattice FE or the assumed modes)."""
        return self.housing.model == "mesh"

    def bearing(self, name: str) -> BearingConfig:
        """The bearing at position ``name``."""
        for b in self.bearings:
            if b.name == name:
                return b
        raise ConfigError(f"{self.source}: no bearing named {name!r}; the config's "
                          f"[[bearings]]: {[b.name for b in self.bearings]}")

    @property
    def monitored_index(self) -> int:
        """The index in ``bearings`` of ``measurement.monitored_bearing``."""
        return [b.name for b in self.bearings].index(self.measurement.monitored_bearing)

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


OLD_HOUSING_KEYS = {
    "accelerometer_direction": "the accelerometer is a [[sensors]] table: name = "
                               "\"accelerometer\" (its node), direction = the value given here",
}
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
    housing = table.get("housing")
    for key, message in OLD_HOUSING_KEYS.items():
        if isinstance(housing, dict) and key in housing:
            raise ConfigError(f"{file}: key 'housing.{key}': {message}")
    mesh = isinstance(housing, dict) and housing.get("model") == "mesh"
    housing_cls, flexbody_cls = ((MeshHousingConfig, MeshFlexbodyConfig) if mesh
                                 else (HousingConfig, FlexbodyConfig))
    kind = {"housing": mesh_housing_from_table if mesh else
            lambda v, f: build(housing_cls, v, "housing", f),
            "flexbody": lambda v, f: build(flexbody_cls, v, "flexbody", f)}
    cfg = build(MotorConfig, table, "", file, {"excitation": excitation_from_table,
                                               "bearings": bearings_from_table,
                                               "sensors": sensors_from_table,
                                               "measurement": measurement_from_table, **kind,
                                               **builders})
    names = [b.name for b in cfg.bearings]
    if cfg.measurement.monitored_bearing not in names:
        raise ConfigError(f"{file}: key 'measurement.monitored_bearing': expected one of the "
                          f"[[bearings]] names {names}, got "
                          f"{cfg.measurement.monitored_bearing!r}")
    return dataclasses.replace(cfg, source=str(file))
