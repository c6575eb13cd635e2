"""The ``[fit]`` table of a config: which parameters are free, where they start, data.

    [fit]
    data_dir = "../data/atlas_rig"          # measurement set (relative to this file)
    free = ["armature_modulus_pa", "damping_ratio", "unbalance_kg_m", ...]
    max_iterations = 25                     # per stage
    tolerance = 1e-6                        # a stage stops when its cost falls by less than
    edm_tolerance = 2e-4                    # this (relative) or its estimated distance to the
                                            # minimum is below this [χ²] (decision 0007)
    frf_averages = 10                       # averages behind each measured FRF (weights)
    damping = "per_mode"                    # each paired mode's ζ from the test (EMA), the
                                            # others the fitted damping_ratio; "single": one
                                            # fitted ζ for every mode (motorjax.fit.mode_damping)
    em_phases = "incoherent"                # the EM lines' expected power over unknown phases
                                            # (motorjax.fit.em_incoherent); "model": the
                                            # config's own phase draw
    [fit.initial]                           # start values in the parameter's unit
    armature_modulus_pa = 8.3e9             # (default: the config's own value)
    [fit.prior]                             # optional Gaussian priors: [mean, std]
    damping_ratio = [0.02, 0.01]            # in the parameter's unit
    [fit.consider]                          # optional: parameters held fixed, known to a std
    kt_density_scale = 0.01                 # (in their unit); their uncertainty is carried
                                            # into the fitted parameters' (consider covariance)

Errors name the config file and the key.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from motorjax.least_squares import MINUIT_EDM
from motorjax.parameters import PARAMETERS
from motorjax.schema import ConfigError

DAMPING_MODELS = ("per_mode", "single")
EM_PHASE_MODELS = ("model", "incoherent")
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
    edm_tolerance: float = MINUIT_EDM  # or its distance to the minimum [χ²] (EDM) is
    frf_averages: int = 10           # hammer averages behind the FRFs: their H1 random error
    prior: dict = field(default_factory=dict)   # name → (mean, std), free parameters only
    consider: dict = field(default_factory=dict)  # name → std, fixed parameters only
    damping: str = "per_mode"        # "per_mode" | "single" (module docstring)
    em_phases: str = "model"         # "model" | "incoherent" (module docstring)


def fit_settings_from_table(table, file: str) -> FitSettings:
    if not isinstance(table, dict):
        raise ConfigError(f"{file}: key 'fit' must be a table")
    known = {"data_dir", "free", "initial", "max_iterations", "tolerance", "edm_tolerance",
             "frf_averages", "prior", "consider", "damping", "em_phases"}
    for key in table:
        if key not in known:
            raise ConfigError(f"{file}: unknown key 'fit.{key}'; expected one of {sorted(known)}")
    data_dir = table.get("data_dir", "")
    if not isinstance(data_dir, str):
        raise ConfigError(f"{file}: key 'fit.data_dir': expected a folder path string, got "
                          f"{data_dir!r}")
    free = table.get("free", list(DEFAULT_FREE))
    if not isinstance(free, list) or not all(isinstance(x, str) for x in free):
        raise ConfigError(f"{file}: key 'fit.free' must be a list of parameter names")
    for name in free:
        if name not in PARAMETERS:
            raise ConfigError(f"{file}: key 'fit.free': unknown parameter {name!r}; expected "
                              f"one of {sorted(PARAMETERS)} or an EM order's amplitude <order>_n")
    initial = _parameter_table(table, "initial", file, PARAMETERS,
                               f"unknown parameter; expected one of {sorted(PARAMETERS)} or an EM "
                               "order's amplitude <order>_n")
    for name, value in initial.items():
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
    edm = table.get("edm_tolerance", MINUIT_EDM)
    if isinstance(edm, bool) or not isinstance(edm, (int, float)) or not edm > 0:
        raise ConfigError(f"{file}: key 'fit.edm_tolerance': expected a positive number (the "
                          f"estimated distance to the minimum, χ² units), got {edm!r}")
    n_avg = table.get("frf_averages", 10)
    if isinstance(n_avg, bool) or not isinstance(n_avg, int) or n_avg < 1:
        raise ConfigError(f"{file}: key 'fit.frf_averages': expected an integer >= 1 (the "
                          f"number of hammer averages behind each FRF), got {n_avg!r}")
    damping = table.get("damping", "per_mode")
    if damping not in DAMPING_MODELS:
        raise ConfigError(f"{file}: key 'fit.damping': expected one of {list(DAMPING_MODELS)}, "
                          f"got {damping!r}")
    em_phases = table.get("em_phases", "model")
    if em_phases not in EM_PHASE_MODELS:
        raise ConfigError(f"{file}: key 'fit.em_phases': expected one of "
                          f"{list(EM_PHASE_MODELS)}, got {em_phases!r}")
    prior = _parameter_table(table, "prior", file, free,
                             "a prior needs a free parameter; this one is not in fit.free")
    for name, ms in prior.items():
        if not (isinstance(ms, list) and len(ms) == 2 and all(
                isinstance(x, (int, float)) and not isinstance(x, bool) for x in ms)
                and ms[1] > 0):
            raise ConfigError(f"{file}: key 'fit.prior.{name}': expected [mean, std] with "
                              f"std > 0 in {PARAMETERS[name].unit}, got {ms!r}")
    consider = _parameter_table(table, "consider", file,
                                {n for n in table.get("consider", {}) if n in PARAMETERS
                                 and n not in free},
                                "a considered parameter must be a known parameter that is "
                                "not in fit.free (it stays at its config value)")
    for name, std in consider.items():
        if isinstance(std, bool) or not isinstance(std, (int, float)) or not std > 0:
            raise ConfigError(f"{file}: key 'fit.consider.{name}': expected its std > 0 in "
                              f"{PARAMETERS[name].unit}, got {std!r}")
    return FitSettings(data_dir, tuple(free), {k: float(v) for k, v in initial.items()},
                       max_iterations=n_it, tolerance=float(tol), edm_tolerance=float(edm),
                       frf_averages=n_avg,
                       prior={k: (float(v[0]), float(v[1])) for k, v in prior.items()},
                       consider={k: float(v) for k, v in consider.items()}, damping=damping,
                       em_phases=em_phases)


def _parameter_table(table: dict, key: str, file: str, known, unknown: str) -> dict:
    """``table[key]`` (default empty), a table whose keys must all be in ``known``."""
    sub = table.get(key, {})
    if not isinstance(sub, dict):
        raise ConfigError(f"{file}: key 'fit.{key}' must be a table of parameter = value")
    for name in sub:
        if name not in known:
            raise ConfigError(f"{file}: key 'fit.{key}.{name}': {unknown}")
    return sub
