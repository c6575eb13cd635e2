"""The cost along a screen's step: how far the first-order prediction holds.

The score test (:mod:`motorjax.diagnose.screen`) predicts the χ² decrease of a candidate
to first order at its null. For a large effect on a nonlinear feature it falls short,
and the refit gate (:func:`motorjax.diagnose.job.needed_decrease`) then drops the very
effect that is there. On the withheld-effect benchmark (bench/RESULTS.md at 6bb3e22), a 1 µm,
8-wave outer-race waviness: from 0.3 to 1 µm (+10.5 dB) the 3×BPFO line grew by 34 dB,
a harmonic pattern the tangent at the null does not have. The waviness screened 9.4
(45.7 at 0.3 µm), under the 19.7 its one parameter needs, against the outer-race
defect's 93, and the defect was named. Along the step the cost falls by 317 noise
units, at 0.81 µm; refitted from there, the waviness is named (1.02 µm, ΔQBIC
−16 899 against the defect's −15 392, held-out shrink 96 %).

So a screen significant at PROFILE_LEVEL is followed along its own step θ* by the
nonlinear cost, at the fitted point (the model class's parameters fixed):

    D(t) = Σ_s (‖r_s(θ₀)‖² − ‖r_s(θ₀ + t (θ* − θ₀))‖²) / ĉ_s(t),
    ĉ_s(t) = max(1, ‖r_s(θ₀ + t (θ* − θ₀))‖² / (m_s − n_s)),

in the screen's units (the reduced χ² reached, as the score statistic's s²_s). t runs
over powers of PROFILE_FACTOR from 1, up while D grows and the step is inside the
field's range, else down while it grows (:func:`largest_on_scale`), PROFILE_POINTS
evaluations at most. max_t D is a lower bound of the refit's decrease (the model
class's parameters do not move), the score statistic a first-order estimate of it;
the gate takes the larger, and the refit starts where the larger came from.

**What it cannot do.** When the model class's parameters have taken up the effect, no
point of the effect alone lowers the cost at the fitted point. On the benchmark, at
the withheld values themselves: a 0.2 rad contact-angle change, D = −20 (−12 with the
class's parameters moved to first order, by the base Jacobian's projection); the
rotor's EM forces at 100 µm eccentricity, D = −17 (−9). A search along each field as
well as along the step (one sweep of a coordinate pattern search) finds no more in
either case, so the profile goes along the step alone; the refit alone can tell those.

**The ladder.** An effect whose signature's power grows as its field squared (a race or
ball bump: the lines of its impacts) has a zero derivative at its null, so its screen
scores 0 and its step is nowhere. Such an effect declares a ladder of values
(``AbstractEffect.ladder``), and when its screen is not significant D is evaluated at
each rung instead (:func:`ladder_profile`): the field at the rung, the others at their
values. On the CWRU outer-race record 135 the outer-race bump screened 0 and reached
its largest D at 2 µm.

Cost: one residual per stage the effect acts on and per point, no Jacobian (a running
candidate ≈ 2 s a point).
"""

from __future__ import annotations

from dataclasses import dataclass

import jax.numpy as jnp
import numpy as np

from motorjax.diagnose.screen import candidate_residuals
from motorjax.effects import EFFECTS
from motorjax.json_record import JSONRecord

PROFILE_LEVEL = 0.05      # a screen whose p-value is under this is profiled
PROFILE_FACTOR = 3.0      # ratio between successive scales t
PROFILE_POINTS = 10       # residual evaluations at most per candidate


@dataclass(frozen=True)
class Profile(JSONRecord):
    """The decrease D(t) (noise units) at the scales ``t`` evaluated, the largest and
    the parameters [SI] where it is reached (module docstring)."""

    effect: str
    scales: tuple
    decreases: tuple
    decrease: float
    best: dict


def largest_on_scale(decrease, t_max: float, factor: float = PROFILE_FACTOR,
                     points: int = PROFILE_POINTS) -> dict:
    """{t: decrease(t)} over t = factor^k from k = 0: upwards while the decrease grows
    and t ≤ t_max (beyond it every field sits on its bound), else downwards while it
    grows; ``points`` evaluations at most."""
    seen = {1.0: decrease(1.0)}
    t_up = factor
    if t_up <= t_max * factor and len(seen) < points:
        seen[t_up] = decrease(t_up)
    going_up = len(seen) > 1 and seen[t_up] > seen[1.0]
    t = t_up if going_up else 1.0
    while len(seen) < points:
        nxt = t * factor if going_up else t / factor
        if going_up and nxt > t_max * factor:
            break
        seen[nxt] = decrease(nxt)
        if seen[nxt] <= seen[t]:
            break
        t = nxt
    return seen


def decrease_from(acting: list, theta0):
    """θ ↦ D at θ (module docstring) over the ``acting`` [(stage, r_of)], against θ₀."""
    r0 = [np.asarray(r_of(jnp.asarray(theta0))) for _, r_of in acting]

    def decrease(theta):
        total = 0.0
        for (b, r_of), r_null in zip(acting, r0):
            r = np.asarray(r_of(jnp.asarray(theta)))
            total += (r_null @ r_null - r @ r) / max(1.0, float(r @ r) / b.dof)
        return float(total) if np.isfinite(total) else -np.inf
    return decrease


def profile(cfg, data, values: dict, base: list, screened, averages: int,
            damping: dict | None = None) -> Profile:
    """D(t) along ``screened``'s step (a :class:`~motorjax.diagnose.screen.Screen`) at
    the fitted ``values`` (module docstring)."""
    names, specs, theta0, acting = candidate_residuals(cfg, data, values, base,
                                                       [screened.effect], averages, damping)
    acting = [(b, r_of) for b, r_of, _ in acting]
    step = np.asarray([screened.step[n] for n in names])
    lo = np.asarray([min(p.lo, t0) for p, t0 in zip(specs, theta0)])
    hi = np.asarray([p.hi for p in specs])
    direction = step - theta0
    decrease_at = decrease_from(acting, theta0)

    def theta_at(t):
        return np.clip(theta0 + t * direction, lo, hi)

    def decrease(t):
        return decrease_at(theta_at(t))

    moving = np.abs(direction) > 0
    room = np.where(direction > 0, hi - theta0, theta0 - lo)
    t_max = float(np.max(room[moving] / np.abs(direction[moving]))) if moving.any() else 1.0
    seen = largest_on_scale(decrease, t_max)
    scales = sorted(seen)
    t_best = max(scales, key=lambda t: seen[t])
    best = theta_at(t_best) if seen[t_best] > 0 else step
    return Profile(screened.effect, tuple(scales), tuple(seen[t] for t in scales),
                   max(0.0, seen[t_best]), {n: float(v) for n, v in zip(names, best)})


def ladder_profile(cfg, data, values: dict, base: list, effect: str, averages: int,
                   damping: dict | None = None) -> Profile:
    """D at each rung of ``effect``'s ladder (module docstring) at the fitted ``values``;
    its ``scales`` are the rungs [SI]."""
    names, _, theta0, acting = candidate_residuals(cfg, data, values, base, [effect],
                                                   averages, damping)
    if len(names) != 1:
        raise ValueError(f"{effect}: a ladder needs one null field, got {names}")
    decrease = decrease_from([(b, r_of) for b, r_of, _ in acting], theta0)
    rungs = tuple(EFFECTS[effect].ladder)
    found = {v: decrease(np.asarray([v])) for v in rungs}
    best = max(rungs, key=lambda v: found[v])
    return Profile(effect, rungs, tuple(found[v] for v in rungs), max(0.0, found[best]),
                   {names[0]: float(best if found[best] > 0 else theta0[0])})
