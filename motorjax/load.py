"""The one loader: a TOML file → a validated :class:`~motorjax.config.MotorConfig`,
with its effects (:mod:`motorjax.effects`) and its updating settings
(:mod:`motorjax.fit.settings`); and the embedded default motor.

It sits at the top of the package (it imports the config, the effect library and the
fit), so that each of those layers stays free of the others.

Example:
    >>> cfg = load_config(default_config_path())
    >>> cfg.bearing("KT").n_balls, sorted(cfg.effects)
    (8, [])
"""

from __future__ import annotations

from pathlib import Path

from motorjax.assemble import motor_from_config
from motorjax.config import MotorConfig, default_config_path, motor_config
from motorjax.effects import candidates_from_table, effects_from_table
from motorjax.fit.settings import fit_settings_from_table
from motorjax.motor import MotorModel
from motorjax.effects.base import BOTH
from motorjax.parameters import PARAMETERS, effect_of, is_em_amplitude, mesh_moduli, \
    parameter_table
from motorjax.part_config import parts_from_table
from motorjax.schema import ConfigError, read_toml


def load_config(path: str | Path) -> MotorConfig:
    """Load and validate a motor config and its ``base`` chain; raise
    :class:`~motorjax.schema.ConfigError` naming the file and key on any problem."""
    path = Path(path)
    table = read_toml(path)
    _register_mesh_moduli(table, str(path))
    cfg = motor_config(table, str(path),
                       {"effects": effects_from_table, "candidates": candidates_from_table,
                        "fit": fit_settings_from_table})
    _check_fit_names(cfg, str(path))
    _check_effect_bearings(cfg, str(path))
    return cfg


def _check_effect_bearings(cfg: MotorConfig, file: str) -> None:
    """An effect's ``bearing`` names one of the config's ``[[bearings]]`` (or "both",
    where the effect can act on every bearing)."""
    names = [b.name for b in cfg.bearings]
    for name, effect in cfg.effects.items():
        which = getattr(effect, "bearing", None)
        if which is None:
            continue
        allowed = names + ([] if effect.single_bearing else [BOTH])
        if which not in allowed:
            raise ConfigError(f"{file}: key 'effects.{name}.bearing': {which!r} names no "
                              f"bearing; expected one of {allowed}")


def _register_mesh_moduli(table: dict, file: str) -> None:
    """A mesh housing's material moduli join the parameter table before the fit settings
    that name them are read (:meth:`motorjax.parameters.ParameterTable.register`)."""
    housing = table.get("housing")
    if isinstance(housing, dict) and housing.get("model") == "mesh" and "parts" in housing:
        PARAMETERS.register(mesh_moduli(parts_from_table(housing["parts"], file)), file)


def _check_fit_names(cfg: MotorConfig, file: str) -> None:
    """The fit's parameters are the config's own (:func:`motorjax.parameters.
    parameter_table`): its EM orders' amplitudes ``<order>_n``, its housing's moduli."""
    if cfg.fit is None:
        return
    orders = {f"{o.name}_n" for o in cfg.excitation.orders}
    own = parameter_table(cfg)
    for key, names in (("free", cfg.fit.free), ("initial", cfg.fit.initial),
                       ("prior", cfg.fit.prior), ("consider", cfg.fit.consider)):
        for name in names:
            if is_em_amplitude(name) and name not in orders:
                raise ConfigError(f"{file}: key 'fit.{key}': {name!r} is no EM order's "
                                  f"amplitude; the config's [[excitation.orders]] give "
                                  f"{sorted(orders)}")
            if effect_of(name) is None and name not in own:
                raise ConfigError(f"{file}: key 'fit.{key}': {name!r} is no parameter of "
                                  f"this motor; its own: "
                                  f"{sorted(n for n, p in own.items() if p.effect is None)}")


def atlas_config(**section_changes) -> MotorConfig:
    """The default Atlas config; keyword ``section={field: value}`` overrides fields
    (re-validated; ``bearings`` changes every bearing). Example:
    ``atlas_config(bearings={"geometry": "nominal"})``."""
    cfg = load_config(default_config_path())
    for section, changes in section_changes.items():
        cfg = cfg.replace(section, **changes)
    return cfg


def atlas_example(**section_changes) -> MotorModel:
    """The default Atlas motor (the fixture of the doctests, tests and notebooks);
    overrides as :func:`atlas_config`."""
    return motor_from_config(atlas_config(**section_changes))
