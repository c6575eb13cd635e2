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
