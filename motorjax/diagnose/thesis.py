"""The diagnosis on the thesis' own numbers (``python -m motorjax.diagnose CONFIG --thesis``).

The thesis' tables are the only real measurements of the Atlas motor
(``data/atlas_reference.toml``). Its model class is CONFIG's; the candidates are the
library's effects it lacks. Two gaps are diagnosed.

**Structure** (Tables 4.2–4.5). Each component's moduli are calibrated to its table
(:func:`motorjax.fit.thesis.calibrated_components`); the welded assembly (empty bores,
as tested) is then predicted with no freedom. Per measured mode k, paired by
:func:`motorjax.flexbody.calibration.pair_first_modes`,

    r_k = (f_model,k / f_meas,k − 1) / σ_f,   σ_f = 2 %,

σ_f being what a calibrated component may still miss (``component_tolerance_rel``; the
thesis' own FE reached ≤ 1.51 % on the components). Assembly modes 1–2 are the fit
records, modes 3–4 held out. Localisation: each table mode's share of ½‖r‖². Screening:
the score test (:func:`motorjax.diagnose.screen.score_statistic`) of each structural
candidate on modes 1–2; the assembly has no free parameter here, so nothing is
projected out (s² = 1: σ_f is declared, not estimated). A component table is screened
the same way with its two calibrated moduli projected out (KT: can the sensor's mass
explain what its calibration leaves?). Refit: every candidate whose score is > 0, by
Levenberg–Marquardt on modes 1–2 with re-pairing until stable; criterion
ΔBIC = Δ‖r‖² + k ln n (n = 2); held-out modes 3–4 before and after; the verdict by
:func:`motorjax.diagnose.attribute.verdict`.

**Running** (Figs. 3.14 and 5.4). At 10000 RPM the sidebands around 2X and 7X sit about
20 dB under their carrier. The feature is d = L_sb − L_carrier [dB] for the lower and
upper sideband of each, L = 10 log10(Σ A² + P_floor) over ±1.5 Hz about kX ± s (s the
model's own spacing BPFO − round(BPFO/f)·f at the candidate's value; the
carrier over ±2.5 Hz, :mod:`motorjax.fit.features`) and P_floor 80 dB under the carrier
(no plot reads further, and the model's lines have no noise floor). Residuals
(d + 20)/σ_d, σ_d = 3 dB (a level read off a printed spectrum; assumed). Three candidates
are refitted, each in its one amplitude: the bearings' clearance with the axial preload
removed, the outer races' waviness amplitude (8 lobes, the ball count) and the
outer-race defect depth (:func:`refit_running`: a scan over physical values, refined
once about the best); the result gives the levels reached and the values.

**What stays unexplained** is stated from the numbers: the KT table after calibration
(its geometry, :mod:`docs/theory/flexbody.md`) and the 900–1000 Hz resonance region the thesis
measured but could not simulate (Section 5.2): the motor model's housing modes in that
band are listed.
"""

from __future__ import annotations

import dataclasses
import math

import jax
import jax.numpy as jnp
import equinox as eqx
import numpy as np

from motorjax.diagnose.attribute import EVIDENCE, Gap, start_inside, verdict
from motorjax.diagnose.screen import score_statistic, screened_names
from motorjax.effects import STRUCTURAL, with_effect
from motorjax.errors import InputError
from motorjax.fit.features import line_power, model_spacing_hz
from motorjax.fit.job import jvals
from motorjax.fit.model import FitModel
from motorjax.fit.thesis import THESIS_ERRORS, calibrated_components, load_reference
from motorjax.flexbody.calibration import COST_TOL, pair_first_modes
from motorjax.least_squares import levenberg_marquardt
from motorjax.flexbody.nodes import ACCELEROMETER
from motorjax.parameters import MODULI, PARAMETERS, config_values, internal_values, \
    physical, physical_floats
from motorjax.simulate import EquilibriumError, record_lengths, static_equilibrium, \
    steady_state

FIT_MODES = (0, 1)                 # assembly modes 1–2: the fit records
HELDOUT_MODES = (2, 3)             # modes 3–4: held out
RESPONSE = {"KT": "KT hammer", "KTA": "KTA hammer", "stator": ACCELEROMETER,
            "assembly": ACCELEROMETER}
RPM = 10000.0
SIDEBAND_ORDERS = (2, 7)           # Fig. 5.4 (2X) and Fig. 3.14 (7X)
SIDEBAND_TARGET_DB = -20.0         # "about 20 dB under the carrier"
SIDEBAND_SIGMA_DB = 3.0            # assumed: a level read off a printed spectrum
FLOOR_DB = -80.0                   # P_floor re the carrier (module docstring)
RUNNING_CANDIDATES = {             # candidate → (config change, the parameter refitted)
    "clearance_without_preload": ("no preload", "clearance_m"),
    "race_waviness": ("race_waviness", "race_waviness.amplitude_m"),
    "outer_race_defect": ("outer_race_defect", "outer_race_defect.depth_m"),
}
RUNNING_SCAN = {                   # the values scanned [m], inside each range
    # a 6202's radial clearance: C2 0–9 µm, CN 3–18, C3 11–25, C4 18–33 (ISO 5753-1)
    "clearance_without_preload": (1e-6, 3e-6, 8e-6, 18e-6, 30e-6),
    # typical waviness 0.1–1 µm (Wardle 1988; Harsha 2006), and beyond either end
    "race_waviness": (0.03e-6, 0.1e-6, 0.3e-6, 1e-6, 3e-6),
    # the thesis' bumps of 1 and 2 µm (Section 5.3), and beyond either end
    "outer_race_defect": (0.25e-6, 1e-6, 2e-6, 5e-6),
}


def values_at(cfg, moduli: dict) -> dict:
    """Every parameter's config value, the moduli replaced by the calibrated ones
    (``moduli``: by FE material, as :func:`calibrated_components` returns them)."""
    vals = config_values(cfg)
    vals.update({n: moduli[PARAMETERS[n].materials[0]] for n in MODULI
                 if PARAMETERS[n].materials[0] in moduli})
    return vals


def part_hz(fm: FitModel, part: str, values: dict):
    """The free-free elastic natural frequencies [Hz] of a hammer-tested part, under the
    model class's structural effects with the sensor at the part's response node."""
    mb = fm.part_body(part, values, RESPONSE[part])
    return mb.omega[mb.n_rigid:] / (2.0 * math.pi)


def _internal(names, values) -> jnp.ndarray:
    return jnp.asarray(internal_values(names, values))


@dataclasses.dataclass(frozen=True)
class Table:
    """A part's measured modes and the function r(u, θ) of the module docstring: u the
    internal values of ``free`` (calibrated moduli), θ the physical candidate fields."""

    part: str
    measured_hz: np.ndarray
    free: tuple
    sigma: float
    fixed_pairing: tuple | None = None     # a calibrated component: its calibration's pairing

    def residual(self, fm, values: dict, theta_names, pairing, modes=None):
        meas = self.measured_hz if modes is None else self.measured_hz[list(modes)]
        pair = np.asarray(pairing) if modes is None else np.asarray(pairing)[list(modes)]

        def r(u, theta):
            vals = jvals(values)
            vals.update(physical(self.free, u))
            vals.update(dict(zip(theta_names, theta)))
            return (part_hz(fm, self.part, vals)[pair] / meas - 1.0) / self.sigma
        return r

    def pairing(self, fm, values: dict) -> list[int]:
        if self.fixed_pairing is not None:
            return list(self.fixed_pairing)
        return pair_first_modes(np.asarray(part_hz(fm, self.part, jvals(values))),
                                self.measured_hz)


def _score(fm, table: Table, values: dict, names, modes=None) -> tuple[float, dict]:
    """(LM statistic, θ* step) of candidate fields ``names`` on a table at ``values``."""
    pairing = table.pairing(fm, values)
    r = table.residual(fm, values, names, pairing, modes)
    u0 = _internal(table.free, values)
    theta0 = jnp.asarray([PARAMETERS[n].read(fm.cfg) for n in names])
    r0 = np.asarray(r(u0, theta0))
    j_u = np.asarray(jax.jacfwd(r, 0)(u0, theta0)).reshape(r0.size, len(table.free))
    j_theta = np.asarray(jax.jacfwd(r, 1)(u0, theta0))
    lo = np.asarray([0.0 if PARAMETERS[n].null_is_lower_bound else PARAMETERS[n].lo
                     for n in names]) - np.asarray(theta0)
    hi = np.asarray([PARAMETERS[n].hi for n in names]) - np.asarray(theta0)
    step, stat = score_statistic([(r0, j_u, j_theta, np.inf)], lo, hi)
    return stat, {n: float(theta0[i] + step[i]) for i, n in enumerate(names)}


def _refit_assembly(fm, table: Table, values: dict, names, start: dict):
    """The candidate's fields fitted to modes 1–2 (re-paired until stable): values."""
    vals = dict(values)
    for n in names:                       # the screen's step, inside the bounds
        vals[n] = start_inside(n, start[n], effect=True)
    pairing = table.pairing(fm, vals)
    fitted = dataclasses.replace(table, free=tuple(names))
    for _ in range(5):
        fixed = {k: v for k, v in vals.items() if k not in names}
        r = fitted.residual(fm, fixed, (), pairing, FIT_MODES)
        st, _ = levenberg_marquardt(lambda u: r(u, ()), np.asarray(_internal(names, vals)),
                                    max_iterations=60, tol=COST_TOL)
        vals.update(physical_floats(names, st.u))
        new = table.pairing(fm, vals)
        if new == pairing:
            break
        pairing = new
    return vals, st.converged


def _mode_rows(table: Table, hz, pairing, roles) -> list[dict]:
    err = np.asarray(hz)[pairing] / table.measured_hz - 1.0
    return [{"feature": f"{table.part} mode {k + 1}", "band_hz": [float(m), float(m)],
             "role": roles[k], "model_hz": float(np.asarray(hz)[pairing][k]),
             "error_percent": float(100 * e), "gap": float(e / table.sigma)}
            for k, (m, e) in enumerate(zip(table.measured_hz, err))]


def _assembly_gap(rows) -> Gap:
    r_fit = np.asarray([rows[k]["gap"] for k in FIT_MODES])
    r_held = np.asarray([rows[k]["gap"] for k in HELDOUT_MODES])
    cost = 0.5 * float(r_fit @ r_fit)
    return Gap({"assembly modes 1-2": cost}, r_fit.size, cost / (0.5 * r_fit.size),
               float(r_held @ r_held) / r_held.size)


def diagnose_structure(cfg, modal: dict, sigma: float, candidates, progress=print) -> dict:
    """Localisation, screen, refits, ranking and verdict of the assembly gap, with the
    component tables' leftovers screened (module docstring); ``candidates``: the
    structural effects to consider."""
    moduli, calibrated = calibrated_components(cfg, modal, progress)
    values = values_at(cfg, moduli)
    fm = FitModel.from_config(cfg)
    pairing = {p: tuple(r["model_mode"] - 1 for r in rows) for p, rows in calibrated.items()}
    tables = {p: Table(p, np.asarray(modal[f"{p.lower()}_measured_hz"], dtype=float),
                       free, sigma, pairing.get(p))
              for p, free in (("KT", ("kt_modulus_pa", "kt_skirt_modulus_pa")),
                              ("KTA", ("kta_modulus_pa", "kta_skirt_modulus_pa")),
                              ("stator", ("steel_modulus_pa", "armature_modulus_pa")),
                              ("assembly", ()))}
    rows = []
    for p, t in tables.items():
        roles = ["calibrated"] * t.measured_hz.size if p != "assembly" else \
            ["fit" if k in FIT_MODES else "heldout" for k in range(t.measured_hz.size)]
        hz = part_hz(fm, p, jvals(values))
        rows += _mode_rows(t, hz, t.pairing(fm, values), roles)
    total = sum(r["gap"] ** 2 for r in rows)
    for r in rows:
        r["share"] = r["gap"] ** 2 / total
    assembly_rows = [r for r in rows if r["feature"].startswith("assembly")]
    base_gap = _assembly_gap(assembly_rows)
    ranking, components = [], {}
    for effect in candidates:
        names = screened_names(effect)
        fm_c = FitModel.from_config(with_effect(cfg, effect))
        stat, step = _score(fm_c, tables["assembly"], values, names, FIT_MODES)
        components[effect] = {p: _score(fm_c, tables[p], values, names)[0]
                              for p in ("KT", "KTA", "stator")}
        progress(f"screen {effect}: score {stat:.4g} on assembly modes 1-2; on the "
                 f"calibrated components " + ", ".join(f"{p} {s:.3g}" for p, s in
                                                      components[effect].items()))
        entry = {"effect": effect, "screen_score": stat, "gap_before": base_gap.fit_noise_ratio,
                 "heldout_before": base_gap.heldout_noise_ratio, "gap_after": None,
                 "heldout_after": None, "delta_qbic": None, "parameters": {}}
        if stat > 0:
            vals, ok = _refit_assembly(fm_c, tables["assembly"], values, names, step)
            t = tables["assembly"]
            hz = part_hz(fm_c, "assembly", jvals(vals))
            after = _assembly_gap(_mode_rows(t, hz, t.pairing(fm_c, vals),
                                             ["fit", "fit", "heldout", "heldout"]))
            entry.update(gap_after=after.fit_noise_ratio, heldout_after=after.heldout_noise_ratio,
                         delta_qbic=2 * (after.stage_costs["assembly modes 1-2"]
                                         - base_gap.stage_costs["assembly modes 1-2"])
                         + len(names) * math.log(base_gap.n_fit),
                         parameters={n: vals[n] for n in names}, converged=ok,
                         at_bound=[n for n in names if PARAMETERS[n].at_bound(vals[n])],
                         modes_after_hz=[float(x) for x in np.asarray(hz)[
                             t.pairing(fm_c, vals)]])
            progress(f"refit {effect}: modes 1-2 gap {base_gap.fit_noise_ratio:.4g} → "
                     f"{after.fit_noise_ratio:.4g}, held-out modes 3-4 {base_gap.heldout_noise_ratio:.4g}"
                     f" → {after.heldout_noise_ratio:.4g}")
        ranking.append(entry)
    ranking.sort(key=lambda e: (e["delta_qbic"] is None, e["delta_qbic"] or 0.0,
                                -e["screen_score"]))
    return {"localization": sorted(rows, key=lambda r: -r["share"]), "ranking": ranking,
            "verdict": verdict(base_gap, ranking), "base": base_gap.to_json(),
            "component_scores": components, "sigma_rel": sigma, "evidence": EVIDENCE,
            "fit_modes": [k + 1 for k in FIT_MODES],
            "heldout_modes": [k + 1 for k in HELDOUT_MODES]}


def _sideband_residual(fm, values: dict, names, spacing_hz: float):
    """u (internal values of ``names``) ↦ (d + 20)/σ_d for the sidebands of
    :data:`SIDEBAND_ORDERS`."""
    shaft = RPM / 60.0

    def r(u):
        vals = jvals(values)
        vals.update(physical(names, u))
        motor = fm.motor_at(vals)
        freq = np.fft.rfftfreq(record_lengths(motor)[1], 1.0 / motor.settings.sample_hz)
        y0 = jax.lax.stop_gradient(static_equilibrium(motor))
        amp = steady_state(motor, RPM, y0=y0).amplitude
        freq = freq[:amp.shape[-1]]
        out = []
        for k in SIDEBAND_ORDERS:
            carrier = line_power(freq, amp, k * shaft)
            floor = carrier * 10 ** (FLOOR_DB / 10)
            for sign in (-1, 1):
                sb = line_power(freq, amp, k * shaft + sign * spacing_hz, 1.5)
                d = 10 * jnp.log10((sb + floor) / carrier)
                out.append((d - SIDEBAND_TARGET_DB) / SIDEBAND_SIGMA_DB)
        return jnp.stack(out)
    return r


def _running_model(cfg, change: str) -> FitModel:
    if change == "no preload":
        return FitModel.from_config(cfg.replace("bearings", axial_preload_n=0.0))
    return FitModel.from_config(with_effect(cfg, change))


def _levels_db(residual) -> list[float]:
    return [float(x) * SIDEBAND_SIGMA_DB + SIDEBAND_TARGET_DB for x in np.asarray(residual)]


def _sidebands_at(fm, values: dict, name: str, value: float):
    """(residual, spacing [Hz]) of the sideband feature with ``name`` at ``value``."""
    vals = {**values, name: value}
    spacing = float(model_spacing_hz(fm.motor_at(jvals(vals)).bearings[fm.cfg.monitored_index], RPM / 60.0))
    r = _sideband_residual(fm, vals, (name,), spacing)
    return r, spacing


def _runtime_message(e: Exception) -> str:
    """The message of an equinox runtime error (it comes wrapped in debugging advice)."""
    tag = "EquinoxRuntimeError:"
    lines = [ln.split(tag, 1)[1].strip() for ln in str(e).splitlines() if tag in ln]
    return next((ln for ln in lines if ln and not ln.startswith("Above")), str(e).strip())


def refit_running(cfg, cand: str, progress=print) -> dict:
    """A running candidate's amplitude fitted to the sideband target by a scan over
    :data:`RUNNING_SCAN`, refined once at the geometric midpoints between the best point
    and its neighbours. Derivative-free on purpose: without preload the bearings rattle,
    and the gradient of a long integration of a rattling rotor says nothing about the
    spectrum's trend."""
    change, name = RUNNING_CANDIDATES[cand]
    fm = _running_model(cfg, change)
    vals, p = config_values(fm.cfg), PARAMETERS[name]

    def point(value):
        try:
            r, spacing = _sidebands_at(fm, vals, name, value)
            res = np.asarray(r(_internal([name], {name: value})))
        except (eqx.EquinoxRuntimeError, EquilibriumError) as e:   # no equilibrium in the gap
            progress(f"running: {cand}: {name} = {value:.3g} {p.unit}: {_runtime_message(e)}")
            return {"value": value, "failed": _runtime_message(e)}
        out = {"value": value, "levels_db": _levels_db(res), "spacing_hz": spacing,
               "cost": 0.5 * float(res @ res)}
        progress(f"running: {cand}: {name} = {value:.3g} {p.unit} → sidebands at "
                 f"{_fmt(out['levels_db'])} dB re carrier")
        return out

    grid = RUNNING_SCAN[cand]
    scan = [point(v) for v in grid]
    ok = [x for x in scan if "cost" in x]
    if not ok:
        raise ValueError(f"{cand}: every scanned value of {name} failed")
    k = grid.index(min(ok, key=lambda x: x["cost"])["value"])
    scan += [point(float(np.sqrt(grid[k] * grid[j]))) for j in (k - 1, k + 1)
             if 0 <= j < len(grid)]
    scan.sort(key=lambda x: x["value"])
    best = min((x for x in scan if "cost" in x), key=lambda x: x["cost"])
    closes = bool(np.all(np.abs((np.asarray(best["levels_db"]) - SIDEBAND_TARGET_DB) /
                                SIDEBAND_SIGMA_DB) <= 2.0))
    progress(f"running: {cand}: best {name} = {best['value']:.3g} {p.unit} → "
             f"{_fmt(best['levels_db'])} dB ({'closes' if closes else 'does not close'} "
             "the gap within 2σ)")
    return {"candidate": cand, "parameter": name, "unit": p.unit, "value": best["value"],
            "at_bound": p.at_bound(best["value"]), "levels_db": best["levels_db"],
            "spacing_hz": best["spacing_hz"], "cost": best["cost"], "closes": closes,
            "scan": scan}


def diagnose_running(cfg, *, candidates=tuple(RUNNING_CANDIDATES), progress=print) -> dict:
    """The sideband levels of the config's model and of each running candidate refitted
    in its amplitude (module docstring)."""
    fm = FitModel.from_config(cfg)
    values = config_values(cfg)
    base_spacing = float(model_spacing_hz(fm.motor_at(jvals(values)).bearings[fm.cfg.monitored_index], RPM / 60.0))
    base = _sideband_residual(fm, values, (), base_spacing)(jnp.zeros(0))
    progress(f"running: the model's sidebands at {_fmt(_levels_db(base))} dB re carrier")
    return {"rpm": RPM, "target_db": SIDEBAND_TARGET_DB, "sigma_db": SIDEBAND_SIGMA_DB,
            "floor_db": FLOOR_DB,
            "labels": [f"{k}X {side}" for k in SIDEBAND_ORDERS for side in ("lower", "upper")],
            "model": {"levels_db": _levels_db(base), "spacing_hz": base_spacing},
            "candidates": [refit_running(cfg, c, progress) for c in candidates]}


def _fmt(levels) -> str:
    return "/".join(f"{x:.1f}" for x in levels)


def band_modes_hz(cfg, lo_hz: float = 850.0, hi_hz: float = 1050.0) -> list[float]:
    """The motor model's housing modes in [lo, hi] Hz (the 900–1000 Hz region)."""
    motor = FitModel.from_config(cfg).motor
    f = np.asarray(motor.housing.omega[motor.housing.n_rigid:]) / (2 * math.pi)
    return [float(x) for x in f[(f >= lo_hz) & (f <= hi_hz)]]


def thesis_candidates(cfg, only=None) -> tuple[list[str], list[str]]:
    """(structural, running) candidates: the structural effects the model class lacks
    and :data:`RUNNING_CANDIDATES`, restricted to ``only`` if given."""
    structural = [n for n in STRUCTURAL if n not in cfg.effects]
    running = list(RUNNING_CANDIDATES)
    if only:
        unknown = [n for n in only if n not in structural + running]
        if unknown:
            raise InputError(f"--candidates: {unknown} not candidates of --thesis; expected "
                             f"some of {structural + running}")
        structural = [n for n in structural if n in only]
        running = [n for n in running if n in only]
    return structural, running


def diagnose_thesis(cfg, reference=None, candidates=None, progress=print) -> dict:
    """diagnosis.json's content for the thesis' numbers (module docstring);
    ``candidates``: a subset of :func:`thesis_candidates`' (default all)."""
    structural, running = thesis_candidates(cfg, candidates)
    ref_path, ref = load_reference(cfg, reference)
    sigma = ref["modal"]["component_tolerance_rel"]
    out = {"reference": str(ref_path), "thesis_errors_percent": THESIS_ERRORS,
           **diagnose_structure(cfg, ref["modal"], sigma, structural, progress)}
    out["running"] = diagnose_running(cfg, candidates=running, progress=progress)
    out["unexplained"] = {
        "KT": [r for r in out["localization"] if r["feature"].startswith("KT mode")],
        "band_900_1000_hz_model_modes": band_modes_hz(cfg)}
    return out
