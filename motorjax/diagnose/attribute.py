"""Refit a screened candidate, rank by a model-selection criterion, give the verdict.

**Refit.** The candidate's effect is switched on and its screened parameters are freed
beside the model class's, started where the screen put it (or at its profile's best
point, where the profile found the larger decrease, :mod:`motorjax.diagnose.profile`);
the stages from the one that fits the effect onwards run again (:func:`refit`). A
running candidate is refitted from two starts of the class's running parameters, the
lower cost kept: the base fit's values, next to the minimum where the class is right,
and the updating job's own start (``[fit.initial]`` over the config), where the base
fit began. The second is needed because a class that lacks the effect compensates for
it, and its base fit sits in a basin of its own that the effect's refit cannot leave
(a large contact angle mimicked by 3.7× the unbalance; decision 0010).

**Criterion.** A quasi-likelihood BIC (Schwarz 1978; the quasi form divides the χ² by
an overdispersion ĉ, Lebreton et al., Ecol. Monogr. 62, 1992):

    ΔQBIC = Σ_s (‖r_s‖²_after − ‖r_s‖²_before) / ĉ_s + k ln n,

k the candidate's parameters, n the fit residuals. ΔQBIC < −10 is "very strong"
evidence for the candidate (Kass & Raftery, JASA 90, 1995, Sec. 3.2). ĉ must be the
same for every model compared and come from the most general one (Burnham & Anderson,
Model Selection and Multimodel Inference, 2002, Sec. 6.2). That model, the class with
every candidate, is not fitted, so ĉ_s = max(1, the smallest reduced χ² of stage s
among the base fit and the refits), the closest to it (:func:`common_overdispersion`).
Taking the base fit's own ĉ instead counts the very model-form error a candidate removes
as noise: on the shipped data the welded class's assembly stage sits at ĉ = 168, and
the joint compliance, which brings it from 522 069 to 29 863, would score ΔQBIC = +19.

**Held-out gap.** G = ½‖r‖²/(m/2) over the held-out records (1 at the noise level); the
shrink is the share of its excess over the noise that the candidate removes,
(G_before − G_after)/(G_before − 1).

**Verdict** (:func:`verdict`): the best-ranked candidate if its ΔQBIC < −10 and the
held-out records agree with it (:func:`heldout_agrees`); else ``"none"`` if the base fit
is at the noise level on fit and held-out records (the updating job's test, ratio ≤ 2);
else ``"unexplained"``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import jax.numpy as jnp
import numpy as np

from motorjax.diagnose.gap import blocks, noise_ratio, stage_residual
from motorjax.diagnose.screen import BaseStage, Screen
from motorjax.effects import EFFECTS, STRUCTURAL, with_effect
from motorjax.fit.job import NOISE_RATIO_LIMIT, FitError, fit, jvals, stages, \
    start_values
from motorjax.fit.model import FitModel
from motorjax.errors import InputError
from motorjax.least_squares import compiled, levenberg_marquardt, reduced_chi2
from motorjax.fit.settings import FitSettings
from motorjax.io import HELDOUT
from motorjax.json_record import JSONRecord
from motorjax.parameters import PARAMETERS, internal_values, physical_floats
from motorjax.threads import side_by_side

BASE_START = "the base fit"          # the running refit's two starts (module docstring)
JOB_START = "the job's start"
EVIDENCE = -10.0              # ΔQBIC below this: very strong evidence (Kass & Raftery 1995)
CONSISTENCY = 1.2             # c of explains_heldout: G_held-out ≤ c · G_fit
START_FLOOR = 1e-4            # an effect starts at least this × the top of its range


@dataclass(frozen=True)
class Gap(JSONRecord):
    """The gap of a model: fit-record cost per stage, its number of fit residuals, and
    the fit and held-out records' costs over their noise levels."""

    stage_costs: dict          # stage → ½‖r‖² of its fit records
    n_fit: int
    fit_noise_ratio: float | None
    heldout_noise_ratio: float | None


def gap_of(fm, data, values: dict, base: list[BaseStage], averages: int,
           heldout_blocks=None) -> Gap:
    """The :class:`Gap` of ``fm`` at ``values``, with the stage residuals of ``base``'s
    stages (the diagnosis' running features); ``heldout_blocks``: the held-out records'
    blocks at ``values`` if already computed."""
    costs, n = {}, 0
    for b in base:
        fixed = jvals({k: v for k, v in values.items() if k not in b.free})
        u = internal_values(b.free, values)
        r = np.asarray(stage_residual(fm, b.name, data, list(b.free), fixed, averages)(
            jnp.asarray(u)))
        costs[b.name], n = 0.5 * float(r @ r), n + r.size
    fit_ratio = sum(costs.values()) / (0.5 * n) if n else None
    held = heldout_blocks if heldout_blocks is not None else blocks(fm, data, values, HELDOUT,
                                                                     averages)
    return Gap(costs, n, fit_ratio, noise_ratio(held))


def rebased(fm, data, values: dict, stage: dict, averages: int, job: FitSettings,
            max_iterations: int, progress=lambda m: None) -> tuple[BaseStage, dict]:
    """(the :class:`BaseStage`, the move's record) of a fit's running ``stage`` (its
    fit.json entry) re-minimised on the diagnosis' features from the fit's values
    (decision 0004).

    The updating job minimises the running features the model class is meant to explain;
    the diagnosis adds the monitored bearing's defect lines (:mod:`motorjax.diagnose.gap`).
    At the job's û the diagnosis' cost C_d is then not at its minimum wherever the class's
    parameters move those lines, and a candidate's refit, which minimises C_d, would be
    credited with the class's own share of the decrease. So the base point is
    arg min_u C_d(u), by Levenberg–Marquardt from û (``max_iterations`` at the job's
    tolerance); every candidate is judged against it. The record: the stage, its cost on
    the diagnosis' features at û and after, the iterations, the moved values."""
    free = tuple(stage["free"])
    fixed = jvals({k: v for k, v in values.items() if k not in free})
    functions = compiled(stage_residual(fm, stage["stage"], data, list(free), fixed, averages),
                         at=internal_values(free, values))
    st, jac = levenberg_marquardt(None, internal_values(free, values),
                                  max_iterations=max_iterations, tol=job.tolerance,
                                  edm_tol=job.edm_tolerance, functions=functions,
                                  progress=lambda s: progress(
                                      f"base point, {stage['stage']}, on the diagnosis' "
                                      f"features: iteration {s.iteration}, cost {s.cost:.6g}"))
    u = np.asarray(st.u, dtype=float)
    record = {"stage": stage["stage"], "cost_at_fit": st.history[0]["cost"], "cost": st.cost,
              "iterations": st.iteration,
              "values": physical_floats(free, u)}
    return BaseStage(stage["stage"], free, u, np.asarray(functions[0](jnp.asarray(u))),
                     np.asarray(jac)), record


def refit(cfg, data, values: dict, base: list[BaseStage], screened: Screen, averages: int,
          max_iterations: int, progress=lambda m: None, start: dict | None = None,
          damping: dict | None = None) -> tuple[dict, FitModel, str]:
    """(values, FitModel, the start kept) after refitting with the candidate's effect
    (module docstring), its parameters started at ``start`` (default: the screen's step).

    A structural effect may move modes, so it goes through the updating job itself,
    with its start search (:func:`motorjax.fit.fit`), over the stages from the one that
    fits the effect onwards; a running effect is refitted in the running stage by
    Levenberg–Marquardt on the diagnosis' running features (the defect lines
    included, which the job does not fit), from :data:`BASE_START` and from
    :data:`JOB_START`, ``max_iterations`` each at the job's tolerance, the lower cost
    kept. ``damping``: the base fit's measured modes, which the refit keeps."""
    cfg_c = with_effect(cfg, screened.effect)
    fm = FitModel.from_config(cfg_c).with_damping(damping or {})
    job = cfg.fit or FitSettings()
    effect_stage = fitting_stage(screened.effect, fm.cfg)
    order = [b.name for b in base]
    if effect_stage not in order:
        raise FitError(f"{screened.effect}: the data have no {effect_stage} records to fit it")
    vals = dict(values)
    start = screened.step if start is None else start
    for name in screened.parameters:
        vals[name] = start_inside(name, start[name], effect=True)
    later = order[order.index(effect_stage):]
    # each name once: a parameter free in several stages (the damping ratio) is one column
    free = list(dict.fromkeys([n for b in base if b.name in later for n in b.free]
                              + list(screened.parameters)))
    for name in free:                    # the base fit may have ended on a bound
        vals[name] = start_inside(name, vals[name])
    if screened.effect in STRUCTURAL:
        # every value, not only the free ones: the fixed ones are the base fit's (its
        # earlier stages' moduli), not the config's; the refit is judged at ``vals``
        settings = dataclasses.replace(job, free=tuple(free),
                                       initial=dict(vals), max_iterations=max_iterations)
        res = fit(cfg_c, data, settings=settings, progress=lambda m: progress(
            f"refit {screened.effect}: {m}"), damping=damping)
        fm = fm.with_damping(res.mode_damping())
        vals.update({n: p["value"] for n, p in res.parameters.items()})
        return vals, fm, BASE_START
    fixed = jvals({k: v for k, v in vals.items() if k not in free})
    functions = compiled(stage_residual(fm, "running", data, free, fixed, averages),
                         at=internal_values(free, vals))

    def from_start(start):
        label, start_vals = start
        st, _ = levenberg_marquardt(None, internal_values(free, start_vals),
                                    max_iterations=max_iterations, tol=job.tolerance,
                                    edm_tol=job.edm_tolerance, functions=functions,
                                    progress=lambda s: progress(
                                        f"refit {screened.effect}, running, from {label}: "
                                        f"iteration {s.iteration}, cost {s.cost:.6g}"))
        return label, st
    # the starts side by side, one per core; the lower cost kept, the base fit's on a tie
    label, st = min(side_by_side(from_start, (
        (BASE_START, vals), (JOB_START, job_start(fm, job, vals, free, screened.parameters)))),
        key=lambda result: result[1].cost)
    vals.update(physical_floats(free, st.u))
    progress(f"refit {screened.effect}: kept the start from {label} (cost {st.cost:.6g})")
    return vals, fm, label


def fitting_stage(effect: str, cfg=None) -> str:
    """The updating job's stage that fits ``effect``: its ``stage``, which must be one of
    the stages of ``cfg`` (:func:`motorjax.fit.job.stages`; the Atlas' by default)."""
    stage = EFFECTS[effect].stage
    names = [s.name for s in stages(cfg)]
    if stage not in names:
        where = cfg.source if cfg is not None else "the Atlas"
        raise InputError(f"{where}: effect {effect} is fitted in the {stage} stage, which "
                         f"this model class does not have (its stages: {names})")
    return stage


def job_start(fm, settings: FitSettings, values: dict, free: list, effect_names) -> dict:
    """``values`` with the free class parameters (not ``effect_names``) at the updating
    job's start (:func:`motorjax.fit.job.start_values`), inside the bounds."""
    initial = start_values(fm, settings)
    out = dict(values)
    out.update({n: start_inside(n, initial[n]) for n in free if n not in effect_names})
    return out


def start_inside(name: str, value: float, effect: bool = False) -> float:
    """``value`` moved strictly inside the bounds of parameter ``name`` by 10⁻⁶ of its
    range, as a fit's start must be (a base fit that ended on a bound: a loss factor
    at 1 that took up a withheld joint's compliance); ``effect``: an effect's field
    started off its null, at least START_FLOOR × the top of a log-scaled range."""
    p = PARAMETERS[name]
    lo = START_FLOOR * p.hi if effect and p.null_is_lower_bound else p.lo
    margin = 1e-6 * (p.hi - lo)
    return float(np.clip(value, lo + margin, p.hi - margin))


def common_overdispersion(base: list[BaseStage], gaps: list[Gap]) -> dict:
    """ĉ_s = max(1, min over ``gaps`` (the base fit's and the refits') of ‖r_s‖²/(m_s −
    n_s)), with the base fit's residual count m_s and free parameters n_s per stage."""
    return {b.name: max(1.0, min(reduced_chi2(g.stage_costs[b.name], b.r.size, len(b.free))
                                 for g in gaps)) for b in base}


def delta_qbic(before: Gap, after: Gap, c_hat: dict, k: int) -> float:
    """ΔQBIC of a refit against the base fit (module docstring), ĉ by stage."""
    return float(sum(2.0 * (after.stage_costs[s] - before.stage_costs[s]) / c_hat[s]
                     for s in before.stage_costs) + k * np.log(before.n_fit))


def heldout_shrink(before: Gap, after: Gap) -> float | None:
    """(G_before − G_after)/(G_before − 1): the share of the held-out excess removed."""
    if before.heldout_noise_ratio is None or after.heldout_noise_ratio is None or \
            before.heldout_noise_ratio <= 1.0:
        return None
    return (before.heldout_noise_ratio - after.heldout_noise_ratio) / (before.heldout_noise_ratio - 1.0)


def at_noise_level(gap: Gap) -> bool:
    return all(r is None or r <= NOISE_RATIO_LIMIT for r in (gap.fit_noise_ratio, gap.heldout_noise_ratio))


def heldout_agrees(row: dict) -> bool:
    """Whether the held-out records agree with a refitted candidate (a ``ranking`` row):
    it shrinks their gap; or their gap is at the noise level (≤ NOISE_RATIO_LIMIT, the
    updating job's test) before the refit and stays there after it, so they had no gap
    to shrink and the refit opens none; or there are none (the criterion decides alone).

    The second case keeps the held-out records from vetoing an effect they cannot see:
    a joint five times stiffer than the stiffest machined one moves the fitted modes
    (the fit records' gap 4.5× → 1.6× the noise level, ΔQBIC −22 700) and leaves the
    held-out ones at 1.24× before and 1.26× after, which is noise; a shrink alone would
    call it "unexplained", although the gap it names is not on the held-out records at
    all. A refit that raises a held-out gap at the noise level above it (the large EM
    forces, 1.99× → 2.29×) is rejected."""
    before, after = row["heldout_before"], row["heldout_after"]
    if before is None or after is None:
        return True
    return after < before or max(before, after) <= NOISE_RATIO_LIMIT


def explains_heldout(fit_ratio: float | None, heldout_ratio: float | None,
                     c: float = CONSISTENCY) -> bool:
    """Whether a refit explains the held-out records as well as the fit records it was
    fitted on: G_held-out ≤ c · G_fit, both gaps as ratios to the noise level (1 at
    it). An effect that is really there explains data the fit never saw about as well
    as the data it was fitted on; a wrong one that soaks up part of the fit records' gap
    leaves the held-out gap larger. On the benchmark's validation sets 2 and 3 (56
    cases, bench/RESULTS.md at 6bb3e22) the refits of the withheld effect gave G_held-out/G_fit
    0.98–1.06, wrong ones with ΔQBIC < 0 1.07–3.14 (the large contact angle's
    EM forces 1.50); c = 1.1–1.4 told them apart alike. False without
    held-out records or without a gap (a failed refit): nothing to check."""
    return fit_ratio is not None and heldout_ratio is not None and \
        heldout_ratio <= c * fit_ratio


def verdict(base_gap: Gap, ranking: list[dict]) -> str:
    """An effect name, "none" or "unexplained" (module docstring); ``ranking`` best
    first, each with its ``delta_qbic`` and held-out gaps."""
    refitted = [r for r in ranking if r.get("delta_qbic") is not None]
    if refitted and refitted[0]["delta_qbic"] < EVIDENCE and heldout_agrees(refitted[0]):
        return refitted[0]["effect"]
    return "none" if at_noise_level(base_gap) else "unexplained"

