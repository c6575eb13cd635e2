"""Calibrate material moduli to measured natural frequencies by gradients.

Residuals (one per paired measured mode k):

    r_k(θ) = (f_model,j(k)(θ) − f_meas,k) / f_meas,k,

over the free moduli θ_p = log E_p (positive by construction), solved by
:func:`motorjax.least_squares.levenberg_marquardt` with the Jacobian from JAX (through
:func:`eigh_broadened`).

Mode pairing is explicit: ``pairing[k]`` is the elastic model mode (0 = first elastic)
paired with measured mode k. :func:`pair_first_modes` pairs the measured modes with the
first model modes a test could see, in order (:func:`distinct_modes`: one of each
degenerate pair, which a hammer test sees as one peak; for the stator, in-plane modes
for the measured ones); the calibration re-pairs at the fitted moduli until the
pairing is stable, and the result reports the pairing it used.

The stator's out-of-plane mode was not measurable (lamination friction damps it,
Section 3.1); its target is the thesis' validated FE value, 1657 Hz (Table 4.4), paired
with out-of-plane model modes only. It is what identifies the stack's transverse shear
modulus (:data:`motorjax.flexbody.fe.LAMINATED`), to which the in-plane modes are blind.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import jax.numpy as jnp
import numpy as np
from motorjax.errors import InputError
from motorjax.flexbody.fe import LAMINATED
from motorjax.flexbody.nodes import is_armature
from motorjax.flexbody.parametric import ParametricFlexbody
from motorjax.least_squares import levenberg_marquardt


def distinct_modes(model_hz, indices=None, rtol: float = 5e-3) -> list[int]:
    """The modes of ``indices`` (default all) in ascending frequency without the upper
    member of each degenerate pair (frequencies within ``rtol``): the n = 1, 3, 5 …
    pairs of the four-fold symmetric parts are exact doublets in the FE model (the
    reduced basis splits them by up to 0.1 %), and at 1 % damping (a 2 % half-power
    bandwidth) a hammer test shows a pair closer than 0.5 % as one peak."""
    f = np.asarray(model_hz, dtype=float)
    idx = sorted(range(f.size) if indices is None else indices, key=lambda i: f[i])
    keep = idx[:1]
    for i in idx[1:]:
        if f[i] > f[keep[-1]] * (1.0 + rtol):
            keep.append(i)
    return keep


def pair_first_modes(model_hz, measured_hz, candidates=None) -> list[int]:
    """Pair each measured mode with a model mode: the k-th lowest measured mode of a
    candidate set with the k-th of that set's :func:`distinct_modes`.

    This is what the thesis' tables are: "the first five elastic modes" of the KT cover,
    "the first four" of the KTA cover (Section 3.1), the stator's first in-plane modes.
    Without measured mode shapes (no MAC) a frequency list tells nothing else, so no
    model mode may be skipped to improve the match. candidates: the model modes a test
    sees (e.g. the stator's in-plane ones), one list for all measured modes or one list
    per measured mode; default all.
    """
    model_hz = np.asarray(model_hz, dtype=float)
    measured = np.asarray(measured_hz, dtype=float)
    every = list(range(model_hz.size))
    if candidates is None or len(candidates) == 0 or np.ndim(candidates[0]) == 0:
        per_mode = [every if candidates is None else list(candidates)] * measured.size
    elif len(candidates) != measured.size:
        raise InputError(f"{len(candidates)} candidate lists for {measured.size} measured modes")
    else:
        per_mode = [list(c) for c in candidates]
    groups: dict[tuple, list[int]] = {}
    for k, c in enumerate(per_mode):
        groups.setdefault(tuple(sorted(int(j) for j in c)), []).append(k)
    out = [0] * measured.size
    for cand, targets in groups.items():
        modes = distinct_modes(model_hz, cand)
        if len(modes) < len(targets):
            raise InputError(f"{len(targets)} measured modes but only {len(modes)} distinct "
                             f"candidate model modes {list(cand)}")
        for k, j in zip(sorted(targets, key=lambda t: measured[t]), modes):
            out[k] = int(j)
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
    sources: tuple = ()         # per target: where its frequency comes from

    @property
    def error_percent(self) -> np.ndarray:
        return 100.0 * (self.model_hz_after / self.measured_hz - 1.0)

    def table(self, title: str = "") -> str:
        """Markdown table in the style of the thesis' Tables 4.2–4.5."""
        lines = [f"**{title}**", ""] if title else []
        lines += ["| mode | target (Hz) | source | model mode | before (Hz) | after (Hz) | "
                  "error (%) |", "|---|---|---|---|---|---|---|"]
        sources = self.sources or ("measured",) * len(self.pairing)
        for k, (m, src, j, b, a, e) in enumerate(zip(self.measured_hz, sources, self.pairing,
                                                      self.model_hz_before, self.model_hz_after,
                                                      self.error_percent)):
            lines.append(f"| {k + 1} | {m:.0f} | {src} | {j + 1} | {b:.0f} | {a:.0f} | {e:+.2f} |")
        return "\n".join(lines)


# The relative cost decrease that ends the calibration. The reduced model's
# eigenfrequencies are reproducible only to about 1e-12 relative (measured on the coarse
# stator: a 1e-11 change of E moves them non-monotonically by ~1e-12); a step that
# lowers the cost by less than 1e-10 of itself moves the frequencies by far less than
# any test's resolution.
COST_TOL = 1e-10


def calibrate(body: ParametricFlexbody, modulus: dict, density: dict, measured_hz, *,
              free: tuple[str, ...], pairing=None, candidates=None, max_steps: int = 50,
              tol: float = COST_TOL,
              sources=()) -> Calibration:
    """Fit the moduli of the ``free`` materials to ``measured_hz`` (see module docstring);
    candidates as in :func:`pair_first_modes`; sources: a label per target."""
    for m in free:
        if m not in body.materials:
            raise InputError(f"free material {m!r} is not in the model; expected one of "
                             f"{list(body.materials)}")
    measured = np.asarray(measured_hz, dtype=float)
    n_model = int(measured.size + 6)
    for group in (pairing, candidates):
        if group is not None:
            n_model = max(n_model, int(np.max(np.concatenate([np.ravel(g) for g in group]))) + 1)
    e0 = jnp.array([modulus[m] for m in body.materials])
    rho = jnp.array([density[m] for m in body.materials])
    free_idx = jnp.array([body.materials.index(m) for m in free])

    def model_hz(log_e):
        e = e0.at[free_idx].set(jnp.exp(log_e))
        return body.natural_frequencies_hz(e, rho, n_model)

    x0 = jnp.log(e0[free_idx])
    before = np.asarray(model_hz(x0))
    meas = jnp.asarray(measured)

    def residual(pair):
        return lambda log_e: (model_hz(log_e)[pair] - meas) / meas

    fixed = pairing is not None
    pairing = list(pairing) if fixed else pair_first_modes(before, measured, candidates)
    x = np.asarray(x0)
    for _ in range(1 if fixed else 5):      # re-pair at the fitted moduli until stable
        st, _ = levenberg_marquardt(residual(jnp.asarray(pairing)), x,
                                    max_iterations=max_steps, tol=tol)
        x = np.asarray(st.u)
        after = np.asarray(model_hz(jnp.asarray(x)))
        new = pairing if fixed else pair_first_modes(after, measured, candidates)
        if new == pairing:
            break
        pairing = new
    fitted = dict(modulus)
    for m, v in zip(free, np.exp(x)):
        fitted[m] = float(v)
    return Calibration(fitted, list(pairing), measured, before[np.asarray(pairing)],
                       after[np.asarray(pairing)], st.converged, st.iteration, tuple(sources))



FREE_MATERIALS = {"KT": ("KT", "KT skirt"), "KTA": ("KTA", "KTA skirt"),
                  "stator": ("steel", "armature", "lamination shear")}
N_CANDIDATES = 14          # stator modes classified in/out of plane (all below 4 kHz)


def in_plane_modes(body: ParametricFlexbody, modulus, density, n_modes: int,
                   nodes=None, threshold: float = 0.5) -> list[int]:
    """Elastic modes whose motion at ``nodes`` (default: the armature centres) is mostly
    in the stator plane (axial share of the squared displacement < ``threshold``): the
    modes a radial/tangential hammer test sees."""
    _, phi = body.modes(jnp.asarray(modulus), jnp.asarray(density))
    names = nodes or [n for n in body.node_names if is_armature(n)]
    idx = np.asarray(body.node_dofs)[[body.node_names.index(n) for n in names]]
    shapes = np.asarray(phi)[idx][:, :, 6:6 + n_modes]         # (nodes, 3, modes)
    axial = (shapes[:, 2] ** 2).sum(0) / (shapes**2).sum((0, 1))
    return [int(i) for i in np.flatnonzero(axial < threshold)]


def calibrate_part(body: ParametricFlexbody, modulus, density, part: str, measured_hz,
                   out_of_plane_hz: float | None = None) -> Calibration:
    """Calibrate a part's :data:`FREE_MATERIALS` (E, ρ vectors in ``body.materials``
    order) to its measured frequencies by :func:`pair_first_modes`. The stator's
    measured modes pair with its in-plane modes and ``out_of_plane_hz`` (the thesis' FE
    value) with the first out-of-plane one, classified anew at the fitted moduli until
    the classes are stable; without it the stack's transverse shear modulus stays where
    it is (the in-plane modes cannot identify it)."""
    e_dict = {m: float(v) for m, v in zip(body.materials, np.asarray(modulus))}
    rho_dict = {m: float(v) for m, v in zip(body.materials, np.asarray(density))}
    targets, sources = list(measured_hz), ["measured"] * len(measured_hz)
    free = FREE_MATERIALS[part]
    if part == "stator" and out_of_plane_hz is None:
        free = tuple(m for m in free if m not in LAMINATED.values())
    elif part == "stator":
        targets.append(out_of_plane_hz)
        sources.append("thesis FE")

    def classes(e):
        if part != "stator":
            return None
        in_plane = in_plane_modes(body, jnp.asarray([e[m] for m in body.materials]),
                                  jnp.asarray(density), N_CANDIDATES)
        out = [i for i in range(N_CANDIDATES) if i not in in_plane]
        return [in_plane] * len(measured_hz) + [out] * (len(targets) - len(measured_hz))

    candidates, start = classes(e_dict), e_dict
    for _ in range(3):
        cal = calibrate(body, start, rho_dict, targets, free=free, candidates=candidates,
                        max_steps=100, sources=sources)
        new = classes(cal.modulus)
        if new == candidates:
            break
        candidates, start = new, cal.modulus
    before = np.asarray(body.natural_frequencies_hz(
        jnp.asarray(modulus), jnp.asarray(density), max(cal.pairing) + 1))[cal.pairing]
    return dataclasses.replace(cal, model_hz_before=before)
