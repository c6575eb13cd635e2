"""Envelope analysis (motorjax.envelope): the kurtogram finds the band a train of
impacts rings, the squared envelope spectrum shows the impacts' rate, and on the real
CWRU records the outer-race fault's BPFO stands out."""

from pathlib import Path

import numpy as np
import pytest
from scipy.io import loadmat

from motorjax.envelope import best_band, spectral_kurtosis, squared_envelope_spectrum

ROOT = Path(__file__).resolve().parents[1]
FS = 48000.0


def _impacts(rate_hz, resonance_hz, zeta, seconds=2.0, noise=0.3, seed=0):
    """Unit impacts at ``rate_hz`` ringing a mode at ``resonance_hz`` (damping ratio
    ``zeta``) in white noise of std ``noise``."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(seconds * FS)) / FS
    ring_t = np.arange(int(0.01 * FS)) / FS
    w = 2 * np.pi * resonance_hz
    ring = np.exp(-zeta * w * ring_t) * np.sin(w * np.sqrt(1 - zeta ** 2) * ring_t)
    x = np.zeros_like(t)
    for t0 in np.arange(0.0, seconds - 0.01, 1.0 / rate_hz):
        i = int(round(t0 * FS))
        x[i:i + ring.size] += ring
    return x + noise * rng.normal(size=t.size)


def test_the_kurtogram_finds_the_ringing_band_and_the_envelope_its_rate():
    """Impacts at 97.3 Hz ring a 5 kHz mode (ζ = 0.02, a half-power band of ±100 Hz): the
    band holds 5 kHz, and the squared envelope spectrum's largest line over 20–500 Hz
    is the rate, to the record's bin (0.5 Hz)."""
    x = _impacts(97.3, 5000.0, 0.02)
    band = best_band(x, FS, min_hz=1000.0)
    lo, hi = band.edges_hz
    assert lo <= 5000.0 <= hi and band.kurtosis > 1.0
    f, a = squared_envelope_spectrum(x, FS, band.edges_hz)
    sel = (f > 20) & (f < 500)
    assert abs(f[sel][np.argmax(a[sel])] - 97.3) <= f[1]


def test_gaussian_noise_has_no_spectral_kurtosis():
    """SK = 0 for stationary Gaussian noise; its estimate over K independent frames has
    a standard deviation of 2/√K (Antoni, MSSP 20, 2006, Sec. 4.1). Hann frames at a
    quarter hop overlap, so K is taken as the non-overlapping count, the smaller: the
    median |SK| over the bins within three of those."""
    x = np.random.default_rng(1).normal(size=int(4 * FS))
    window = 256
    _, sk = spectral_kurtosis(x, FS, window)
    k = x.size // window
    assert np.median(np.abs(sk[1:-1])) < 3 * 2 / np.sqrt(k)


def _record(number: str):
    d = loadmat(str(ROOT / "data" / "cwru" / f"{number}.mat"))
    return d[f"X{number:0>3}_DE_time"].ravel(), float(d[f"X{number:0>3}RPM"].ravel()[0])


def test_the_real_outer_race_record_shows_bpfo_in_its_envelope():
    """CWRU record 135 (outer race, 0.007 in): the kurtogram's band above 1 kHz, then the
    squared envelope spectrum's largest line over 20–500 Hz is BPFO = 3.5848 × the shaft
    rate (the CWRU site's factor), within the ±1 % that the files' hand-recorded RPM
    allows (data/cwru/README.md)."""
    x, rpm = _record("135")
    band = best_band(x, FS, min_hz=1000.0)
    f, a = squared_envelope_spectrum(x, FS, band.edges_hz)
    sel = (f > 20) & (f < 500)
    assert f[sel][np.argmax(a[sel])] == pytest.approx(3.5848 * rpm / 60, rel=0.01)


def test_the_faulty_records_are_more_impulsive_than_the_normal_one():
    """The largest spectral kurtosis of the normal record (97) under those of the inner-
    and outer-race records (109, 135): a fault's impacts make the signal impulsive."""
    sk = {n: best_band(_record(n)[0], FS, min_hz=1000.0).kurtosis for n in ("97", "109", "135")}
    assert sk["97"] < min(sk["109"], sk["135"])
