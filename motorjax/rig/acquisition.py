"""The acquisition chain of the thesis' tests, applied to the twin's exact responses.

**Hammer test** (free-free parts, Sections 4.2.1–4.2.4): for each of N averages the
impact is a half-sine pulse whose length T_c models the tip (metal tip ≈ 0.2–0.3 ms,
flat spectrum to ≈ 1/T_c; Brüel & Kjær, Hammer tips, BR 0434), with ±10 % scatter in
peak force and a random trigger delay. The response is x = IFFT(H · FFT(f)) on the
analyser's record (exact for the linear twin; the record is long enough that the
decay wraps by < 1e-3). White noise is added to both channels, the force channel gets
a force window (rectangular around the pulse) and both an exponential window that
decays to ``exp_end`` at the record end (its added damping 1/(ω τ) is stated in the
set's description). H1 and the coherence follow from the averaged spectra
(:func:`motorjax.signal.h1_coherence`).

**Running spectra** (Sections 3.2, 5.2): the twin's accelerometer signal (sampled at
the simulator's rate) passes an anti-aliasing FIR low-pass and is decimated to the
analyser's rate (``scipy.signal.decimate``, zero phase), sensor noise is added, and
each average (one per tacho-jittered speed) gets a Hann window; the spectra are RMS
averaged and scaled to peak amplitude (:mod:`motorjax.signal`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.signal

from motorjax.errors import InputError
from motorjax.signal import h1_coherence


@dataclass(frozen=True)
class HammerSettings:
    sample_hz: float = 8192.0
    record_s: float = 1.0
    averages: int = 10
    pulse_s: float = 2.5e-4            # metal tip
    peak_force_n: float = 100.0
    force_scatter: float = 0.10
    pre_trigger_s: float = 0.01
    force_window_s: float = 0.005
    exp_end: float = 0.01              # exponential window value at the record end
    force_noise_n: float = 0.05
    response_noise_m_s2: float = 0.02
    band_hz: float = 3200.0


@dataclass(frozen=True)
class RunningSettings:
    analyser_hz: float = 8192.0
    sensor_noise_m_s2: float = 1e-3    # white, per sample (IEPE accelerometer + ADC)
    band_hz: float = 3200.0


def half_sine_pulse(n: int, sample_hz: float, duration_s: float, peak_n: float,
                    delay_s: float) -> np.ndarray:
    t = np.arange(n) / sample_hz - delay_s
    inside = (t >= 0.0) & (t <= duration_s)
    return np.where(inside, peak_n * np.sin(np.pi * np.clip(t / duration_s, 0, 1)), 0.0)


def hammer_test(inertance, rng: np.random.Generator, s: HammerSettings = HammerSettings()):
    """(freq_hz, H1, coherence) in the 0–band_hz grid for an ``inertance(freq_hz)``
    callable [m/s²/N] (see the module docstring)."""
    n = int(round(s.sample_hz * s.record_s))
    freq = np.fft.rfftfreq(n, 1.0 / s.sample_hz)
    h = np.asarray(inertance(freq))
    t = np.arange(n) / s.sample_hz
    exp_w = np.exp(-t / window_time_constant_s(s))
    f_spec, x_spec = [], []
    for _ in range(s.averages):
        delay = s.pre_trigger_s * (1.0 + 0.2 * rng.uniform(-1, 1))
        f = half_sine_pulse(n, s.sample_hz, s.pulse_s,
                            s.peak_force_n * (1 + s.force_scatter * rng.uniform(-1, 1)), delay)
        x = np.fft.irfft(h * np.fft.rfft(f), n)
        f_meas = f + s.force_noise_n * rng.standard_normal(n)
        x_meas = x + s.response_noise_m_s2 * rng.standard_normal(n)
        force_w = (t >= delay - 0.002) & (t <= delay + s.force_window_s)
        f_spec.append(np.fft.rfft(f_meas * force_w * exp_w))
        x_spec.append(np.fft.rfft(x_meas * exp_w))
    h1, coh = h1_coherence(np.stack(f_spec), np.stack(x_spec))
    keep = freq <= s.band_hz + 1e-9
    return freq[keep], np.asarray(h1)[keep], np.asarray(coh)[keep]


def window_time_constant_s(s: HammerSettings = HammerSettings()) -> float:
    """τ of the exponential window exp(−t/τ) that decays to ``exp_end`` at the record end."""
    return float(-s.record_s / np.log(s.exp_end))


def exponential_window_damping(freq_hz, s: HammerSettings = HammerSettings()):
    """Damping ratio the exponential window adds at freq_hz: 1/(ω τ)."""
    return 1.0 / (2 * np.pi * np.asarray(freq_hz) * window_time_constant_s(s))


def running_spectrum(signals, sim_hz: float, rng: np.random.Generator,
                     s: RunningSettings = RunningSettings()):
    """(freq_hz, peak amplitude [m/s²]) of the averaged analyser spectrum of the
    signals (n_averages, n_samples) sampled at sim_hz (see the module docstring)."""
    signals = np.atleast_2d(np.asarray(signals, dtype=float))
    factor = int(round(sim_hz / s.analyser_hz))
    if factor < 1 or abs(factor * s.analyser_hz - sim_hz) > 1e-6 * sim_hz:
        raise InputError(f"simulator rate {sim_hz} Hz is not a multiple of the analyser's "
                         f"{s.analyser_hz} Hz")
    x = scipy.signal.decimate(signals, factor, ftype="fir", axis=-1) if factor > 1 else signals
    x = x + s.sensor_noise_m_s2 * rng.standard_normal(x.shape)
    n = x.shape[-1]
    w = 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(n) / n)
    spec = np.fft.rfft(x * w, axis=-1)
    amp = 2.0 * np.sqrt(np.mean(np.abs(spec) ** 2, axis=0)) / np.sum(w)
    freq = np.fft.rfftfreq(n, 1.0 / s.analyser_hz)
    keep = freq <= s.band_hz + 1e-9
    return freq[keep], amp[keep]
