"""The ``[fit]`` table of a config: which parameters are free, where they start, data.

    [fit]
    data_dir = "../data/atlas_rig"          # measurement set (relative to this file)
    free = ["armature_modulus_pa", "damping_ratio", "unbalance_kg_m", ...]
    max_iterations = 25                     # per stage
    frf_averages = 10                       # averages behind each measured FRF (weights)
    [fit.initial]                           # start values in the parameter's unit
    armature_modulus_pa = 8.3e9             # (default: the config's own value)

Errors name the config file and the key.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from motorjax.config import ConfigError
from motorjax.fit.params import PARAMETERS

DEFAULT_FREE = ("armature_modulus_pa", "steel_modulus_pa", "damping_ratio", "unbalance_kg_m",
                "tangential_6x_n", "tangential_12x_n", "tangential_18x_n", "radial_8x_n",
                "radial_16x_n", "clearance_m")


@dataclass(frozen=True)
class FitSettings:
    data_dir: str = ""
    free: tuple[str, ...] = DEFAULT_FREE
    initial: dict = field(default_factory=dict)
    max_iterations: int = 25
    tolerance: float = 1e-6          # stop when the relative cost decrease is below this
    frf_averages: int = 10           # hammer averages behind the FRFs: their H1 random error


def fit_settings_from_table(table, file: str) -> FitSettings:
    if not isinstance(table, dict):
        raise ConfigError(f"{file}: key 'fit' must be a table")
    known = {"data_dir", "free", "initial", "max_iterations", "tolerance", "frf_averages"}
    for key in table:
        if key not in known:
            raise ConfigError(f"{file}: unknown key 'fit.{key}'; expected one of {sorted(known)}")
    free = table.get("free", list(DEFAULT_FREE))
    if not isinstance(free, list) or not all(isinstance(x, str) for x in free):
        raise ConfigError(f"{file}: key 'fit.free' must be a list of parameter names")
    for name in free:
        if name not in PARAMETERS:
            raise ConfigError(f"{file}: key 'fit.free': unknown parameter {name!r}; expected "
                              f"one of {sorted(PARAMETERS)}")
    initial = table.get("initial", {})
    if not isinstance(initial, dict):
        raise ConfigError(f"{file}: key 'fit.initial' must be a table")
    for name, value in initial.items():
        if name not in PARAMETERS:
            raise ConfigError(f"{file}: key 'fit.initial.{name}': unknown parameter; expected "
                              f"one of {sorted(PARAMETERS)}")
        p = PARAMETERS[name]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                not p.lo < value < p.hi:
            raise ConfigError(f"{file}: key 'fit.initial.{name}': expected a number inside "
                              f"the bounds ({p.lo:g}, {p.hi:g}) {p.unit}, got {value!r}")
    n_it = table.get("max_iterations", 25)
    if isinstance(n_it, bool) or not isinstance(n_it, int) or n_it < 1:
        raise ConfigError(f"{file}: key 'fit.max_iterations': expected an integer >= 1")
    tol = table.get("tolerance", 1e-6)
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not 0 < tol < 1:
        raise ConfigError(f"{file}: key 'fit.tolerance': expected a number in (0, 1)")
    n_avg = table.get("frf_averages", 10)
    if isinstance(n_avg, bool) or not isinstance(n_avg, int) or n_avg < 1:
        raise ConfigError(f"{file}: key 'fit.frf_averages': expected an integer >= 1 (the "
                          f"number of hammer averages behind each FRF), got {n_avg!r}")
    return FitSettings(str(table.get("data_dir", "")), tuple(free),
                       {k: float(v) for k, v in initial.items()}, n_it, float(tol), n_avg)
