"""Calibrate material moduli to measured natural frequencies by gradients.

Residuals (one per paired measured mode k):

    r_k(θ) = (f_model,j(k)(θ) − f_meas,k) / f_meas,k,

over the free moduli θ_p = log E_p (positive by construction), solved by optimistix's
Levenberg–Marquardt with the Jacobian from JAX (through :func:`eigh_broadened`).

Mode pairing is explicit: ``pairing[k]`` is the elastic model mode (0 = first elastic)
paired with measured mode k. :func:`pair_by_frequency` proposes a one-to-one pairing
that minimises Σ |ln(f_model/f_meas)| (Hungarian assignment) among the model modes a
test could see, and the result reports the pairing it used.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax.numpy as jnp
import numpy as np
import optimistix as optx
from scipy.optimize import linear_sum_assignment

from motorjax.flexbody.parametric import ParametricFlexbody


def pair_by_frequency(model_hz, measured_hz, candidates=None) -> list[int]:
    """One-to-one pairing measured → model mode minimising Σ |ln(f_model/f_meas)|.

    candidates: indices of the model modes eligible (e.g. excluding a mode the test
    cannot excite); default all.
    """
    model_hz = np.asarray(model_hz, dtype=float)
    idx = np.arange(model_hz.size) if candidates is None else np.asarray(candidates)
    cost = np.abs(np.log(model_hz[idx][None, :] / np.asarray(measured_hz, float)[:, None]))
    rows, cols = linear_sum_assignment(cost)
    out = [0] * len(measured_hz)
    for r, c in zip(rows, cols):
        out[r] = int(idx[c])
    return out


@dataclass(frozen=True)
class Calibration:
    """Result: calibrated moduli [Pa], the pairing and a frequency table."""

    modulus: dict
    pairing: list
    measured_hz: np.ndarray
    model_hz_before: np.ndarray
    model_hz_after: np.ndarray
    converged: bool
    iterations: int

    @property
    def error_percent(self) -> np.ndarray:
        return 100.0 * (self.model_hz_after / self.measured_hz - 1.0)

    def table(self, title: str = "") -> str:
        """Markdown table in the style of the thesis' Tables 4.2–4.5."""
        lines = [f"**{title}**", ""] if title else []
        lines += ["| mode | measured (Hz) | model mode | before (Hz) | after (Hz) | error (%) |",
                  "|---|---|---|---|---|---|"]
        for k, (m, j, b, a, e) in enumerate(zip(self.measured_hz, self.pairing,
                                                 self.model_hz_before, self.model_hz_after,
                                                 self.error_percent)):
            lines.append(f"| {k + 1} | {m:.0f} | {j + 1} | {b:.0f} | {a:.0f} | {e:+.2f} |")
        return "\n".join(lines)


def calibrate(body: ParametricFlexbody, modulus: dict, density: dict, measured_hz, *,
              free: tuple[str, ...], pairing=None, candidates=None, max_steps: int = 50,
              rtol: float = 1e-10, atol: float = 1e-12) -> Calibration:
    """Fit the moduli of the ``free`` materials to ``measured_hz`` (see module docstring)."""
    for m in free:
        if m not in body.materials:
            raise ValueError(f"free material {m!r} is not in the model; expected one of "
                             f"{list(body.materials)}")
    measured = np.asarray(measured_hz, dtype=float)
    n_model = int(measured.size + 6)
    e0 = jnp.array([modulus[m] for m in body.materials])
    rho = jnp.array([density[m] for m in body.materials])
    free_idx = jnp.array([body.materials.index(m) for m in free])

    def model_hz(log_e):
        e = e0.at[free_idx].set(jnp.exp(log_e))
        return body.natural_frequencies_hz(e, rho, n_model)

    x0 = jnp.log(e0[free_idx])
    before = np.asarray(model_hz(x0))
    if pairing is None:
        pairing = pair_by_frequency(before, measured, candidates)
    pair = jnp.asarray(pairing)
    meas = jnp.asarray(measured)

    def residual(log_e, _):
        return (model_hz(log_e)[pair] - meas) / meas

    sol = optx.least_squares(residual, optx.LevenbergMarquardt(rtol=rtol, atol=atol), x0,
                             max_steps=max_steps, throw=False)
    after = np.asarray(model_hz(sol.value))
    fitted = dict(modulus)
    for m, v in zip(free, np.exp(np.asarray(sol.value))):
        fitted[m] = float(v)
    return Calibration(fitted, list(pairing), measured, before[np.asarray(pairing)],
                       after[np.asarray(pairing)],
                       bool(sol.result == optx.RESULTS.successful),
                       int(sol.stats["num_steps"]))

