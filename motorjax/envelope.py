"""Envelope analysis of a running record: the band by spectral kurtosis, the squared
envelope spectrum in it.

A localized bearing fault strikes once per pass (BPFO, BPFI, twice the ball spin); each
strike rings the structure's resonances, so its lines stand in the spectrum of the
envelope of a resonance band rather than in the raw spectrum, where the shaft orders and
the rig's own lines mask them (Randall & Antoni, "Rolling element bearing
diagnostics — a tutorial", MSSP 25, 2011, Sec. 3).

**The band: the kurtogram.** For a window length N_w the short-time Fourier transform
X(t, f) (Hann, 75 % overlap) gives the spectral kurtosis (Antoni, "The spectral
kurtosis: a useful tool for characterising non-stationary signals", MSSP 20, 2006,
Eq. 9; Antoni & Randall, MSSP 20, 2006, Eq. 3)

    SK(f) = ⟨|X(t, f)|⁴⟩_t / ⟨|X(t, f)|²⟩_t² − 2,

0 for stationary Gaussian noise, large where transients ring. The kurtogram is SK over
the dyadic window lengths N_w = 2^k (the STFT kurtogram of Antoni & Randall 2006, Sec.
3.2: each N_w is one frequency resolution Δf = f_s / N_w; the fast kurtogram of Antoni
2007 samples the same (f, Δf) plane with a filter bank). The rule: the band is the
(f, N_w) of the largest SK, [f − Δf, f + Δf], above ``min_hz`` so that the shaft's
orders stay out.

**The squared envelope spectrum** of the band: x band-passed by its FFT (an ideal
filter: the band's bins kept, the record's length a power of two or not), the analytic
signal's squared magnitude |x_a|², its mean removed, and its one-sided amplitude
spectrum (Randall & Antoni 2011, Sec. 3.2: the squared envelope, whose spectrum has no
spurious components from the square root).

**The envelope power spectrum** compared by the running fit
(:func:`envelope_power_spectrum`): the same squared envelope of a Hann-windowed record
(:func:`motorjax.signal.hann`), so that the model's single record and the segments of a
long measured one have the same leakage. For e(t) = w(t)² P (1 + m cos Ωt) the line at
Ω has amplitude P m/2 · Σw²/n, so the line's power is (2 |E(Ω)| / Σw²)² = (P m)²
[(m/s²)⁴]; a measured record's is averaged over its segments
(:func:`mean_envelope_power`). Written in ``jax.numpy``: the model's envelope is
differentiated through it.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax.numpy as jnp
import numpy as np

from motorjax.signal import hann


@dataclass(frozen=True)
class Band:
    """The band the kurtogram chose: centre and half width [Hz], the window length, SK."""

    centre_hz: float
    half_width_hz: float
    window: int
    kurtosis: float

    @property
    def edges_hz(self) -> tuple[float, float]:
        return self.centre_hz - self.half_width_hz, self.centre_hz + self.half_width_hz


def spectral_kurtosis(x, sample_hz: float, window: int) -> tuple[np.ndarray, np.ndarray]:
    """(frequencies [Hz], SK) of ``x`` for STFT windows of ``window`` samples (module
    docstring), Hann, hop window/4, the record's mean removed."""
    x = np.asarray(x, dtype=float) - np.mean(x)
    if x.size < 2 * window:
        raise ValueError(f"a record of {x.size} samples is too short for {window}-sample "
                         "windows: at least two are needed")
    hop = window // 4
    starts = np.arange(0, x.size - window + 1, hop)
    frames = x[starts[:, None] + np.arange(window)] * np.hanning(window)
    power = np.abs(np.fft.rfft(frames, axis=1)) ** 2
    mean2 = power.mean(axis=0)
    sk = np.where(mean2 > 0, (power ** 2).mean(axis=0) / np.where(mean2 > 0, mean2, 1) ** 2
                  - 2.0, 0.0)
    return np.fft.rfftfreq(window, 1.0 / sample_hz), sk


def kurtogram(x, sample_hz: float, levels=range(4, 11)) -> dict[int, tuple]:
    """{window: (frequencies [Hz], SK)} for windows of 2^k samples, k in ``levels``."""
    return {2 ** k: spectral_kurtosis(x, sample_hz, 2 ** k) for k in levels}


def best_band(x, sample_hz: float, *, min_hz: float, max_hz: float | None = None,
              levels=range(4, 11)) -> Band:
    """The kurtogram's band (module docstring): the (f, N_w) of the largest SK with the
    whole band [f − Δf, f + Δf], Δf = f_s/N_w, above ``min_hz`` and below ``max_hz``
    (default: Nyquist; the running fit's, the model's band)."""
    top = sample_hz / 2 if max_hz is None else min(max_hz, sample_hz / 2)
    best = None
    for window, (f, sk) in kurtogram(x, sample_hz, levels).items():
        df = sample_hz / window
        ok = (f - df >= min_hz) & (f + df <= top)
        if not ok.any():
            continue
        i = int(np.argmax(np.where(ok, sk, -np.inf)))
        if best is None or sk[i] > best.kurtosis:
            best = Band(float(f[i]), float(df), window, float(sk[i]))
    if best is None:
        raise ValueError(f"no kurtogram band lies within {min_hz}-{top} Hz at {sample_hz} Hz "
                         "sampling")
    return best


def squared_envelope_spectrum(x, sample_hz: float, band: tuple[float, float]):
    """(frequencies [Hz], amplitude) of the squared envelope of ``x`` in ``band`` [Hz]
    (module docstring): one-sided amplitudes of |x_a|² − mean, in the square of x's unit."""
    x = np.asarray(x, dtype=float)
    n = x.size
    spec = np.fft.fft(x)
    f = np.fft.fftfreq(n, 1.0 / sample_hz)
    keep = (f >= band[0]) & (f <= band[1])          # positive frequencies only: analytic
    analytic = np.fft.ifft(np.where(keep, 2.0 * spec, 0.0))
    env = np.abs(analytic) ** 2
    env -= env.mean()
    amp = np.abs(np.fft.rfft(env)) / n
    amp[1:] *= 2.0
    return np.fft.rfftfreq(n, 1.0 / sample_hz), amp


def envelope_power_spectrum(x, sample_hz: float, band: tuple[float, float]):
    """(frequencies [Hz], line power [(m/s²)⁴ for x in m/s²]) of the squared envelope of
    the Hann-windowed ``x`` (last axis: time) in ``band`` [Hz] (module docstring):
    (2 |FFT(e − ē)| / Σw²)² with e = |analytic(w x, band)|²."""
    n = x.shape[-1]
    w = hann(n)
    f = np.fft.fftfreq(n, 1.0 / sample_hz)
    keep = jnp.asarray((f >= band[0]) & (f <= band[1]))
    analytic = jnp.fft.ifft(jnp.where(keep, 2.0 * jnp.fft.fft(x * w, axis=-1), 0.0), axis=-1)
    env = jnp.abs(analytic) ** 2
    env = env - jnp.mean(env, axis=-1, keepdims=True)
    power = (2.0 * jnp.abs(jnp.fft.rfft(env, axis=-1)) / jnp.sum(w ** 2)) ** 2
    return np.fft.rfftfreq(n, 1.0 / sample_hz), power


def mean_envelope_power(x, sample_hz: float, band: tuple[float, float], n: int):
    """:func:`envelope_power_spectrum` averaged over the consecutive ``n``-sample segments
    of a long record (the remainder dropped): its estimate on a segment's grid."""
    x = np.asarray(x, dtype=float)
    k = x.size // n
    if k < 1:
        raise ValueError(f"a record of {x.size} samples is shorter than one {n}-sample segment")
    f, p = envelope_power_spectrum(jnp.asarray(x[:k * n].reshape(k, n)), sample_hz, band)
    return f, np.asarray(p).mean(axis=0)
