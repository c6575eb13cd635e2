"""Levenberg–Marquardt with a checkpoint after every iteration: the one least-squares
solver of motorjax (the fit's stages, the diagnosis' refits, the flexbody calibration;
docs/decisions/0002-one-levenberg-marquardt.md).

Minimises ½‖r(u)‖² over the internal variables u (see :mod:`motorjax.parameters`):
the Jacobian J = ∂r/∂u comes from JAX (forward mode, one JVP per parameter); the
step solves (JᵀJ + λ diag(JᵀJ)) δ = −Jᵀr (Marquardt's scaling; Nocedal & Wright,
Numerical Optimization, 2006, Sec. 10.3). A step that lowers the cost is accepted
and λ is divided by 3; otherwise λ is multiplied by 4 and the step retried.
Convergence: an accepted step lowering the cost by less than ``tol`` (relative), a
vanishing gradient, or, where ``edm_tol`` is given (standardised residuals, the cost
½χ²), an estimated distance to the minimum EDM = rᵀJ(JᵀJ)⁺Jᵀr [χ²] below it: twice
the cost the Gauss–Newton step would still remove, Minuit's measure, which MIGRAD
stops on at EDM < 0.002·tolerance·UP = 2·10⁻⁴ for χ² at its default tolerance 0.1
(:data:`MINUIT_EDM`; F. James, MINUIT Reference Manual, CERN D506, 1994; Minuit2's
VariableMetricBuilder). No step lowering the cost even at large λ ends the run too. A
residual or Jacobian holding NaN or inf stops the run with :class:`NonFiniteError`
(never a NaN step, nor a "local minimum" that is none). The state after every iteration
is handed to ``checkpoint(state)``; passing that state back as ``resume`` continues
exactly where the run stopped (the iteration is deterministic).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import jax
import jax.numpy as jnp
import numpy as np

from motorjax.json_record import JSONRecord
from motorjax.threads import side_by_side


MINUIT_EDM = 2e-4     # χ² units: Minuit's EDM at MIGRAD's default tolerance (docstring)


@dataclass
class LMState(JSONRecord):
    u: list
    lam: float = 1e-2
    iteration: int = 0
    cost: float = float("nan")
    evaluations: int = 0           # residual evaluations
    jacobians: int = 0             # Jacobian evaluations
    converged: bool = False
    reason: str = ""
    history: list = field(default_factory=list)


class NonFiniteError(FloatingPointError):
    """The residual or the Jacobian holds NaN or inf; ``columns``: the Jacobian's
    non-finite columns (the parameters' positions), empty for the residual."""

    def __init__(self, what: str, iteration: int, columns=()):
        self.what, self.iteration, self.columns = what, iteration, tuple(columns)
        where = f" in column(s) {list(self.columns)}" if self.columns else ""
        super().__init__(f"the {what} holds NaN or inf{where} at iteration {iteration}")


def _finite_jacobian(j: np.ndarray, iteration: int) -> np.ndarray:
    bad = np.flatnonzero(~np.all(np.isfinite(j), axis=0))
    if bad.size:
        raise NonFiniteError("Jacobian", iteration, bad.tolist())
    return j


def reduced_chi2(cost: float, n_residuals: int, n_free: int) -> float:
    """χ²/(m − n) of a fit whose cost is ½χ² = ½‖r‖² over m residuals and n free
    parameters (the degrees of freedom at least 1)."""
    return 2.0 * cost / max(n_residuals - n_free, 1)


def estimated_distance(a: np.ndarray, g: np.ndarray) -> float:
    """EDM = gᵀ A⁺ g [χ²] for A = JᵀJ, g = Jᵀr (the pseudo-inverse: a parameter the
    residual does not see adds nothing)."""
    return float(g @ np.linalg.lstsq(a, g, rcond=None)[0])


def compiled(residual, at=None) -> tuple:
    """(jit(r), jit(∂r/∂u)): build them once for a problem fitted from several starts
    and pass them to :func:`levenberg_marquardt` each time; every new ``jax.jacfwd``
    wrapper is traced and compiled again (6 s per start for the main job's components
    stage, 15 s for its running stage's Jacobian). ``at``: a u of the problem's shape,
    at which both are compiled now, side by side (:mod:`motorjax.threads`), so that
    starts run in threads do not each compile them."""
    functions = jax.jit(residual), jax.jit(jax.jacfwd(residual))
    if at is None:
        return functions
    u = jnp.asarray(at)
    return tuple(side_by_side(lambda f: f.lower(u).compile(), functions))


def levenberg_marquardt(residual, u0, *, max_iterations: int = 25, tol: float = 1e-6,
                        edm_tol: float | None = None, resume: LMState | None = None,
                        checkpoint=None, progress=None, max_retries: int = 8,
                        functions=None) -> tuple[LMState, np.ndarray]:
    """Run LM on ``residual(u) -> r``; returns (final state, Jacobian at the solution).
    ``edm_tol``: stop once the EDM falls below it (χ² units; only for residuals divided
    by their standard errors). ``functions``: :func:`compiled` of ``residual``, if
    already built."""
    res_fn, jac_fn = functions if functions is not None else compiled(residual)
    st = resume if resume is not None else LMState(u=[float(x) for x in np.asarray(u0)])
    u = np.asarray(st.u, dtype=float)
    r = np.asarray(res_fn(jnp.asarray(u)))
    st.evaluations += 1
    st.cost = 0.5 * float(r @ r)
    if not np.isfinite(st.cost):
        raise NonFiniteError("residual", st.iteration)
    if not st.history:
        st.history.append({"iteration": 0, "cost": st.cost, "u": list(u)})
    j = _finite_jacobian(np.asarray(jac_fn(jnp.asarray(u))), st.iteration)
    st.jacobians += 1
    while not st.converged and st.iteration < max_iterations:
        g = j.T @ r
        a = j.T @ j
        if np.linalg.norm(g, np.inf) < 1e-12 * max(1.0, st.cost):
            st.converged, st.reason = True, "gradient vanished"
            break
        if edm_tol is not None and estimated_distance(a, g) < edm_tol:
            st.converged, st.reason = True, "estimated distance to the minimum below tolerance"
            break
        accepted = False
        for _ in range(max_retries):
            d = np.diag(a).copy()
            d[d <= 0] = 1e-12
            delta = np.linalg.solve(a + st.lam * np.diag(d), -g)
            u_new = u + delta
            r_new = np.asarray(res_fn(jnp.asarray(u_new)))
            st.evaluations += 1
            cost_new = 0.5 * float(r_new @ r_new)
            if np.isfinite(cost_new) and cost_new < st.cost:
                accepted = True
                break
            st.lam *= 4.0
        st.iteration += 1
        if not accepted:
            at_rounding = st.cost <= 1e-12 * max(st.history[0]["cost"], 1e-300)
            st.converged, st.reason = True, ("residual at rounding level" if at_rounding
                                             else "no step lowers the cost (local minimum)")
            break
        decrease = (st.cost - cost_new) / max(st.cost, 1e-300)
        u, r, st.cost = u_new, r_new, cost_new
        st.u = [float(x) for x in u]
        st.lam = max(st.lam / 3.0, 1e-12)
        st.history.append({"iteration": st.iteration, "cost": st.cost, "u": list(st.u)})
        if decrease < tol:
            st.converged, st.reason = True, "relative cost decrease below tolerance"
            j = None
        else:
            j = _finite_jacobian(np.asarray(jac_fn(jnp.asarray(u))), st.iteration)
            st.jacobians += 1
        if progress is not None:
            progress(st)
        if checkpoint is not None:
            checkpoint(st)
    if not st.converged:
        st.reason = f"iteration cap ({max_iterations}) reached"
    if j is None:
        j = _finite_jacobian(np.asarray(jac_fn(jnp.asarray(u))), st.iteration)
    return st, j
