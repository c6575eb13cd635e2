"""Modal identification of measured FRFs with sdypy-EMA, the field's open standard.

Poles come from the least-squares complex-frequency method (LSCF; Guillaume et al.,
"A poly-reference implementation of the least-squares complex frequency-domain
estimator", IMAC 2003) over model orders up to ``POLE_ORDER``; the stable ones
(frequency within 0.1 %, damping within 5 % from one order to the next) form the
stability diagram, and at each resonance peak of the FRF the stable pole closest to
the peak is taken (``sdypy.EMA.Model.select_closest_poles``).

An exponential window w(t) = exp(−t/τ) on the hammer records adds 1/τ to every
pole's decay rate: σ_measured = σ + 1/τ, so ζ = ζ_measured − 1/(ω_n τ) (Ewins, Modal
Testing, 2000, Sec. 3.10). The measurement set states τ (``exponential_window_s``).
"""

from __future__ import annotations

import contextlib
import io
import warnings
from dataclasses import dataclass

import numpy as np

POLE_ORDER = 60                 # highest LSCF model order (≥ 2 × the modes in the band)
BAND_HZ = (100.0, 3200.0)       # as the FRF residuals (motorjax.fit.features)
MIN_PROMINENCE_DB = 6.0         # as the half-power table (motorjax.fit.features)


@dataclass(frozen=True)
class Mode:
    """One identified mode: natural frequency [Hz] and viscous damping ratio."""

    frequency_hz: float
    damping_ratio: float


def identify_modes(freq_hz, frf, coherence=None, window_s: float | None = None,
                   band=BAND_HZ, near_hz=None) -> list[Mode]:
    """The modes of one measured inertance FRF in ``band``: LSCF poles, picked at the
    FRF's resonance peaks where the coherence is ≥ 0.9, window-corrected (module
    docstring). Empty if the FRF shows no resonance in the band. ``near_hz``: pick the
    stable poles nearest these frequencies instead (a model FRF's poles at the measured
    modes, whether or not its peak stands out as far)."""
    import sdypy.EMA as ema

    peaks = resonance_peaks(freq_hz, frf, band, coherence) if near_hz is None else \
        np.asarray(near_hz, dtype=float)
    if not len(peaks):
        return []
    f = np.asarray(freq_hz, dtype=float)
    keep = f > 0                                   # sdypy-EMA divides by ω
    with warnings.catch_warnings(), contextlib.redirect_stderr(io.StringIO()):
        warnings.simplefilter("ignore")
        model = ema.Model(frf=np.asarray(frf)[keep][None], freq=f[keep], lower=band[0],
                          upper=band[1], pol_order_high=POLE_ORDER, frf_form="accelerance")
        model.get_poles(show_progress=False)
        model.select_closest_poles(list(peaks))
    fn = np.atleast_1d(np.asarray(model.nat_freq, dtype=float))
    zeta = np.atleast_1d(np.asarray(model.nat_xi, dtype=float))
    inside = (band[0] <= fn) & (fn <= band[1])     # LSCF may return a pole at 0 Hz
    fn, zeta = fn[inside], zeta[inside]
    if window_s is not None:
        zeta = zeta - 1.0 / (2 * np.pi * fn * window_s)
    return [Mode(float(a), float(z)) for a, z in zip(fn, zeta) if z > 0]


def resonance_peaks(freq_hz, frf, band=BAND_HZ, coherence=None,
                    min_prominence_db: float = MIN_PROMINENCE_DB,
                    min_coherence: float = 0.9) -> np.ndarray:
    """Frequencies [Hz] of the FRF's resonance peaks in ``band``: peaks of 20 log10|H|
    standing ``min_prominence_db`` above their surroundings, where the coherence (if
    given) is at least ``min_coherence``. They only tell LSCF where to pick its poles,
    so a peak near the band edge counts even if its half-power points fall outside."""
    from scipy.signal import find_peaks

    f = np.asarray(freq_hz, dtype=float)
    db = 20 * np.log10(np.maximum(np.abs(np.asarray(frf)), 1e-300))
    keep = np.flatnonzero((f >= band[0]) & (f <= band[1]))
    peaks, _ = find_peaks(db[keep], prominence=min_prominence_db)
    if coherence is not None:
        peaks = peaks[np.asarray(coherence)[keep][peaks] >= min_coherence]
    return f[keep][peaks]


def record_modes(pairs, window_s: float | None, band=BAND_HZ) -> dict:
    """record id → identified modes in ``band``, for [(FRF record, coherence record)]."""
    return {rec.id: identify_modes(rec.x, rec.data, coh.data, window_s, band)
            for rec, coh in pairs}


def median_damping(modes: dict) -> float | None:
    """The median identified damping ratio over {record: [[f_Hz, ζ], ...]} (None if none)."""
    z = [zeta for ms in modes.values() for _, zeta in ms]
    return float(np.median(z)) if z else None


def distinct_damping(measured_modes: dict, rtol: float = 0.01) -> list[float]:
    """The damping ratios of the distinct modes among {record id: [[f_Hz, ζ], ...]}: a
    mode seen in several records of one structure (within ``rtol`` in frequency) counts
    once, with its mean ζ."""
    modes = sorted((f, z) for ms in measured_modes.values() for f, z in ms)
    groups: list[list] = []
    for f, z in modes:
        if groups and f <= groups[-1][0][0] * (1 + rtol):
            groups[-1].append((f, z))
        else:
            groups.append([(f, z)])
    return [float(np.mean([z for _, z in g])) for g in groups]


def mean_damping_error(stage_zeta: list[float], earlier_zeta: list[float]) -> float | None:
    """The std of one fitted ζ standing for the mean damping of modes whose damping
    differs: s_ζ/√N, the standard error of the mean of the N distinct modes a stage sees,
    with the mode-to-mode scatter s_ζ pooled over these and the earlier stages' modes
    (an assembly stage may see one mode alone); None with fewer than 3 modes in all.
    The model holds one ζ for every mode, a real housing's (and the rig truth's) differ
    from mode to mode, and the noise alone does not show it."""
    pooled = list(stage_zeta) + list(earlier_zeta)
    if not stage_zeta or len(pooled) < 3:
        return None
    return float(np.std(pooled, ddof=1) / np.sqrt(len(stage_zeta)))


PAIRING_RTOL = 0.10             # a model pole further from the measured mode is unpaired


def paired_modes(freq_hz, measured, coherence, models, window_s: float | None,
                 band=BAND_HZ):
    """(measured modes, [model modes paired with them, per model FRF]): LSCF on the
    measured FRF (where γ² ≥ 0.9), then on each model FRF the stable pole nearest each
    measured mode, the same estimator on both sides; a model pole more than
    ``PAIRING_RTOL`` away is unpaired (None)."""
    m = identify_modes(freq_hz, measured, coherence, window_s, band)
    near = [x.frequency_hz for x in m]
    paired = []
    for h in models:
        modes = identify_modes(freq_hz, h, None, window_s, band, near_hz=near) if near else []
        paired.append([_nearest(f, modes) for f in near])
    return m, paired


def _nearest(f: float, modes):
    best = min(modes, key=lambda x: abs(x.frequency_hz - f), default=None)
    return best if best is not None and abs(best.frequency_hz / f - 1) <= PAIRING_RTOL else None
