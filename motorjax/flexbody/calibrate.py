"""Calibrate material moduli to measured natural frequencies by gradients.

Residuals (one per paired measured mode k):

    r_k(θ) = (f_model,j(k)(θ) − f_meas,k) / f_meas,k,

over the free moduli θ_p = log E_p (positive by construction), solved by optimistix's
Levenberg–Marquardt with the Jacobian from JAX (through :func:`eigh_broadened`).

Mode pairing is explicit: ``pairing[k]`` is the elastic model mode (0 = first elastic)
paired with measured mode k. :func:`pair_by_frequency` proposes an order-preserving
one-to-one pairing that minimises Σ |ln(f_model/f_meas)| among the model modes a test
could see; the calibration re-pairs at the fitted moduli until the pairing is stable,
and the result reports the pairing it used.
"""

from __future__ import annotations

import argparse
import json
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path

import jax.numpy as jnp
import numpy as np
import optimistix as optx

from motorjax.flexbody.parametric import ParametricFlexbody


def pair_by_frequency(model_hz, measured_hz, candidates=None) -> list[int]:
    """Order-preserving one-to-one pairing measured → model mode minimising
    Σ |ln(f_model/f_meas)| (dynamic programming over the ascending lists).

    Without measured mode shapes (no MAC) the order of the modes is the one thing a
    frequency list tells, so the k-th measured mode pairs with a later model mode than
    the (k−1)-th. candidates: indices of the model modes eligible (e.g. excluding
    modes the test cannot excite); default all.
    """
    model_hz = np.asarray(model_hz, dtype=float)
    measured = np.asarray(measured_hz, dtype=float)
    idx = np.arange(model_hz.size) if candidates is None else np.asarray(candidates)
    idx = idx[np.argsort(model_hz[idx], kind="stable")]
    order = np.argsort(measured, kind="stable")
    n, m = measured.size, idx.size
    if m < n:
        raise ValueError(f"{n} measured modes but only {m} candidate model modes")
    cost = np.abs(np.log(model_hz[idx][None, :] / measured[order][:, None]))
    best = np.full((n + 1, m + 1), np.inf)
    best[0, :] = 0.0
    for i in range(1, n + 1):
        for j in range(i, m + 1):
            best[i, j] = min(best[i, j - 1], best[i - 1, j - 1] + cost[i - 1, j - 1])
    out = [0] * n
    j = m
    for i in range(n, 0, -1):
        while best[i, j] == best[i, j - 1]:
            j -= 1
        out[order[i - 1]] = int(idx[j - 1])
        j -= 1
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
    for group in (pairing, candidates):
        if group is not None:
            n_model = max(n_model, int(max(group)) + 1)
    e0 = jnp.array([modulus[m] for m in body.materials])
    rho = jnp.array([density[m] for m in body.materials])
    free_idx = jnp.array([body.materials.index(m) for m in free])

    def model_hz(log_e):
        e = e0.at[free_idx].set(jnp.exp(log_e))
        return body.natural_frequencies_hz(e, rho, n_model)

    x0 = jnp.log(e0[free_idx])
    before = np.asarray(model_hz(x0))
    meas = jnp.asarray(measured)

    def residual(log_e, pair):
        return (model_hz(log_e)[pair] - meas) / meas

    solver = optx.LevenbergMarquardt(rtol=rtol, atol=atol)
    fixed = pairing is not None
    pairing = list(pairing) if fixed else pair_by_frequency(before, measured, candidates)
    x = x0
    for _ in range(1 if fixed else 5):      # re-pair at the fitted moduli until stable
        sol = optx.least_squares(residual, solver, x, args=jnp.asarray(pairing),
                                 max_steps=max_steps, throw=False)
        x = sol.value
        after = np.asarray(model_hz(x))
        new = pairing if fixed else pair_by_frequency(after, measured, candidates)
        if new == pairing:
            break
        pairing = new
    fitted = dict(modulus)
    for m, v in zip(free, np.exp(np.asarray(sol.value))):
        fitted[m] = float(v)
    return Calibration(fitted, list(pairing), measured, before[np.asarray(pairing)],
                       after[np.asarray(pairing)],
                       bool(sol.result == optx.RESULTS.successful),
                       int(sol.stats["num_steps"]))



FREE_MATERIALS = {"KT": ("KT", "KT skirt"), "KTA": ("KTA", "KTA skirt"), "stator": ("steel", "armature")}


def in_plane_modes(body: ParametricFlexbody, modulus, density, n_modes: int,
                   nodes=None, threshold: float = 0.5) -> list[int]:
    """Elastic modes whose motion at ``nodes`` (default: the armature centres) is mostly
    in the stator plane (axial share of the squared displacement < ``threshold``): the
    modes a radial/tangential hammer test sees."""
    _, phi = body.modes(jnp.asarray(modulus), jnp.asarray(density))
    names = nodes or [n for n in body.node_names if n.startswith("armature")]
    idx = np.asarray(body.node_dofs)[[body.node_names.index(n) for n in names]]
    shapes = np.asarray(phi)[idx][:, :, 6:6 + n_modes]         # (nodes, 3, modes)
    axial = (shapes[:, 2] ** 2).sum(0) / (shapes**2).sum((0, 1))
    return [int(i) for i in np.flatnonzero(axial < threshold)]


def main(argv: list[str] | None = None) -> int:
    """``python -m motorjax.flexbody.calibrate CONFIG --part {KT,KTA,stator}``: fit the
    part's moduli to its measured frequencies (``--reference``, default the thesis'
    Tables 4.2–4.4 in data/atlas_reference.toml) and print the table and the moduli."""
    from motorjax.config import load_config
    from motorjax.flexbody.housing import load_part

    parser = argparse.ArgumentParser(prog="python -m motorjax.flexbody.calibrate",
                                     description=main.__doc__)
    parser.add_argument("config")
    parser.add_argument("--part", required=True, choices=tuple(FREE_MATERIALS))
    parser.add_argument("--reference", default=None,
                        help="TOML with [modal] <part>_measured_hz (default: data/atlas_reference.toml)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    ref_path = Path(args.reference) if args.reference else \
        Path(args.config).resolve().parent.parent / "data" / "atlas_reference.toml"
    try:
        with open(ref_path, "rb") as fh:
            measured = tomllib.load(fh)["modal"][f"{args.part.lower()}_measured_hz"]
    except (FileNotFoundError, KeyError) as exc:
        raise ValueError(f"{ref_path}: no [modal] {args.part.lower()}_measured_hz ({exc})") from None
    cfg = load_config(args.config)
    reduced, body, e, rho = load_part(cfg, args.part)
    modulus = {m: float(v) for m, v in zip(body.materials, np.asarray(e))}
    density = {m: float(v) for m, v in zip(body.materials, np.asarray(rho))}
    candidates = in_plane_modes(body, e, rho, 12) if args.part == "stator" else None
    cal = calibrate(body, modulus, density, measured, free=FREE_MATERIALS[args.part],
                    candidates=candidates, max_steps=100)
    if args.json:
        print(json.dumps({"part": args.part, "modulus_pa": {m: cal.modulus[m] for m in
                                                             FREE_MATERIALS[args.part]},
                          "pairing": cal.pairing, "measured_hz": cal.measured_hz.tolist(),
                          "model_hz": cal.model_hz_after.tolist(),
                          "error_percent": cal.error_percent.tolist(),
                          "converged": cal.converged}))
    else:
        print(cal.table(f"{args.part}: measured vs calibrated model (model modes from 1)"))
        for m in FREE_MATERIALS[args.part]:
            print(f"{m.lower().replace(' ', '_')}_modulus_pa = {cal.modulus[m]:.6e}")
    return 0 if cal.converged else 1


if __name__ == "__main__":
    from motorjax.cli import run

    sys.exit(run(main))
