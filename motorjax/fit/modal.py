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
    if window_s is not None:
        zeta = zeta - 1.0 / (2 * np.pi * fn * window_s)
    return [Mode(float(a), float(z)) for a, z in zip(fn, zeta) if band[0] <= a <= band[1]
            and z > 0]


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


def record_modes(pairs, window_s: float | None) -> dict:
    """record id → identified modes, for [(FRF record, coherence record)]."""
    return {rec.id: identify_modes(rec.x, rec.data, coh.data, window_s) for rec, coh in pairs}


def median_damping(modes: dict) -> float | None:
    """The median identified damping ratio over all records' modes (None if none)."""
    z = [m.damping_ratio for ms in modes.values() for m in ms]
    return float(np.median(z)) if z else None
