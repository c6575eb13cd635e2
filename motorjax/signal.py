"""Spectra and shaft-order amplitudes of sampled signals (pure JAX, differentiable).

Amplitude scaling: **peak**. With the Hann window w_n and N samples,

    A_k = 2 |Σ_n w_n x_n e^(−2πi k n / N)| / Σ_n w_n,

so a sinusoid of amplitude A at a bin frequency reads A (a sinusoid between bins reads
up to 1.42 dB less: Hann scalloping). Order amplitudes avoid scalloping by evaluating
the windowed DFT exactly at the order frequency k·f_shaft:

    A(f) = 2 |Σ_n w_n x_n e^(−2πi f n / f_s)| / Σ_n w_n.

dB values are 20 log10(A / 1 m/s²), i.e. dB re 1 m/s² peak; amplitudes below 1e-12
m/s² are shown at the −240 dB display floor.
"""

from __future__ import annotations

import jax.numpy as jnp

from motorjax.errors import InputError

DB_FLOOR_AMPLITUDE = 1e-12


def hann(n: int):
    """Periodic Hann window of length n (the DFT-even form)."""
    return 0.5 - 0.5 * jnp.cos(2.0 * jnp.pi * jnp.arange(n) / n)


def amplitude_spectrum(x, sample_hz: float):
    """(freq_hz, peak amplitude) of a real signal with a Hann window; last axis is time."""
    n = x.shape[-1]
    w = hann(n)
    spec = jnp.fft.rfft(x * w, axis=-1)
    return jnp.fft.rfftfreq(n, 1.0 / sample_hz), 2.0 * jnp.abs(spec) / jnp.sum(w)


def amplitude_at(x, sample_hz: float, freq_hz):
    """Hann-windowed peak amplitude of x at arbitrary frequencies (no scalloping)."""
    n = x.shape[-1]
    w = hann(n)
    t = jnp.arange(n) / sample_hz
    f = jnp.asarray(freq_hz)[..., None]
    kernel = jnp.exp(-2j * jnp.pi * f * t)
    return 2.0 * jnp.abs(jnp.sum(kernel * (w * x)[..., None, :], axis=-1)) / jnp.sum(w)


def order_amplitudes(x, sample_hz: float, shaft_hz, orders):
    """Peak amplitudes of shaft orders (e.g. 1…19) of x [same unit as x]."""
    return amplitude_at(x, sample_hz, jnp.asarray(orders, dtype=jnp.float64) * shaft_hz)


def to_db(amplitude):
    """20 log10(A / 1 m/s²) with the −240 dB display floor."""
    return 20.0 * jnp.log10(jnp.maximum(amplitude, DB_FLOOR_AMPLITUDE))


def peak_frequency(freq_hz, amplitude_db, lo_hz: float, hi_hz: float):
    """(frequency, level) of the strongest spectral line (a local maximum, so not the
    leakage skirt of a neighbouring line) in [lo, hi], refined by a parabola through
    the peak bin and its neighbours (Hann: bias < 0.05 bin)."""
    import numpy as np

    f, a = np.asarray(freq_hz), np.asarray(amplitude_db)
    inner = np.arange(1, len(a) - 1)
    is_peak = (a[inner] > a[inner - 1]) & (a[inner] > a[inner + 1])
    idx = inner[is_peak & (f[inner] >= lo_hz) & (f[inner] <= hi_hz)]
    if idx.size == 0:
        raise InputError(f"no spectral line between {lo_hz} and {hi_hz} Hz")
    k = int(idx[np.argmax(a[idx])])
    if 0 < k < len(a) - 1:
        y0, y1, y2 = a[k - 1], a[k], a[k + 1]
        den = y0 - 2 * y1 + y2
        shift = 0.5 * (y0 - y2) / den if den != 0 else 0.0
    else:
        shift = 0.0
    return float(f[k] + shift * (f[1] - f[0])), float(a[k])


def sideband_pair(freq_hz, amplitude_db, centre_hz: float, *, search_hz: float = 30.0,
                  exclude_hz: float = 4.0):
    """The strongest line on each side of ``centre_hz`` (within ``search_hz``, outside
    ``exclude_hz``): returns (lower_hz, lower_db, upper_hz, upper_db)."""
    lo = peak_frequency(freq_hz, amplitude_db, centre_hz - search_hz, centre_hz - exclude_hz)
    hi = peak_frequency(freq_hz, amplitude_db, centre_hz + exclude_hz, centre_hz + search_hz)
    return lo[0], lo[1], hi[0], hi[1]


def h1_coherence(force_spectra, response_spectra):
    """H1 estimate and ordinary coherence from N averages (last axis frequency):

        H1 = S_fx / S_ff,   γ² = |S_fx|² / (S_ff S_xx),

    with S_fx = Σ_n F_n* X_n, S_ff = Σ_n |F_n|², S_xx = Σ_n |X_n|² over the averages
    (Bendat & Piersol, Random Data, 2010, Sec. 9.1). H1 is unbiased by noise on the
    response and biased low by noise on the force.
    """
    f, x = jnp.asarray(force_spectra), jnp.asarray(response_spectra)
    s_fx = jnp.sum(jnp.conj(f) * x, axis=0)
    s_ff = jnp.sum(jnp.abs(f) ** 2, axis=0)
    s_xx = jnp.sum(jnp.abs(x) ** 2, axis=0)
    return s_fx / s_ff, jnp.abs(s_fx) ** 2 / (s_ff * s_xx)
