"""Screening a candidate effect at the fitted point, with no refit: the score test.

At the fit û of the model class, each stage s has residuals r_s (standardised,
:mod:`motorjax.diagnose.gap`), the Jacobian J_s = ∂r_s/∂u of its free parameters and,
for a candidate effect with parameters θ at their null value θ₀, J_θ,s = ∂r_s/∂θ. The
linearised cost with θ added is ‖r − J_u δu − J_θ θ‖²; minimising over δu leaves the
projections r⊥ = (I − P_u) r and J⊥ = (I − P_u) J_θ, P_u = J_u (J_uᵀJ_u)⁺ J_uᵀ (Rao's
efficient score: Rao 1948; Breusch & Pagan 1980 for the Lagrange-multiplier form). The
statistic is the predicted decrease of ‖r‖² in units of the noise variance,

    LM = max over θ ∈ C of  Σ_s (‖r⊥_s‖² − ‖r⊥_s + J⊥_s θ‖²) / s²_s ,

in units of the stage's dispersion under the alternative, s²_s = max(1, ‖r⊥_s +
J⊥_s θ*‖²/(m_s − n_s)): the reduced χ² the refit is predicted to reach, the ĉ_s the
refit's ΔQBIC divides by (:func:`motorjax.diagnose.attribute.common_overdispersion`).
θ* depends on the weights 1/s²_s, so s² starts at the base fit's reduced χ² and is
lowered to the alternative's until it stops moving (:func:`alternative_dispersion`).
The base fit's own reduced χ² would count the very misfit the effect explains as
noise: on a truth with a misaligned rotor, the running stage sat at 35.1 (m = 30,
n = 6) and the misalignment, which removes 681 of its 842 noise units, scored 19.4,
under the 39.0 its three parameters need; under the alternative (s² = 7.7) it is 88.5.
Under "no effect" the two dispersions agree to O(k/m). Unconstrained (C = ℝᵏ) it is the classical score
statistic sᵀ I⁻¹ s, χ²_k under "no effect". Where the null sits on a bound (a depth, a
compliance, a force: θ ≥ 0, the field's range starting at 0), C is that half-space: the
one-sided test (Silvapulle & Sen, Constrained Statistical Inference, 2005, Ch. 4), and
the p-value from χ²_k is conservative. C is also cut to the field's admissible range:
a direction the data barely see would otherwise predict a step far outside it.

**Effects that enter quadratically.** A force at a line where the model has none (a
defect, a waviness) adds power ∝ θ², so ∂r/∂θ = 0 at the null and the score is blind.
For such a field (‖∂r/∂θ‖ ≤ 10⁻³ of the secant's) the column is the secant
(r(θ₀ + δ e_i) − r(θ₀))/δ at δ = 10⁻³ × the top of its range. For r = r₀ + b θ² the
secant is b δ, and the statistic does not depend on δ: (bᵀr⊥)²/‖b⊥‖². The step the
secant model predicts, θ*_lin, is then θ* = √(δ θ*_lin) on the quadratic.

**Derivatives that hold only at the null.** A field whose exact derivative does not
predict that same secant, ‖∂r/∂θ − secant‖ > 25 % of ‖secant‖, is screened on the secant
as a chord (linear in θ). This is the joint compliance on the welded assembly: its
axisymmetric mode pairs are split by the mesh by less than a line width, the pair's
rotation has a derivative ∝ 1/Δλ that is exact at θ₀, and it saturates within 10⁻³ of
the field's range (:func:`motorjax.flexbody.parametric.eigh_broadened`). On the shipped
data the derivative was 10 × the chord there and had the opposite sign after the
projection: it said "stiffer", while every finite compliance lowers the cost.

**One model for all candidates.** The candidates are screened together: the model
class with every candidate added at its null (:func:`candidate_residuals`). An effect
at its null leaves the model exactly as it is (r(θ₀) is the base fit's residual, to
the last bit, on the benchmark), so each candidate's columns, the others at their null,
are those of the model with it alone, and its statistic uses its own columns only. What
is shared is the compiled residual: one forward pass and one forward-mode Jacobian
compiled per stage, instead of one per candidate. On the withheld-effect benchmark
(bench/RESULTS.md at 6bb3e22) a candidate's running residual and its Jacobian took about 30 s to
compile, against 1–3 s and 3–6 s to evaluate; the five running candidates' screens
went from 240 s to 112 s in a fresh process, their statistics equal to 1e-9.

Cost: per stage, one forward-mode Jacobian of the k parameters of the candidates acting
on it (J_u and r are the base fit's, shared by every candidate), plus one residual per
field for its secant.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np
from scipy.optimize import lsq_linear
from scipy.stats import chi2

from motorjax.effects import EFFECTS, STRUCTURAL, with_effect
from motorjax.diagnose.gap import stage_residual
from motorjax.fit.job import RUNNING, jvals, stages
from motorjax.fit.model import FitModel
from motorjax.json_record import JSONRecord
from motorjax.least_squares import compiled
from motorjax.parameters import PARAMETERS, internal_values

SECANT_STEP = 1e-3        # δ as a fraction of the top of the field's range
ZERO_SCORE = 1e-3         # ‖∂r/∂θ‖ below this × the secant's: the field enters quadratically
CHORD_MISMATCH = 0.25     # ‖∂r/∂θ − secant‖ above this × ‖secant‖: screened on the chord


@dataclass(frozen=True)
class BaseStage:
    """One stage of the base fit: its name, free parameters, û (internal), residual r
    and Jacobian J_u at û."""

    name: str
    free: tuple
    u: np.ndarray
    r: np.ndarray
    jac: np.ndarray

    @property
    def dof(self) -> int:
        """m − n: the residuals less the free parameters (at least 1)."""
        return max(self.r.size - len(self.free), 1)


@dataclass(frozen=True)
class Screen(JSONRecord):
    effect: str
    parameters: tuple       # the effect's parameters ("EFFECT.FIELD"), its null fields
    screen_score: float     # LM (module docstring)
    p_value: float          # χ²_k survival (conservative where one-sided)
    step: dict              # θ* [SI]: where the linearised problem puts the effect
    secant: tuple           # fields screened by the secant (quadratic entry)
    stages: tuple           # the stages the effect acts on
    chord: tuple = ()       # fields screened by the chord (derivative valid at θ₀ only)


def effect_stages(effect: str, cfg=None) -> tuple[str, ...]:
    """The stages an effect acts on: a structural one changes the housing's structure,
    which every stage of ``cfg`` measures (:func:`motorjax.fit.job.stages`; the Atlas'
    by default), the others the running motor only."""
    if effect not in STRUCTURAL:
        return (RUNNING.name,)
    return tuple(s.name for s in stages(cfg))


def screened_names(effect: str) -> tuple[str, ...]:
    """The parameters the screen moves off the null: the effect's null fields (the
    others, an angle or a width, have no effect at the null)."""
    return tuple(f"{effect}.{f}" for f in EFFECTS[effect].null_fields)


def base_stages(fm: FitModel, data, values: dict, stages: list, averages: int) -> list:
    """:class:`BaseStage` of each stage of a fit's ``stages`` (fit.json's entries)."""
    out = []
    for st in stages:
        free = tuple(st["free"])
        u = internal_values(free, values)
        fixed = jvals({k: v for k, v in values.items() if k not in free})
        # compiled whole: op by op, a stage's forward-mode Jacobian traces and compiles
        # each small operation of the FE reduction apart (44 s against 20 s, the shipped
        # components stage)
        res, jac = compiled(stage_residual(fm, st["stage"], data, list(free), fixed, averages))
        out.append(BaseStage(st["stage"], free, u, np.asarray(res(jnp.asarray(u))),
                             np.asarray(jac(jnp.asarray(u)))))
    return out


def with_effects(cfg, effects):
    """``cfg`` with every effect of ``effects`` switched on at its null values."""
    for effect in effects:
        cfg = with_effect(cfg, effect)
    return cfg


def candidate_residuals(cfg, data, values: dict, base: list, effects, averages: int,
                        damping: dict | None = None):
    """(names, specs, θ₀, [(stage, r(θ), columns)]) of one model: the model class with
    every effect of ``effects`` added at its null values. θ is all their screened
    parameters, in order; r(θ) is the residual of a stage some of them act on, the
    model class's parameters at the fitted ``values``, and ``columns`` are the indices
    of θ of the effects that act on it. An effect at its null leaves the model as it
    is, so r(θ₀) is the base fit's residual, and r along the columns of one effect,
    the others at their null, is that effect's alone: the candidates share one model,
    one compiled residual and one forward pass per stage. ``damping``: the base fit's
    measured modes (:meth:`motorjax.fit.FitResult.mode_damping`), which every candidate
    model keeps."""
    effects = tuple(effects)
    names = tuple(n for e in effects for n in screened_names(e))
    fm = FitModel.from_config(with_effects(cfg, effects)).with_damping(damping or {})
    specs = [PARAMETERS[n] for n in names]
    theta0 = np.asarray([p.read(fm.cfg) for p in specs])
    out = []
    for b in base:
        columns = [i for i, p in enumerate(specs) if b.name in effect_stages(p.effect, fm.cfg)]
        if not columns:
            continue
        fixed = {k: v for k, v in values.items() if k not in b.free}

        def r_of(theta, b=b, fixed=fixed):
            vals = jvals(fixed)
            vals.update(dict(zip(names, theta)))
            return stage_residual(fm, b.name, data, list(b.free), vals, averages)(
                jnp.asarray(b.u))

        out.append((b, r_of, np.asarray(columns)))
    return names, specs, theta0, out


def effect_columns(cfg, data, values: dict, base: list, effects, averages: int,
                   damping: dict | None = None) -> tuple:
    """(names, specs, θ₀, [(stage, r₀, columns, J_θ)], secant, chord) for the screen of
    ``effects`` together (:func:`candidate_residuals`): per stage, r₀, the indices of
    θ that act on it and their columns, each the derivative, or the secant where the
    field enters quadratically or its derivative holds only at the null (module
    docstring). One
    forward-mode Jacobian per stage, its primal r₀ with it, and one residual per field
    for its secant."""
    names, specs, theta0, acting = candidate_residuals(cfg, data, values, base, effects,
                                                       averages, damping)
    delta = SECANT_STEP * np.asarray([p.hi for p in specs])
    stages, secant, chord = [], set(), set()
    for b, r_of, cols in acting:
        def r_cols(t, r_of=r_of, cols=cols):
            r = r_of(jnp.asarray(theta0).at[cols].set(t))
            return r, r
        j_theta, r0 = jax.jacfwd(r_cols, has_aux=True)(jnp.asarray(theta0[cols]))
        j_theta, r0 = np.array(j_theta), np.asarray(r0)       # writable: secant columns
        for c, i in enumerate(cols):
            step = theta0.copy()
            step[i] += delta[i]
            sec = (np.asarray(r_of(jnp.asarray(step))) - r0) / delta[i]
            if np.linalg.norm(j_theta[:, c]) <= ZERO_SCORE * np.linalg.norm(sec):
                j_theta[:, c] = sec
                secant.add(names[i])
            elif np.linalg.norm(j_theta[:, c] - sec) > CHORD_MISMATCH * np.linalg.norm(sec):
                j_theta[:, c] = sec
                chord.add(names[i])
        stages.append((b, r0, cols, j_theta))
    # a field quadratic in one stage and a chord in another: a chord
    return names, specs, theta0, stages, secant - chord, chord


def screen_all(cfg, data, values: dict, base: list, effects, averages: int,
               damping: dict | None = None) -> list:
    """The score test (:class:`Screen`) of each of ``effects`` (none in ``cfg``'s model
    class) at the fitted ``values`` (module docstring), from one model that has them
    all (:func:`effect_columns`). Each effect's statistic uses its own columns only,
    the others at their null: the same test as screening it alone."""
    names, specs, theta0, stages, secant, chord = effect_columns(cfg, data, values, base,
                                                                 effects, averages, damping)
    delta = SECANT_STEP * np.asarray([p.hi for p in specs])
    # within the field's admissible range: θ₀ + θ ∈ [lo, hi]; a field whose range starts
    # at its null (Parameter.null_is_lower_bound) or that enters quadratically (the
    # secant's variable is θ²/δ) moves the residuals one way only
    is_sec = np.asarray([n in secant for n in names])
    lo = np.asarray([0.0 if p.null_is_lower_bound else p.lo for p in specs]) - theta0
    hi = np.asarray([p.hi for p in specs]) - theta0
    lo, hi = np.where(is_sec, 0.0, lo), np.where(is_sec, hi ** 2 / delta, hi)
    out = []
    for effect in effects:
        own = [i for i, p in enumerate(specs) if p.effect == effect]
        acting = [(b, r0, np.isin(cols, own), j_theta) for b, r0, cols, j_theta in stages
                  if np.isin(cols, own).any()]
        rows = [(r0, b.jac, j_theta[:, mine], b.dof) for b, r0, mine, j_theta in acting]
        theta_lin, statistic = score_statistic(rows, lo[own], hi[own]) if rows \
            else (np.zeros(len(own)), 0.0)
        step = {names[i]: float(np.sqrt(delta[i] * max(theta_lin[c], 0.0))
                                if names[i] in secant else theta0[i] + theta_lin[c])
                for c, i in enumerate(own)}
        out.append(Screen(effect, tuple(names[i] for i in own), statistic,
                          float(chi2.sf(statistic, len(own))), step,
                          tuple(sorted(names[i] for i in own if names[i] in secant)),
                          tuple(b.name for b, *_ in acting),
                          tuple(sorted(names[i] for i in own if names[i] in chord))))
    return out


DISPERSION_TOL = 1e-6      # relative change of s² at which its iteration stops
DISPERSION_ITERATIONS = 50


def score_statistic(stages, lo, hi) -> tuple[np.ndarray, float]:
    """(θ*, LM) of the module docstring for stages [(r, J_u, J_θ, m − n)] and the box
    lo ≤ θ ≤ hi, at the dispersions under the alternative (:func:`alternative_dispersion`;
    m − n = ∞: the residuals are in noise units already, s² = 1)."""
    projected = []
    for r0, j_u, j_theta, dof in stages:
        proj = j_u @ np.linalg.pinv(j_u) if j_u.size else np.zeros((r0.size, r0.size))
        projected.append((r0 - proj @ r0, j_theta - proj @ j_theta, dof))
    s2 = np.asarray([max(1.0, float(r @ r) / dof) for r, _, dof in projected])
    theta = _bounded_step(projected, s2, lo, hi)
    for _ in range(DISPERSION_ITERATIONS):
        new = np.minimum(s2, alternative_dispersion(projected, theta))
        if np.all(s2 - new <= DISPERSION_TOL * s2):
            break
        s2 = new
        theta = _bounded_step(projected, s2, lo, hi)
    return theta, float(sum((r @ r - np.sum((r + j @ theta) ** 2)) / c
                            for (r, j, _), c in zip(projected, s2)))


def alternative_dispersion(projected, theta) -> np.ndarray:
    """s²_s = max(1, ‖r⊥_s + J⊥_s θ‖²/(m_s − n_s)) for ``projected`` [(r⊥, J⊥, m − n)]:
    the reduced χ² the linearised refit reaches at θ. Iterated from the base fit's
    reduced χ² and never raised, s² decreases to a fixed point (it is bounded by 1)."""
    return np.asarray([max(1.0, float(np.sum((r + j @ theta) ** 2)) / dof)
                       for r, j, dof in projected])


def _bounded_step(projected, s2, lo, hi) -> np.ndarray:
    """θ* = argmin Σ_s ‖r⊥_s + J⊥_s θ‖²/s²_s over lo ≤ θ ≤ hi (columns scaled to unit
    norm for the solver)."""
    r = np.concatenate([r / np.sqrt(c) for (r, _, _), c in zip(projected, s2)])
    j = np.concatenate([j / np.sqrt(c) for (_, j, _), c in zip(projected, s2)])
    norm = np.linalg.norm(j, axis=0)
    norm[norm == 0] = 1.0
    return lsq_linear(j / norm, -r, bounds=(lo * norm, hi * norm), method="bvls").x / norm
