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
from motorjax.effects import effects_from_table
from motorjax.fit.settings import fit_settings_from_table
from motorjax.motor import MotorModel
from motorjax.effects.base import BOTH
from motorjax.parameters import is_em_amplitude
from motorjax.schema import ConfigError, read_toml


def load_config(path: str | Path) -> MotorConfig:
    """Load and validate a motor config and its ``base`` chain; raise
    :class:`~motorjax.schema.ConfigError` naming the file and key on any problem."""
    path = Path(path)
    cfg = motor_config(read_toml(path), str(path),
                       {"effects": effects_from_table, "fit": fit_settings_from_table})
    _check_em_names(cfg, str(path))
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


def _check_em_names(cfg: MotorConfig, file: str) -> None:
    """The fit's EM amplitudes ``<order>_n`` name the config's own orders."""
    if cfg.fit is None:
        return
    orders = {f"{o.name}_n" for o in cfg.excitation.orders}
    for key, names in (("free", cfg.fit.free), ("initial", cfg.fit.initial),
                       ("prior", cfg.fit.prior), ("consider", cfg.fit.consider)):
        for name in names:
            if is_em_amplitude(name) and name not in orders:
                raise ConfigError(f"{file}: key 'fit.{key}': {name!r} is no EM order's "
                                  f"amplitude; the config's [[excitation.orders]] give "
                                  f"{sorted(orders)}")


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
