"""The diagnosis job: fit the model class, localise the gap, screen, refit, rank, verdict.

1. **Base fit**: the updating job (:func:`motorjax.fit.fit`) of the config's model class,
   with its own checkpoint in ``OUT/base``; its running stage is then re-minimised on
   the diagnosis' features, which add the monitored bearing's defect lines
   (:func:`motorjax.diagnose.attribute.rebased`, decision 0004): the base point every
   candidate is judged against.
2. **Localisation** of the gap on fit and held-out records apart
   (:mod:`motorjax.diagnose.localize`).
3. **Screening** of every candidate of the effect library that the model class does not
   have, at the fitted point, all in one model (:mod:`motorjax.diagnose.screen`).
4. **Refits**, ranked by ΔQBIC with the gap on fit and held-out records before and
   after, and the verdict (:mod:`motorjax.diagnose.attribute`). Which candidates are
   refitted is the ``rule`` (:data:`RULES`): ``"every"``, all of them (the brute force
   the screen is measured against); ``"top"``, the TOP best-screened whatever their
   score and any other the gate passes (:func:`chosen_for_refit`, the default, decision
   0010): a class that lacks an effect compensates for it at the base fit, where the
   score can be blind to it; ``"sequential"``, one at a time in the order of the gate's
   evidence, stopping after the first refit that explains the held-out records as well
   as the fit records (:func:`motorjax.diagnose.attribute.explains_heldout`), at most
   TOP (:func:`refit_order`, decision 0011). The gate: a candidate is refitted if its
   screen score reaches the χ² decrease the verdict needs, k ln n − EVIDENCE
   (:func:`needed_decrease`), the score being that decrease to first order; the
   best-screened one also if its score is significant at SCREEN_LEVEL over the
   candidates (Bonferroni), since the first-order prediction falls short for a large
   effect on a nonlinear feature (a 2X level in dB against a 2X force). A screen
   significant at PROFILE_LEVEL is followed along its step by the nonlinear cost
   (:mod:`motorjax.diagnose.profile`): the gate takes the larger of the score and the
   decrease found there, and the refit starts at the profile's best point if that is
   the larger, else at the screen's step. A candidate screened on a chord for any of
   its fields passes the gate by its profile alone (:func:`evidence`, decision 0008);
   the best screen's refit stays.

5. **Forward selection** (``steps`` > 1). Several effects may be missing at once, and a
   large one masks the others: the shipped data lack the joints' compliance, the
   lamination damping and the sensor mass, and at the welded class's fit the assembly's
   modes are so far off that damping cannot be judged (the lamination's score was 0).
   So when the verdict names an effect and the refit with it is still above the noise
   level, that effect joins the model class at its refitted values and steps 1–4 run
   again on the candidates left (a local base fit from there, no start search), up to
   ``steps`` effects: forward stepwise selection (Efroymson, in Mathematical Methods
   for Digital Computers, 1960). The verdict is the first step's, the largest cause;
   ``selected`` lists every effect added, in order, and the ranking starts with them.

6. **Stand-in** (:func:`stand_in`): when the named effects leave a gap above the noise
   level, they may stand in for a cause outside the library, and the result says so.

The state is saved after the base fit, the base point, the screens, each profile and
each refit (``OUT/.diagnose_state.json``, atomically; step k ≥ 2 in ``OUT/step_k``):
``resume=True`` continues from it. It keeps the seconds each of them took
(``seconds_by_step``: ``base``, ``base_point``, ``screen:EFFECT+EFFECT+…`` (the
candidates screened together), ``profile:EFFECT``,
``refit:EFFECT``; a part resumed from the fit's own checkpoint counts its last run only),
so that the cost of the screened diagnosis and of the brute force can be told apart in
one run that has both.

Parts that do not need each other run side by side, one per core
(:func:`motorjax.threads.side_by_side`; decision 0017): the running stage's
re-minimisation beside the hammer stages' Jacobians, the screen beside the base point's
gap and localisation, the profiles, the refits (each from its two starts, side by side
too; the sequential rule's one after another). Their results are those of one after
another; their ``seconds_by_step`` overlap. Pinned to one core, the job runs them in
turn.
"""

from __future__ import annotations

import dataclasses
import threading
import time
from pathlib import Path

import numpy as np

from motorjax.diagnose.attribute import EVIDENCE, Gap, at_noise_level, \
    common_overdispersion, delta_qbic, explains_heldout, fitting_stage, gap_of, \
    heldout_shrink, rebased, refit, verdict
from motorjax.diagnose.gap import blocks
from motorjax.diagnose.localize import localize, mode_features, residual_map
from motorjax.diagnose.profile import PROFILE_LEVEL, ladder_profile, profile
from motorjax.diagnose.screen import Screen, base_stages, screen_all
from motorjax.diagnose.state import STATE, DiagnosisState
from motorjax.effects import EFFECTS, NAMES, with_effect
from motorjax.fit.checkpoint import CHECKPOINT
from motorjax.fit.job import RUNNING, FitError, damping_from_json, fit, frf_pairs, stages
from motorjax.fit.model import FitModel
from motorjax.fit.settings import FitSettings
from motorjax.flexbody.housing import hammer_parts
from motorjax.io import FIT, HELDOUT
from motorjax.threads import side_by_side, together

TOP = 3                       # refitted after the screen ("top"); the sequential rule: at most
RULES = ("top", "sequential", "every")        # the refit rules (module docstring, step 4)
RULE = "top"                  # in force
SCREEN_LEVEL = 0.01           # the best screen is refitted if p < this / candidates
STEPS = 3                     # effects added one at a time at most (forward selection)
REFIT_ITERATIONS = 12         # per stage, from the base fit: it starts next to its minimum


def candidates_of(cfg, only=None) -> list[str]:
    """The effects of the library the model class does not have and one of its stages
    can fit (:func:`motorjax.fit.job.stages`: a mesh housing has no cover joints or
    stator stack of the Atlas' to fit); ``only``: a subset."""
    fitted = {e for s in stages(cfg) for e in s.effects}
    out = [n for n in NAMES if n not in cfg.effects and n in fitted]
    if only:
        unknown = [n for n in only if n not in NAMES]
        if unknown:
            raise FitError(f"--candidates: unknown effect(s) {unknown}; expected some of "
                           f"{list(NAMES)}")
        inside = [n for n in only if n in cfg.effects]
        if inside:
            raise FitError(f"--candidates: {inside} already in the model class of "
                           f"{cfg.source} (its [effects]); a candidate must be missing from it")
        out = [n for n in out if n in only]
    return out


def diagnose(cfg, data, *, candidates=None, rule: str = RULE, out_dir=None,
             resume: bool = False, progress=print, steps: int = STEPS) -> dict:
    """diagnosis.json's content (module docstring; contract in docs/guides/diagnosing.md):
    ``rule`` chooses the refits (:data:`RULES`); ``steps`` effects at most are added one
    at a time (1: the first verdict alone)."""
    if rule not in RULES:
        raise FitError(f"refit rule {rule!r}: expected one of {list(RULES)}")
    t0 = time.perf_counter()
    names = candidates_of(cfg, candidates)
    out = Path(out_dir) if out_dir is not None else None
    chain = [_step(cfg, data, names, rule, out, resume, progress, search=True)]
    while len(chain) < steps:
        last = chain[-1]
        best = next((r for r in last["ranking"] if r["effect"] == last["verdict"]), None)
        names = [n for n in names if best is None or n != best["effect"]]
        if best is None or not names or at_noise_level(remaining_gap(last)):
            break
        cfg = with_selected(cfg, best["effect"], last["refit_values"][best["effect"]])
        k = len(chain) + 1
        progress(f"step {k}: {best['effect']} joins the model class; diagnosing what is left")
        chain.append(_step(cfg, data, names, rule, None if out is None else out / f"step_{k}",
                           resume, lambda m, k=k: progress(f"step {k}: {m}"), search=False))
    return dict(combined(chain), stand_in=stand_in(chain), seconds=time.perf_counter() - t0)


def stand_in(chain: list[dict]) -> dict | None:
    """The gap the named effects leave, when it is still above the noise level
    (:func:`~motorjax.diagnose.attribute.at_noise_level`): {effects, fit_noise_ratio,
    heldout_noise_ratio}; None when no effect was named or they explain the gap.

    The named effects then explain part of the gap and not its cause, and may stand in
    for one outside the library: the verdict keeps the name, and the report says so. An
    effect of the library, withheld from the class, leaves no such remainder: in the 88
    cases of the diagnosis benchmark's development and validation sets named right
    (bench/RESULTS.md), its refit brought both gaps to the noise level every time."""
    named = [c["verdict"] for c in chain if c["verdict"] in NAMES]
    if not named:
        return None
    gap = remaining_gap(chain[-1])
    if at_noise_level(gap):
        return None
    return {"effects": named, "fit_noise_ratio": gap.fit_noise_ratio,
            "heldout_noise_ratio": gap.heldout_noise_ratio}


def remaining_gap(step: dict) -> Gap:
    """The gap a step of the forward selection leaves: its named effect's refit's, or
    the step's own where it names none."""
    named = step["verdict"] in NAMES
    return Gap.from_json(step["refit_gaps"][step["verdict"]] if named else step["gap"])


def with_selected(cfg, effect: str, values: dict):
    """``cfg``'s model class with ``effect`` switched on, its fields free, and every free
    parameter starting at the refitted ``values``."""
    fields = {n.split(".", 1)[1]: v for n, v in values.items() if n.startswith(effect + ".")}
    settings = cfg.fit or FitSettings()
    free = tuple(dict.fromkeys((*settings.free, *(f"{effect}.{f}" for f in fields))))
    out = with_effect(cfg, effect, **fields)
    return dataclasses.replace(out, fit=dataclasses.replace(
        settings, free=free, initial={**settings.initial, **{n: values[n] for n in free
                                                             if n in values}}))


def combined(chain: list[dict]) -> dict:
    """One diagnosis from the steps of the forward selection: the first step's gap,
    localisation and verdict; ``selected`` the effects added; the ranking the selected
    effects' rows (each from its step) then the last step's other rows."""
    first, last = chain[0], chain[-1]
    selected = [c["verdict"] for c in chain if c["verdict"] in NAMES]
    rows = [next(r for r in c["ranking"] if r["effect"] == c["verdict"])
            for c in chain if c["verdict"] in NAMES]
    rows += [r for r in last["ranking"] if r["effect"] not in selected]
    out = {k: v for k, v in first.items() if k not in ("refit_values", "refit_gaps")}
    out.update(ranking=rows, selected=selected, steps=[
        {"model_class": c["model_class"], "candidates": c["candidates"],
         "verdict": c["verdict"], "gap": c["gap"], "ranking": c["ranking"]} for c in chain])
    return out


def _step(cfg, data, names: list, rule: str, out: Path | None, resume: bool, progress,
          search: bool) -> dict:
    """Steps 1–4 of the module docstring on ``cfg``'s model class."""
    settings = cfg.fit or FitSettings()
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    state = DiagnosisState.read(out) if resume and out is not None and \
        (out / STATE).exists() else DiagnosisState()
    seconds = state.seconds

    def save():
        if out is not None:
            state.write(out)

    if state.base is None:
        progress("base fit of the model class")
        t0 = time.perf_counter()
        res = fit(cfg, data, settings=settings, out_dir=None if out is None else out / "base",
                  resume=resume and out is not None and (out / "base" / CHECKPOINT).exists(),
                  search=search, progress=progress)
        state.base = res.to_json()
        seconds["base"] = time.perf_counter() - t0
        save()
    base_fit = state.base
    fm, values = base_point(cfg, base_fit)
    damping = fm.damping
    averages = settings.frf_averages
    saving = threading.Lock()               # parts that run side by side save the state
    progress("base point: stage Jacobians and the gap")
    t0 = time.perf_counter()
    base = base_at_point(fm, data, values, base_fit["stages"], averages, settings, state,
                         progress)
    save()
    seconds["base_point"] = time.perf_counter() - t0

    def the_gap():
        """The base point's blocks, gap, localisation, residual map and mode features."""
        t0 = time.perf_counter()
        by_role = {role: blocks(fm, data, values, role, averages) for role in (FIT, HELDOUT)}
        gap0 = gap_of(fm, data, values, base, averages, by_role[HELDOUT])
        located = {role: localize(bs, fm.features) for role, bs in by_role.items()}
        rmap = residual_map(by_role[FIT] + by_role[HELDOUT], fm.features)
        modes = mode_features(fm, data, values, frf_pairs(data, hammer_parts(cfg), FIT))
        with saving:
            seconds["base_point"] += time.perf_counter() - t0
        return gap0, located, rmap, modes

    def the_screens():
        todo = [n for n in names if n not in state.screens]
        if not todo:
            return
        progress(f"screening {', '.join(todo)} (one model with them all, at their null)")
        t0 = time.perf_counter()
        screened = screen_all(cfg, data, values, base, todo, averages, damping)
        with saving:
            state.screens.update((s.effect, s.to_json()) for s in screened)
            seconds[f"screen:{'+'.join(todo)}"] = time.perf_counter() - t0
            save()
    # side by side, one per core: the screen needs the base stages only
    (gap0, located, rmap, modes), _ = together(the_gap, the_screens)
    screens = sorted(state.screens.values(), key=lambda s: -s["screen_score"])
    screens = [s for s in screens if s["effect"] in names]
    along = [s for s in screens if s["p_value"] < PROFILE_LEVEL]
    ladders = [s for s in screens if EFFECTS[s["effect"]].ladder and s not in along]

    def profiled(s):
        """``s``'s profile along its screen step (``along``) or on its ladder, saved."""
        t0 = time.perf_counter()
        if s in along:
            progress(f"profiling {s['effect']} along its screen step")
            found = profile(cfg, data, values, base, Screen.from_json(s), averages, damping)
        else:
            progress(f"profiling {s['effect']} on its ladder {EFFECTS[s['effect']].ladder}")
            found = ladder_profile(cfg, data, values, base, s["effect"], averages, damping)
        with saving:
            state.profiles[s["effect"]] = found.to_json()
            seconds[f"profile:{s['effect']}"] = time.perf_counter() - t0
            save()
    # side by side, one per core: their seconds overlap
    side_by_side(profiled, [s for s in along + ladders if s["effect"] not in state.profiles])
    profiles = {e: p for e, p in state.profiles.items() if e in names}

    def refit_of(s) -> dict:
        """``s``'s refit, run or taken from the state (one from another start runs
        again)."""
        start = larger_estimate(s, profiles)[1]
        done = state.refits.get(s["effect"])
        if done is not None and done["start"] == start:
            return done
        progress(f"refitting {s['effect']} (screen score {s['screen_score']:.4g})")
        sc = Screen.from_json(s)
        t0 = time.perf_counter()
        try:
            vals, fm_c, kept = refit(cfg, data, values, base, sc, averages,
                                     REFIT_ITERATIONS, progress, start=start,
                                     damping=damping)
        except FitError as exc:             # e.g. no records of the stage that fits it
            entry = {"error": str(exc), "start": start, "from": None}
        else:
            entry = {"parameters": {n: vals[n] for n in sc.parameters},
                     "gap": gap_of(fm_c, data, vals, base, averages).to_json(),
                     "values": {n: float(v) for n, v in vals.items()}, "start": start,
                     "from": kept}
        with saving:                        # refits run side by side
            state.refits[s["effect"]] = entry
            seconds[f"refit:{s['effect']}"] = time.perf_counter() - t0  # failed ones too
            save()
        return state.refits[s["effect"]]

    chosen = refitted_by_rule(rule, screens, gap0.n_fit, profiles, [b.name for b in base],
                              refit_of)
    # the chosen candidates' refits only: a state may hold others (a brute force's, or
    # one chosen under an earlier rule)
    used = {s["effect"]: state.refits[s["effect"]] for s in chosen}
    done = {e: r for e, r in used.items() if "gap" in r}
    c_hat = common_overdispersion(base, [gap0] + [Gap.from_json(r["gap"]) for r in done.values()])
    qbic = {e: delta_qbic(gap0, Gap.from_json(r["gap"]), c_hat, len(r["parameters"]))
            for e, r in done.items()}
    ranking = _ranking(screens, used, qbic, gap0, profiles)
    return {"config": cfg.source, "data": data.name, "model_class": sorted(cfg.effects),
            "candidates": names, "base_fit": {"converged": base_fit["converged"],
                                              "messages": base_fit["messages"],
                                              "parameters": base_fit["parameters"]},
            "base_point": state.rebased, "gap": gap0.to_json(), "overdispersion": c_hat,
            "localization": located[FIT] + located[HELDOUT] + modes,
            "ranking": ranking, "verdict": verdict(gap0, ranking), "refit_rule": rule,
            "residual_map": {"frf": {"records": rmap["frf"][0],
                                     "bands_hz": [list(b) for b in rmap["frf"][1]],
                                     "gap_db": _nulls(rmap["frf"][2])},
                             "orders": {"orders": list(rmap["orders"][0]),
                                        "rpm": rmap["orders"][1],
                                        "error_db": _nulls(rmap["orders"][2])}},
            "seconds_by_step": dict(seconds),
            "refit_values": {e: r["values"] for e, r in done.items()},
            "refit_gaps": {e: r["gap"] for e, r in done.items()}}


def base_at_point(fm, data, values: dict, stages: list, averages: int,
                  settings: FitSettings, state: DiagnosisState, progress) -> list:
    """The :class:`~motorjax.diagnose.screen.BaseStage` of each of a fit's ``stages`` at
    the diagnosis' base point, ``values`` moved to it: the running stage re-minimised on
    the diagnosis' features (:func:`motorjax.diagnose.attribute.rebased`; its record
    kept in ``state.rebased``, taken from there on a resume), the others beside it."""
    running = [st for st in stages if st["stage"] == RUNNING.name and st["free"]]
    if running and state.rebased is None:
        # side by side, one per core: the hammer stages' residuals do not depend on the
        # running parameters the re-minimisation moves
        others = [st for st in stages if st["stage"] != RUNNING.name]
        (moved, state.rebased), rest = together(
            lambda: rebased(fm, data, values, running[0], averages, settings,
                            REFIT_ITERATIONS, progress),
            lambda: base_stages(fm, data, dict(values), others, averages))
        values.update(state.rebased["values"])
        rest.append(moved)
    else:
        values.update((state.rebased or {}).get("values", {}))
        rest = base_stages(fm, data, values, stages, averages)
    by_name = {b.name: b for b in rest}
    return [by_name[st["stage"]] for st in stages]


def base_point(cfg, base_fit: dict) -> tuple:
    """(the config's FitModel with the base fit's measured modes, every parameter's value
    at the base fit): the initial values, with the fitted ones (``base_fit``, a saved
    ``FitResult.to_json()``) over them."""
    fm = FitModel.from_config(cfg).with_damping(damping_from_json(base_fit.get("damping")))
    values = fm.initial_values()
    values.update({n: p["value"] for n, p in base_fit["parameters"].items()})
    return fm, values


def refitted_by_rule(rule: str, screens: list, n: int, profiles: dict | None,
                     fitted_stages, refit_of) -> list:
    """The screens ``rule`` refits (module docstring, step 4), in the order refitted;
    ``refit_of(screen)`` runs or resumes a refit and returns its state entry (with its
    ``gap``, or its ``error``), which the sequential rule stops on."""
    if rule == "every":
        chosen = screens
    elif rule == "top":
        chosen = chosen_for_refit(screens, n, profiles, TOP, fitted_stages)
    else:
        done = []
        for s in refit_order(screens, profiles, fitted_stages)[:TOP]:
            done.append(s)
            gap = refit_of(s).get("gap")
            if gap and explains_heldout(gap["fit_noise_ratio"], gap["heldout_noise_ratio"]):
                break
        return done
    side_by_side(refit_of, chosen)             # one per core, each from its starts
    return chosen


def fittable(screens: list, fitted_stages) -> list:
    """The screens of the candidates a stage in ``fitted_stages`` (those with fit
    records) can fit."""
    return [s for s in screens if fitting_stage(s["effect"]) in fitted_stages]


def chosen_for_refit(screens: list, n: int, profiles: dict | None, top: int,
                     fitted_stages) -> list:
    """The ``top`` best screens whatever their score, of the :func:`fittable`
    candidates, then every other one the gate passes (:func:`worth_refitting`), in that
    order (module docstring, step 4)."""
    can = fittable(screens, fitted_stages)
    first = can[:top]
    return first + [s for s in worth_refitting(can, n, profiles) if s not in first]


def refit_order(screens: list, profiles: dict | None, fitted_stages) -> list:
    """The :func:`fittable` screens by the gate's :func:`evidence`, largest first: the
    sequential rule's order (module docstring, step 4)."""
    return sorted(fittable(screens, fitted_stages), key=lambda s: -evidence(s, profiles))


def worth_refitting(screens: list, n: int, profiles: dict | None = None) -> list:
    """The screens (best score first) whose refit may name their effect: the best one
    if significant at SCREEN_LEVEL / (number of candidates), then, by :func:`evidence`,
    every one whose evidence reaches :func:`needed_decrease` (module docstring, step 4)."""
    best = [s for s in screens[:1] if s["p_value"] < SCREEN_LEVEL / len(screens)]
    ranked = sorted(screens, key=lambda s: -evidence(s, profiles))
    gated = [s for s in ranked
             if evidence(s, profiles) >= needed_decrease(len(s["parameters"]), n)]
    return best + [s for s in gated if s not in best]


def evidence(screened: dict, profiles: dict | None) -> float:
    """The decrease (noise units) a candidate's refit is judged by at the gate: the
    larger of its screen score and the decrease its profile found
    (:mod:`motorjax.diagnose.profile`), or, where the screen took any of its fields on
    a chord (``Screen.chord``), the profile's alone (0 without a profile). A chord is
    linear in θ where the cost is not, so its score can overstate what any θ reaches:
    with no defect withheld, the outer-race defect screened 28–33 (over its gate of
    19.7) and its profile found 1.9–8.0; its refit then failed the evidence test every
    time (module docstring, step 4)."""
    if screened.get("chord"):
        found = (profiles or {}).get(screened["effect"])
        return found["decrease"] if found else 0.0
    return larger_estimate(screened, profiles)[0]


def larger_estimate(screened: dict, profiles: dict | None) -> tuple[float, dict]:
    """(decrease, parameters [SI]): the larger of the two estimates of a candidate's
    decrease, its screen score or its profile's, and the point it came from (the
    screen's step, or the profile's best). A refit starts there (module docstring)."""
    found = (profiles or {}).get(screened["effect"])
    if found and found["decrease"] > screened["screen_score"]:
        return found["decrease"], found["best"]
    return screened["screen_score"], screened["step"]


def needed_decrease(k: int, n: int) -> float:
    """The χ² decrease (in noise units) a candidate of k parameters needs for ΔQBIC <
    EVIDENCE on n fit residuals: k ln n − EVIDENCE. A candidate whose screen predicts
    less is not refitted (module docstring)."""
    return k * float(np.log(n)) - EVIDENCE


def _ranking(screens: list, refits: dict, qbic: dict, gap0, profiles: dict) -> list[dict]:
    """Refitted candidates by ΔQBIC (``qbic``: effect → ΔQBIC), then the others by
    screen score."""
    rows = []
    for s in screens:
        r = refits.get(s["effect"])
        error = r.get("error") if r else None
        r = None if error else r
        after = r["gap"] if r else None
        rows.append({
            "effect": s["effect"], "screen_score": s["screen_score"], "p_value": s["p_value"],
            "screen_step": s["step"], "secant": s["secant"], "chord": s.get("chord", []),
            "profile_decrease": profiles[s["effect"]]["decrease"] if s["effect"] in profiles
            else None,
            "gap_before": gap0.fit_noise_ratio, "gap_after": after and after["fit_noise_ratio"],
            "heldout_before": gap0.heldout_noise_ratio,
            "heldout_after": after and after["heldout_noise_ratio"],
            "heldout_shrink": None if not r else heldout_shrink(gap0, Gap.from_json(after)),
            "delta_qbic": qbic.get(s["effect"]), "parameters": r and r["parameters"],
            "refit_from": r and r.get("from"), "refit_error": error})
    refitted = sorted((x for x in rows if x["delta_qbic"] is not None),
                      key=lambda x: x["delta_qbic"])
    return refitted + [x for x in rows if x["delta_qbic"] is None]



def _nulls(a) -> list:
    """A matrix as nested lists, NaN (no such line or record) as null."""
    return [[None if not np.isfinite(x) else float(x) for x in row] for row in np.asarray(a)]
