"""TOML configuration → frozen, validated dataclasses in SI units.

Every key of a config file maps to one dataclass field. A field's unit is either SI
or spelled in the key name (``clearance_m``, ``frequency_hz``). The loader rejects
unknown keys, missing keys, wrong types and out-of-range values with a
:class:`ConfigError` that names the file, the dotted key and what was expected.

A config may start with ``base = "other.toml"`` (a path relative to the file): the
base is loaded first and the file's tables are merged over it, key by key, so a
truth config can be "the default motor plus these effects".

Example:
    >>> from motorjax.config import load_config, default_config_path
    >>> cfg = load_config(default_config_path())
    >>> cfg.bearing.n_balls
    8
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, get_args, get_origin, get_type_hints


class ConfigError(ValueError):
    """A config file is malformed: the message names the file, key and expectation."""


def _spec(lo=None, hi=None, *, lo_open=False, hi_open=False, choices=None, doc=""):
    """Field metadata: admissible range (closed unless ``*_open``) or choices."""
    return {"lo": lo, "hi": hi, "lo_open": lo_open, "hi_open": hi_open,
            "choices": choices, "doc": doc}


def _positive(doc=""):
    return field(metadata=_spec(0.0, None, lo_open=True, doc=doc))


@dataclass(frozen=True)
class BearingConfig:
    """Deep-groove ball bearing geometry and material (SKF 6202, thesis Table 4.1)."""

    inner_groove_radius_m: float = _positive("inner raceway radius")
    inner_groove_curvature_radius_m: float = _positive("inner groove curvature radius")
    outer_groove_radius_m: float = _positive("outer raceway radius")
    outer_groove_curvature_radius_m: float = _positive("outer groove curvature radius")
    ball_radius_m: float = _positive("ball radius")
    n_balls: int = field(metadata=_spec(3, 64))
    youngs_modulus_pa: float = _positive()
    poisson_ratio: float = field(metadata=_spec(0.0, 0.5, hi_open=True))
    contact_angle_rad: float = field(metadata=_spec(0.0, math.pi / 4))
    clearance_m: float = field(metadata=_spec(0.0, 1e-4))
    axial_preload_n: float = field(metadata=_spec(0.0, 1e4, doc="0: free bearing, gap = clearance"))
    geometry: str = field(metadata=_spec(choices=("contact_circles", "nominal")))
    model: str = field(metadata=_spec(choices=("hertz", "bushing")))
    smoothing_width_m: float = _positive("width of the smooth positive part")
    damping_time_s: float = field(metadata=_spec(0.0, 1e-3))


@dataclass(frozen=True)
class RigidPartConfig:
    """A rigid part on the shaft, inertia about its own centre of mass."""

    mass_kg: float = _positive()
    diametral_inertia_kg_m2: float = _positive()
    polar_inertia_kg_m2: float = _positive()
    z_m: float = field(metadata=_spec())


@dataclass(frozen=True)
class UnbalanceConfig:
    """Unbalance as a point mass on the flywheel: force m·r·Ω² at the flywheel."""

    mass_kg: float = field(metadata=_spec(0.0, 0.1))
    radius_m: float = field(metadata=_spec(0.0, 0.5))
    phase_rad: float = field(metadata=_spec(-2 * math.pi, 2 * math.pi))


@dataclass(frozen=True)
class ShaftConfig:
    """Axial stations of the bearings (model frame, z along the shaft)."""

    bearing_kta_z_m: float = field(metadata=_spec())
    bearing_kt_z_m: float = field(metadata=_spec())


@dataclass(frozen=True)
class HousingModeConfig:
    """One assumed elastic mode of the housing (replaced by the FE flexbody later).

    ``kind = "ring"``: in-plane inextensional mode of order ``order`` of the stator
    ring, radial shape cos(n(θ−θ0)) and tangential sin(n(θ−θ0))/n; the bearing seats
    do not move. ``kind = "seat"``: the named cover's bearing seat translates along
    ``angle_rad`` with unit amplitude and the stator nodes follow with
    ``ring_participation``.
    """

    name: str = field(metadata=_spec())
    kind: str = field(metadata=_spec(choices=("ring", "seat")))
    frequency_hz: float = field(metadata=_spec(1.0, 20000.0))
    damping_ratio: float = field(metadata=_spec(0.0, 1.0, lo_open=True, hi_open=True))
    modal_mass_kg: float = _positive()
    angle_rad: float = field(metadata=_spec(-2 * math.pi, 2 * math.pi))
    order: int = field(metadata=_spec(0, 12))
    part: str = field(metadata=_spec(choices=("none", "KT", "KTA")))
    ring_participation: float = field(metadata=_spec(-1.0, 1.0))


@dataclass(frozen=True)
class HousingConfig:
    """Covers + stator as a free-free modal body on soft suspension springs.

    ``model = "fe"``: the welded FE assembly of ``[flexbody]`` (the default; nodes,
    mass and inertia come from the FE model, and the config's accelerometer angle must
    match the FE accelerometer node). ``model = "modes"``: the assumed rigid body
    (mass, inertias, CG) and the ``modes`` table below.
    """

    model: str = field(metadata=_spec(choices=("fe", "modes")))
    mass_kg: float = _positive()
    inertia_xx_kg_m2: float = _positive()
    inertia_yy_kg_m2: float = _positive()
    inertia_zz_kg_m2: float = _positive()
    cg_z_m: float = field(metadata=_spec())
    stator_z_m: float = field(metadata=_spec())
    armature_radius_m: float = _positive()
    n_armatures: int = field(metadata=_spec(1, 48))
    stator_outer_radius_m: float = _positive()
    accelerometer_angle_rad: float = field(metadata=_spec(-2 * math.pi, 2 * math.pi))
    accelerometer_direction: str = field(metadata=_spec(
        choices=("radial", "tangential", "x", "y", "z")))
    suspension_hz: float = _positive()
    suspension_damping_ratio: float = field(metadata=_spec(0.0, 1.0, lo_open=True))
    modes: tuple[HousingModeConfig, ...] = ()


@dataclass(frozen=True)
class ExcitationConfig:
    """Electromagnetic harmonic forces per armature centre (thesis Section 4.3.1)."""

    tangential_6x_n: float = field(metadata=_spec(0.0, 1e3))
    tangential_12x_n: float = field(metadata=_spec(0.0, 1e3))
    tangential_18x_n: float = field(metadata=_spec(0.0, 1e3))
    radial_8x_n: float = field(metadata=_spec(0.0, 1e3))
    radial_16x_n: float = field(metadata=_spec(0.0, 1e3))
    phase_seed: int = field(metadata=_spec(0, 2**31 - 1))


@dataclass(frozen=True)
class SimulationConfig:
    """Time integration and record settings of a steady-state run."""

    step_hz: float = field(metadata=_spec(1e3, 1e7))
    output_decimation: int = field(metadata=_spec(1, 64))
    settle_s: float = field(metadata=_spec(0.0, 10.0))
    ramp_s: float = field(metadata=_spec(0.0, 10.0))
    record_s: float = field(metadata=_spec(0.01, 100.0, doc="1 s or more for spectra"))
    band_hz: float = _positive("upper frequency of reported spectra")
    gravity_m_s2: float = field(metadata=_spec(0.0, 100.0))


@dataclass(frozen=True)
class FlexbodyConfig:
    """The FE-based parametric housing: reduced models and their material moduli.

    ``reduced_model_dir`` holds ``<part>.npz`` (``python -m motorjax.flexbody.build``);
    densities come from those files (set by the part masses). Paths are relative to
    the config file that sets them.
    """

    reduced_model_dir: str = field(metadata=_spec())
    kt_modulus_pa: float = _positive()
    kta_modulus_pa: float = _positive()
    kt_skirt_modulus_pa: float = _positive()
    kta_skirt_modulus_pa: float = _positive()
    steel_modulus_pa: float = _positive()
    armature_modulus_pa: float = _positive()
    lamination_shear_modulus_pa: float = _positive("the stack's transverse shear modulus G_t")
    screw_modulus_pa: float = _positive()
    damping_ratio: float = field(metadata=_spec(0.0, 1.0, lo_open=True, hi_open=True))
    n_modes: int = field(metadata=_spec(1, 200))
    # the left-out modes' static compliance at the bearing seats, in series with the
    # contacts (MotorModel.bearing_forces); off: the seats move with the kept modes only
    seat_compliance: bool = field(default=False, metadata=_spec())

    def moduli(self) -> dict[str, float]:
        """{material: E [Pa]} in the reduced models' material names."""
        return {"KT": self.kt_modulus_pa, "KTA": self.kta_modulus_pa,
                "KT skirt": self.kt_skirt_modulus_pa, "KTA skirt": self.kta_skirt_modulus_pa,
                # welded: the joint layer is skirt (the joint_compliance effect softens it)
                "KT joint": self.kt_skirt_modulus_pa, "KTA joint": self.kta_skirt_modulus_pa,
                "steel": self.steel_modulus_pa, "armature": self.armature_modulus_pa,
                "lamination shear": self.lamination_shear_modulus_pa,
                "screw": self.screw_modulus_pa}


@dataclass(frozen=True)
class MotorConfig:
    """The whole motor: one validated, SI-unit description."""

    bearing: BearingConfig
    shaft: ShaftConfig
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
        """Return a copy with fields of one section replaced (re-validated)."""
        sec = getattr(self, section)
        new = dataclasses.replace(sec, **changes)
        _validate_dataclass(new, section, self.source or "<replace>")
        return dataclasses.replace(self, **{section: new})

    def with_effect(self, name: str, **params) -> "MotorConfig":
        """Return a copy with effect ``name`` switched on (null values where not given)."""
        from motorjax.effects import effect_module

        module = effect_module(name, self.source or "<with_effect>")
        base = self.effects.get(name, module.Params())
        new = dataclasses.replace(base, **params)
        _validate_dataclass(new, f"effects.{name}", self.source or "<with_effect>")
        return dataclasses.replace(self, effects={**self.effects, name: new})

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


def _deep_merge(base: dict, over: dict) -> dict:
    out = dict(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _deep_merge(out[key], value)
        else:
            out[key] = value
    return out


def _resolve_paths(table: dict, folder: Path) -> None:
    """Keys ending in ``_dir`` or ``_file`` are paths relative to the file setting them."""
    for key, value in table.items():
        if isinstance(value, dict):
            _resolve_paths(value, folder)
        elif isinstance(value, str) and key.endswith(("_dir", "_file")):
            table[key] = str((folder / value).resolve())


def _read_toml(path: Path, seen: tuple[Path, ...] = ()) -> dict:
    path = path.resolve()
    if path in seen:
        raise ConfigError(f"{path}: 'base' chain loops back to this file")
    try:
        with open(path, "rb") as fh:
            table = tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"{path}: file not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML ({exc})") from None
    _resolve_paths(table, path.parent)
    base = table.pop("base", None)
    if base is None:
        return table
    if not isinstance(base, str):
        raise ConfigError(f"{path}: key 'base' must be a path string")
    return _deep_merge(_read_toml(path.parent / base, seen + (path,)), table)


def _check_value(value: Any, hint: Any, meta: dict, key: str, file: str) -> Any:
    where = f"{file}: key '{key}'"
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where}: expected an integer, got {value!r}")
    elif hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where}: expected a number, got {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise ConfigError(f"{where}: expected a finite number, got {value!r}")
    elif hint is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where}: expected a string, got {value!r}")
    elif hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: expected true or false, got {value!r}")
    if meta.get("choices") is not None and value not in meta["choices"]:
        raise ConfigError(f"{where}: expected one of {list(meta['choices'])}, got {value!r}")
    lo, hi = meta.get("lo"), meta.get("hi")
    if lo is not None and (value < lo or (meta["lo_open"] and value == lo)):
        op = ">" if meta["lo_open"] else ">="
        raise ConfigError(f"{where}: expected a value {op} {lo}, got {value!r}")
    if hi is not None and (value > hi or (meta["hi_open"] and value == hi)):
        op = "<" if meta["hi_open"] else "<="
        raise ConfigError(f"{where}: expected a value {op} {hi}, got {value!r}")
    return value


def _validate_dataclass(obj: Any, prefix: str, file: str) -> None:
    for f in dataclasses.fields(obj):
        if f.metadata:
            hint = get_type_hints(type(obj))[f.name]
            _check_value(getattr(obj, f.name), hint, f.metadata, f"{prefix}.{f.name}", file)


def _build(cls: type, table: Any, prefix: str, file: str) -> Any:
    if not isinstance(table, dict):
        raise ConfigError(f"{file}: key '{prefix}' must be a table")
    hints = get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls) if f.name != "source"}
    for key in table:
        if key not in names:
            raise ConfigError(
                f"{file}: unknown key '{prefix + '.' if prefix else ''}{key}'; "
                f"expected one of {sorted(names)}")
    kwargs = {}
    for f in dataclasses.fields(cls):
        if f.name == "source":
            continue
        key = f"{prefix}.{f.name}" if prefix else f.name
        hint = hints[f.name]
        if f.name not in table:
            if f.default is not dataclasses.MISSING:
                kwargs[f.name] = f.default
                continue
            if f.default_factory is not dataclasses.MISSING:
                kwargs[f.name] = f.default_factory()
                continue
            raise ConfigError(f"{file}: missing key '{key}'")
        value = table[f.name]
        if cls is MotorConfig and f.name == "effects":
            kwargs[f.name] = _build_effects(value, file)
        elif cls is MotorConfig and f.name == "fit":
            from motorjax.fit.settings import fit_settings_from_table
            kwargs[f.name] = fit_settings_from_table(value, file)
        elif dataclasses.is_dataclass(hint):
            kwargs[f.name] = _build(hint, value, key, file)
        elif get_origin(hint) is tuple:
            item_cls = get_args(hint)[0]
            if not isinstance(value, list):
                raise ConfigError(f"{file}: key '{key}' must be an array of tables")
            kwargs[f.name] = tuple(
                _build(item_cls, v, f"{key}[{i}]", file) for i, v in enumerate(value))
        else:
            kwargs[f.name] = _check_value(value, hint, f.metadata, key, file)
    return cls(**kwargs)


def _build_effects(table: Any, file: str) -> dict:
    """[effects.NAME] tables → {name: Params} (unknown names are errors)."""
    from motorjax.effects import effect_module

    if not isinstance(table, dict):
        raise ConfigError(f"{file}: key 'effects' must be a table of [effects.NAME] tables")
    return {name: _build(effect_module(name, file).Params, sub, f"effects.{name}", file)
            for name, sub in table.items()}


def load_config(path: str | Path) -> MotorConfig:
    """Load and validate a motor config; raise :class:`ConfigError` on any problem."""
    path = Path(path)
    table = _read_toml(path)
    cfg = _build(MotorConfig, table, "", str(path))
    return dataclasses.replace(cfg, source=str(path))
