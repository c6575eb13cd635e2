"""Modal damping per mode from the test: the model's modes paired with the measured ones.

Model updating as FE correlation tools do it (FEMtools, Simcenter 3D) does not fit one
damping ratio to every mode. Each analytical mode that pairs with a test mode takes the
test mode's damping, identified by EMA, and the update fits stiffness and mass against
the frequencies and FRF shapes. The measured modes come from :mod:`motorjax.fit.modal`
(LSCF, window-corrected ζ − 1/(ω τ)). A model mode left unpaired keeps the fitted ζ
(and the structural effects' added damping: :mod:`motorjax.effects.lamination_damping`).

The pairing rule, evaluated at every residual evaluation (so a mode that moves past
another re-pairs, as correlation tools re-pair each iteration):

* **by shape (MAC)** where the records of a structure that share one reference DOF (a
  roving accelerometer) or one response DOF (a roving hammer) span at least
  :data:`MAC_MIN_DOFS` DOFs: a measured mode's LSFD residues over those records are its
  shape ψ_k, and the model's φ_a,i φ_b,i over the same DOF pairs are φ_i. It is paired
  with the mode of highest MAC(ψ_k, φ_i) = |ψ_kᴴ φ_i|² / (ψ_kᴴ ψ_k · φ_iᵀ φ_i) (Allemang &
  Brown, IMAC 1982), if that is at least :data:`MAC_MIN` and within :data:`PAIR_RTOL` in
  frequency;
* **otherwise by frequency:** the model mode nearest in frequency among those *visible*
  in a record that identified the measured mode, within :data:`PAIR_RTOL`. A mode is
  visible where its peak contribution to the record's inertance, |φ_a,i φ_b,i| / (2 ζ_i),
  is at least :data:`VISIBLE_SHARE` of the strongest elastic mode's in the band. One
  or two response points cannot tell shapes apart, so this is the rule on the shipped
  rig set.

Each model mode pairs with one measured mode at most; the nearer in frequency wins.
A pair holds only where its model mode is *separated*: no other model mode visible in
the same records has a half-power band overlapping its own (:func:`_separated`). Two
overlapping modes give LSCF one merged or one spurious pole, whose ζ is neither mode's;
those modes keep the fitted ζ.
"""

from __future__ import annotations

import contextlib
import io
import warnings
from dataclasses import dataclass

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from motorjax.fit.modal import BAND_HZ, POLE_ORDER, identify_modes
from motorjax.flexbody.modal import DIRECTIONS

PAIR_RTOL = 0.03          # a pair's largest frequency offset: the grid search starts each
                          # FRF stage within 2.2 % of any truth (motorjax.fit.search)
VISIBLE_SHARE = 0.01      # −40 dB: weaker modes do not shape the record
MAC_MIN_DOFS = 3          # fewer DOFs cannot tell mode shapes apart
MAC_MIN = 0.8             # the usual correlation threshold for paired modes


@dataclass(frozen=True)
class MeasuredMode:
    """One identified mode of a structure: f [Hz], window-corrected ζ, the (node_a,
    dir_a, node_b, dir_b) of the records it was identified in, and (for MAC) its
    residues over the structure's shape DOFs (real and imaginary parts)."""

    frequency_hz: float
    damping_ratio: float
    dofs: tuple[tuple[str, str, str, str], ...]
    shape: tuple[complex, ...] | None = None


@dataclass(frozen=True)
class ModeDamping:
    """The measured modes of one structure and the DOF pairs of their shapes (None:
    pairing by frequency)."""

    modes: tuple[MeasuredMode, ...]
    shape_dofs: tuple[tuple[str, ...], ...] | None = None
    rtol: float | None = PAIR_RTOL        # None: by shape alone, at any frequency
    mac_min: float = MAC_MIN
    band_hz: tuple[float, float] = BAND_HZ   # the FRF band the modes were identified in

    @property
    def rule(self) -> str:
        return "frequency" if self.shape_dofs is None else "MAC"

    def to_json(self) -> dict:
        return {"rule": self.rule, "rtol": self.rtol, "mac_min": self.mac_min,
                "band_hz": list(self.band_hz), "shape_dofs": None if self.shape_dofs is None else
                [list(d) for d in self.shape_dofs],
                "modes": [{"frequency_hz": m.frequency_hz, "damping_ratio": m.damping_ratio,
                           "dofs": [list(d) for d in m.dofs],
                           "shape": None if m.shape is None else
                           [[float(np.real(c)), float(np.imag(c))] for c in m.shape]}
                          for m in self.modes]}

    @classmethod
    def from_json(cls, d: dict) -> "ModeDamping":
        modes = tuple(MeasuredMode(m["frequency_hz"], m["damping_ratio"],
                                   tuple(tuple(x) for x in m["dofs"]),
                                   None if m["shape"] is None else
                                   tuple(complex(a, b) for a, b in m["shape"]))
                      for m in d["modes"])
        dofs = None if d["shape_dofs"] is None else tuple(tuple(x) for x in d["shape_dofs"])
        return cls(modes, dofs, d["rtol"], d["mac_min"], tuple(d.get("band_hz", BAND_HZ)))


def _dof_products(body, dofs) -> jax.Array:
    """(len(dofs), n_modes): φ_a,i φ_b,i at each DOF pair (node_a, dir_a, node_b, dir_b)
    (a record's modal constant), or φ_a,i at a single DOF (node_a, dir_a)."""
    rows = []
    for dof in dofs:
        row = body.shapes[body.node_index(dof[0]), DIRECTIONS[dof[1]]]
        if len(dof) == 4:
            row = row * body.shapes[body.node_index(dof[2]), DIRECTIONS[dof[3]]]
        rows.append(row)
    return jnp.stack(rows)


def pairing(body, damping: ModeDamping):
    """(index (K,), paired (K,), MAC (K,) or None): for each measured mode k the body's
    mode it pairs with (module docstring), whether it is paired, and the MAC of the pair.
    Traced values pass through stop_gradient: the pairing is a choice, not a parameter."""
    f = jax.lax.stop_gradient(body.omega) / (2 * jnp.pi)
    elastic = jnp.arange(body.n_modes) >= body.n_rigid
    if damping.rtol is not None:                   # pairs with test modes: in their band
        elastic = elastic & (f >= damping.band_hz[0] * (1 - damping.rtol)) & \
            (f <= damping.band_hz[1] * (1 + damping.rtol))
    f_meas = jnp.asarray([m.frequency_hz for m in damping.modes])
    offset = jnp.abs(jnp.log(f[None, :] / f_meas[:, None]))              # (K, n)
    near = offset <= (jnp.inf if damping.rtol is None else jnp.log1p(damping.rtol))
    mac = None
    # which modes each measured mode's records see: the frequency rule's candidates and
    # the neighbours a test mode's pole must stand clear of (the housing's carried-over
    # modes have no records)
    visible = _visible(body, damping, elastic) \
        if damping.shape_dofs is None or damping.rtol is not None else None
    if damping.shape_dofs is not None:
        phi = jax.lax.stop_gradient(_dof_products(body, damping.shape_dofs))   # (D, n)
        psi = jnp.asarray(np.array([m.shape for m in damping.modes]))          # (K, D)
        num = jnp.abs(jnp.conj(psi) @ phi) ** 2
        den = jnp.sum(jnp.abs(psi) ** 2, axis=1)[:, None] * jnp.sum(phi**2, axis=0)[None, :]
        mac_all = num / jnp.maximum(den, 1e-300)
        score = jnp.where(elastic[None, :] & near & (mac_all >= damping.mac_min), -mac_all,
                          jnp.inf)
    else:
        score = jnp.where(elastic[None, :] & near & visible, offset, jnp.inf)
    index = jnp.argmin(score, axis=1)
    best = jnp.take_along_axis(score, index[:, None], axis=1)[:, 0]
    paired = jnp.isfinite(best)
    if damping.rtol is not None:                   # a test mode's pole: only where isolated
        paired = paired & _separated(body, index, visible)
    # one measured mode per model mode: the nearer (or higher-MAC) keeps it
    same = (index[:, None] == index[None, :]) & paired[None, :]
    k = jnp.arange(index.shape[0])
    beaten = same & ((best[None, :] < best[:, None]) |
                     ((best[None, :] == best[:, None]) & (k[None, :] < k[:, None])))
    paired = paired & ~jnp.any(beaten, axis=1)
    if damping.shape_dofs is not None:
        mac = jnp.take_along_axis(mac_all, index[:, None], axis=1)[:, 0]
    return index, paired, mac


def _separated(body, index, visible) -> jax.Array:
    """(K,) whether each measured mode's model mode i is separated from every other
    elastic model mode j visible in the mode's records (``visible`` (K, n), from
    :func:`_visible`): their half-power bands do not
    overlap, |f_i − f_j| ≥ ζ_i f_i + ζ_j f_j (a modal overlap factor below 1: Ewins,
    Modal Testing, 2000, Sec. 4.3; ζ the model's own, before any measured ζ is set).
    Where bands overlap, one LSCF pole stands for two modes, or a spurious pole falls
    between them (ζ off by up to a factor 10 on the rig's drawn truths), so its ζ is
    not a mode's: both modes keep the fitted ζ."""
    f = jax.lax.stop_gradient(body.omega) / (2 * jnp.pi)
    half = jax.lax.stop_gradient(body.zeta) * f                          # half bandwidth [Hz]
    others = visible & (jnp.arange(body.n_modes)[None, :] != index[:, None])   # (K, n)
    overlap = others & (jnp.abs(f[None, :] - f[index][:, None]) < half[None, :] +
                        half[index][:, None])
    return ~jnp.any(overlap, axis=1)


def _visible(body, damping: ModeDamping, elastic) -> jax.Array:
    """(K, n) whether model mode i is visible in a record that identified measured mode
    k: its peak contribution |φ_a,i φ_b,i| / ζ_i at least VISIBLE_SHARE of the strongest
    elastic mode's there (module docstring)."""
    zeta = jax.lax.stop_gradient(body.zeta)
    rows = []
    for m in damping.modes:
        peak = jnp.abs(jax.lax.stop_gradient(_dof_products(body, m.dofs))) / zeta[None, :]
        peak = jnp.where(elastic[None, :], peak, 0.0)
        rows.append(jnp.any(peak >= VISIBLE_SHARE * jnp.max(peak, axis=1, keepdims=True),
                            axis=0))
    return jnp.stack(rows)


def with_measured_damping(body, damping: ModeDamping | None):
    """The body with each paired mode's ζ set to its measured mode's (module docstring);
    the body itself for None or no measured modes."""
    if damping is None or not damping.modes:
        return body
    index, paired, _ = pairing(body, damping)
    zeta_meas = jnp.asarray([m.damping_ratio for m in damping.modes])
    target = jnp.where(paired, index, body.n_modes)          # unpaired: out of range, dropped
    zeta = body.zeta.at[target].set(zeta_meas, mode="drop")
    return eqx.tree_at(lambda b: b.zeta, body, zeta)


def pairing_table(body, damping: ModeDamping) -> list[dict]:
    """The pairs at concrete values, for fit.json and report.md: per measured mode its
    f and ζ, the paired model mode's name and f (None if unpaired), Δf and the MAC; none
    for a structure without measured modes (the housing, when no assembly mode carries
    over to it)."""
    if not damping.modes:
        return []
    index, paired, mac = pairing(body, damping)
    f = np.asarray(body.omega) / (2 * np.pi)
    rows = []
    for k, m in enumerate(damping.modes):
        i = int(index[k])
        ok = bool(paired[k])
        rows.append({"measured_hz": m.frequency_hz, "damping_ratio": m.damping_ratio,
                     "model_mode": body.mode_names[i] if ok else None,
                     "model_hz": float(f[i]) if ok else None,
                     "offset_percent": float(100 * (f[i] / m.frequency_hz - 1)) if ok else None,
                     "mac": None if mac is None or not ok else float(mac[k]),
                     "rule": damping.rule})
    return rows


MERGE_RTOL = 0.01         # one structure's mode seen in several records (as modal.distinct_damping)
MIN_COHERENCE = 0.9       # as the peaks the identification picks at (motorjax.fit.modal)


def record_dofs(rec) -> tuple[str, str, str, str]:
    """(node_a, dir_a, node_b, dir_b) of an FRF record: response, then reference."""
    return (rec.response[0], rec.response[1], rec.reference[0], rec.reference[1])


def _record_modes(rec, coh, window_s, near_hz, band=BAND_HZ):
    """A record's modes in ``band``: LSCF at its resonance peaks, and (``near_hz``) the
    stable poles nearest those frequencies, kept where within PAIR_RTOL of one and at
    γ² ≥ 0.9."""
    modes = identify_modes(rec.x, rec.data, coh.data, window_s, band)
    if near_hz:
        f = np.asarray(rec.x)
        for m in identify_modes(rec.x, rec.data, coh.data, window_s, band, near_hz=near_hz):
            target = min(near_hz, key=lambda x: abs(x - m.frequency_hz))
            line = int(np.argmin(np.abs(f - m.frequency_hz)))
            if abs(m.frequency_hz / target - 1) <= PAIR_RTOL and \
                    coh.data[line] >= MIN_COHERENCE and \
                    all(abs(m.frequency_hz / x.frequency_hz - 1) > MERGE_RTOL for x in modes):
                modes.append(m)
    return modes


def _shape_group(pairs):
    """The largest set of records sharing one reference (or one response) DOF, if it
    spans MAC_MIN_DOFS distinct DOF pairs; else None."""
    groups: dict = {}
    for rec, coh in pairs:
        groups.setdefault(("ref",) + tuple(rec.reference), []).append((rec, coh))
        groups.setdefault(("resp",) + tuple(rec.response), []).append((rec, coh))
    best = max(groups.values(), key=len, default=[])
    return best if len({record_dofs(r) for r, _ in best}) >= MAC_MIN_DOFS else None


def _residues(group, freqs_hz, band=BAND_HZ):
    """LSFD modal constants (len(group), len(freqs_hz)) of the group's FRFs at the stable
    LSCF poles nearest ``freqs_hz`` (one pole set for all records; sdypy-EMA)."""
    import sdypy.EMA as ema

    f = np.asarray(group[0][0].x, dtype=float)
    keep = f > 0
    frf = np.stack([np.asarray(r.data)[keep] for r, _ in group])
    with warnings.catch_warnings(), contextlib.redirect_stderr(io.StringIO()):
        warnings.simplefilter("ignore")
        model = ema.Model(frf=frf, freq=f[keep], lower=band[0], upper=band[1],
                          pol_order_high=POLE_ORDER, frf_form="accelerance")
        model.get_poles(show_progress=False)
        model.select_closest_poles(list(freqs_hz))
        _, a = model.get_constants(method="lsfd")
    return np.asarray(a)


def measured_damping(pairs, window_s: float | None, near_hz: dict | None = None,
                     band=BAND_HZ) -> dict:
    """part → :class:`ModeDamping` from the parts' fit records [(FRF, coherence)]: each
    record's modes in ``band`` (:func:`_record_modes`; ``near_hz``: {record id: model
    frequencies [Hz] to look for stable poles at}), merged across one part's records
    within 1 % (mean f and ζ), with residue shapes where the records allow MAC (module
    docstring)."""
    out = {}
    for part in dict.fromkeys(rec.part for rec, _ in pairs):
        mine = [(r, c) for r, c in pairs if r.part == part]
        found = sorted((m.frequency_hz, m.damping_ratio, record_dofs(r)) for r, c in mine
                       for m in _record_modes(r, c, window_s, (near_hz or {}).get(r.id), band))
        groups: list[list] = []
        for item in found:
            if groups and item[0] <= groups[-1][0][0] * (1 + MERGE_RTOL):
                groups[-1].append(item)
            else:
                groups.append([item])
        modes = [MeasuredMode(float(np.mean([g[0] for g in grp])),
                              float(np.mean([g[1] for g in grp])),
                              tuple(dict.fromkeys(g[2] for g in grp))) for grp in groups]
        group = _shape_group(mine) if modes else None
        shape_dofs = None
        if group is not None:
            a = _residues(group, [m.frequency_hz for m in modes], band)
            shape_dofs = tuple(record_dofs(r) for r, _ in group)
            modes = [MeasuredMode(m.frequency_hz, m.damping_ratio, m.dofs,
                                  tuple(complex(x) for x in a[:, k]))
                     for k, m in enumerate(modes)]
        out[part] = ModeDamping(tuple(modes), shape_dofs, band_hz=tuple(band))
    return out


def visible_indices(body, dofs, band=BAND_HZ) -> list[int]:
    """Indices of the body's elastic modes in ``band`` that are visible in a record at
    ``dofs`` (module docstring)."""
    f = np.asarray(body.omega) / (2 * np.pi)
    peak = np.abs(np.asarray(_dof_products(body, [dofs])[0])) / np.asarray(body.zeta)
    elastic = (np.arange(body.n_modes) >= body.n_rigid) & (f >= band[0]) & (f <= band[1])
    peak = np.where(elastic, peak, 0.0)
    return [int(i) for i in np.flatnonzero(peak >= VISIBLE_SHARE * peak.max())] \
        if peak.max() > 0 else []


def visible_model_modes(body, dofs, band=BAND_HZ) -> list[float]:
    """Frequencies [Hz] of the modes :func:`visible_indices` names: where a later stage
    looks for poles."""
    f = np.asarray(body.omega) / (2 * np.pi)
    return [float(f[i]) for i in visible_indices(body, dofs, band)]


def unpaired_visible(body, damping: ModeDamping | None, records_dofs) -> list[int]:
    """Indices of the modes visible in any of the records (``records_dofs``) that no
    measured mode pairs with: the modes whose damping is the fitted ζ."""
    band = BAND_HZ if damping is None else damping.band_hz
    visible = sorted({i for dofs in records_dofs for i in visible_indices(body, dofs, band)})
    if damping is None or not damping.modes:
        return visible
    index, paired, _ = pairing(body, damping)
    taken = {int(i) for i, ok in zip(np.asarray(index), np.asarray(paired)) if ok}
    return [i for i in visible if i not in taken]


HOUSING_MAC_MIN = 0.9     # the assembly's modes and the motor housing's, at their 16 shared
                          # nodes: the counterpart reads MAC 0.95-1.00, the runner-up < 0.8


def housing_damping(assembly, housing, damping: ModeDamping) -> ModeDamping:
    """The assembly's measured modes carried to the motor's housing: each measured mode
    paired in the hammer-tested ``assembly`` body (:func:`pairing`) becomes a mode of
    shape φ_i at the nodes both bodies share, which :func:`with_measured_damping` pairs
    with the housing's mode of highest MAC ≥ HOUSING_MAC_MIN at any frequency (the
    bearing seats stiffen the axial modes by up to 30 %; the mode is the same structure's
    mode, so its damping is the one measured)."""
    index, paired, _ = pairing(assembly, damping)
    shared = tuple((n, d) for n in assembly.node_names if n in housing.node_names
                   for d in DIRECTIONS)
    phi = np.asarray(_dof_products(assembly, shared))
    f = np.asarray(assembly.omega) / (2 * np.pi)
    modes = tuple(MeasuredMode(float(f[int(i)]), m.damping_ratio, (),
                               tuple(complex(x) for x in phi[:, int(i)]))
                  for m, i, ok in zip(damping.modes, np.asarray(index), np.asarray(paired)) if ok)
    return ModeDamping(modes, shared, None, HOUSING_MAC_MIN, damping.band_hz)
