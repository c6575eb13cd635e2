"""Features and residuals for model updating: pure functions of spectra and FRFs.

Running spectra are compared through *spectral features*, never time traces, so the
fit is blind to phases, chaos and noise: the same estimator is applied to the
model's and the measured spectrum (Hann, peak scaling, same 1 Hz grid):

* line level of a shaft order or sideband: L = 10 log10(Σ_{|f−f_c| ≤ 2.5 Hz} A² + P_floor)
  [dB re 1 (m/s²)²]; the power sum over ±2.5 bins is blind to Hann scalloping and to
  the tacho jitter of the averages, and the measured noise floor P_floor (median line
  power × bins in the window) is added to both sides, so lines under the floor carry
  no weight;
* sideband spacing at 2X: measured by :func:`motorjax.signal.sideband_pair`, modelled
  exactly as BPFO − round(BPFO/f)·f from the contact circles (the nearest pair around
  kX);
* band levels of the resonance regions and the overall level 10 Hz to the band's end.

Which orders, bands and FRF lines are compared is a motor's :class:`FeatureSet`, from
its config's ``[measurement]`` (:func:`feature_set`); the Atlas' is
:data:`ATLAS_FEATURES` (orders 1–19X, up to 3200 Hz at 10000 RPM; its four resonance
regions; FRF lines 100–3200 Hz).

Modal features of an FRF (natural frequencies and damping ratios) are identified by
LSCF in :mod:`motorjax.fit.modal`.

FRFs: ln-magnitude residuals over a band, each divided by its standard error

    σ_i² = σ_model² + (1 − γ_i²) / (2 n_avg γ_i²),

the second term being the random error of |Ĥ1| from n_avg averages at coherence γ²
(Bendat & Piersol, Random Data, 4th ed., 2010, Eq. 9.73), so antiresonances and noisy
lines count little. γ² there is the true coherence, and the estimate γ̂² of n_avg
averages is biased upward, E[γ̂²] ≈ γ² + (1 − γ²)²/n_avg (Bendat & Piersol, Sec. 9.3.3):
a line with no coherent signal at all reads γ̂² ≈ 1/n_avg = 0.1, not 0. Each line's γ²
is therefore the debiased estimate (:func:`debiased_coherence`), and a line whose γ̂²
is at that floor carries no weight: its |Ĥ1| is the noise's (on the rig's cross FRF of
the assembly, 100–500 Hz reads 20 dB above the noise-free truth at γ̂² ≈ 0.07).
The reported FRF metric (:func:`frf_rms_db`) is the RMS in dB with the same weights.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax.numpy as jnp
import numpy as np

from motorjax.signal import sideband_pair

LINE_HALF_WIDTH_HZ = 2.5
ORDERS = tuple(range(1, 20))
FRF_BAND_HZ = (100.0, 3200.0)     # the FRF lines the fit and the metrics compare
RESONANCE_BANDS_HZ = ((1150.0, 1450.0), (1850.0, 2150.0), (2500.0, 2850.0), (2950.0, 3200.0))


@dataclass(frozen=True)
class FeatureSet:
    """What a motor's spectra and FRFs are compared on (module docstring)."""

    orders: tuple[int, ...] = ORDERS
    resonance_bands_hz: tuple[tuple[float, float], ...] = RESONANCE_BANDS_HZ
    overall_hz: tuple[float, float] = (10.0, 3200.0)
    frf_band_hz: tuple[float, float] = FRF_BAND_HZ


ATLAS_FEATURES = FeatureSet()


def feature_set(cfg) -> FeatureSet:
    """A config's :class:`FeatureSet`: orders 1…``measurement.max_order``, its
    ``resonance_bands_hz``, the overall level 10 Hz–``simulation.band_hz`` and FRF lines
    100 Hz–``measurement.frf_band_hz``."""
    m = cfg.measurement
    return FeatureSet(tuple(range(1, m.max_order + 1)), m.resonance_bands_hz,
                      (10.0, cfg.simulation.band_hz), (100.0, m.frf_band_hz))


def line_power(freq_hz, amplitude, centre_hz, half_width_hz: float = LINE_HALF_WIDTH_HZ):
    """Σ A² [(m/s²)²] over the bins within half_width of centre (centre: concrete)."""
    mask = np.abs(np.asarray(freq_hz) - float(centre_hz)) <= half_width_hz + 1e-9
    return jnp.sum(jnp.asarray(amplitude)[mask] ** 2)


def band_power(freq_hz, amplitude, lo_hz: float, hi_hz: float):
    f = np.asarray(freq_hz)
    return jnp.sum(jnp.asarray(amplitude)[(f >= lo_hz) & (f <= hi_hz)] ** 2)


def noise_floor_power(freq_hz, amplitude, half_width_hz: float = LINE_HALF_WIDTH_HZ) -> float:
    """Median line power of a spectrum × bins per line window (the floor a line sits on)."""
    df = float(np.asarray(freq_hz)[1] - np.asarray(freq_hz)[0])
    n_bins = 2 * int(round(half_width_hz / df)) + 1
    return float(np.median(np.asarray(amplitude) ** 2) * n_bins)


def measured_spacing_hz(freq_hz, amplitude, shaft_hz: float, order: int = 2) -> float:
    """Sideband spacing around order·f_shaft in a measured spectrum [Hz]."""
    db = 20 * np.log10(np.maximum(np.asarray(amplitude), 1e-12))
    lo, _, hi, _ = sideband_pair(np.asarray(freq_hz), db, order * shaft_hz)
    return 0.5 * (hi - lo)


def model_spacing_hz(bearing, shaft_hz):
    """BPFO − round(BPFO/f)·f [Hz] from the bearing's contact circles."""
    bpfo = bearing.n_balls * shaft_hz * bearing.cage_ratio()
    return jnp.abs(bpfo - jnp.round(bpfo / shaft_hz) * shaft_hz)


def spectrum_features(freq_hz, amplitude, shaft_hz: float, spacing_hz: float | None,
                      floor_power: float, features: FeatureSet = ATLAS_FEATURES) -> dict:
    """{name: level [dB]} of a running spectrum's ``features`` (module docstring); no
    sideband levels when spacing_hz is None."""
    lvl = lambda p: 10.0 * jnp.log10(p + floor_power)  # noqa: E731
    out = {f"order {k}X": lvl(line_power(freq_hz, amplitude, k * shaft_hz))
           for k in features.orders}
    for side, sign in (("lower", -1), ("upper", 1)) if spacing_hz is not None else ():
        out[f"sideband 2X {side}"] = lvl(line_power(freq_hz, amplitude,
                                                    2 * shaft_hz + sign * spacing_hz, 1.5))
    for lo, hi in features.resonance_bands_hz:
        out[f"band {lo:.0f}-{hi:.0f} Hz"] = lvl(band_power(freq_hz, amplitude, lo, hi))
    lo, hi = features.overall_hz
    out[f"overall {lo:.0f}-{hi:.0f} Hz"] = lvl(band_power(freq_hz, amplitude, lo, hi))
    return out


def defect_lines_hz(bearing, shaft_hz: float, harmonics: int = 3) -> dict:
    """{"BPFO k": k·BPFO, "BPFI k": k·BPFI} [Hz], k = 1…harmonics, of a bearing at a
    shaft frequency: BPFO = N f · (cage speed / shaft speed), BPFI = N f − BPFO (thesis
    Eqs. 2.8–2.10, :mod:`motorjax.bearing.frequencies`), from the bearing's contact
    circles (concrete values: the lines a spectrum is searched at)."""
    bpfo = float(bearing.n_balls * shaft_hz * bearing.cage_ratio())
    bpfi = float(bearing.n_balls * shaft_hz) - bpfo
    return {f"{name} {k}": k * f for name, f in (("BPFO", bpfo), ("BPFI", bpfi))
            for k in range(1, harmonics + 1)}


def line_levels(freq_hz, amplitude, centres_hz: dict, floor_power: float) -> dict:
    """{name: 10 log10(Σ A² over ±2.5 Hz + P_floor) [dB]} of named lines, as the order
    levels of :func:`spectrum_features`."""
    return {k: 10.0 * jnp.log10(line_power(freq_hz, amplitude, c) + floor_power)
            for k, c in centres_hz.items()}


def _band_log_error(h_model, h_measured, coherence, freq_hz, band):
    """(γ² of the lines in the band, ln|H_model| − ln|H_measured| there)."""
    f = np.asarray(freq_hz)
    keep = (f >= band[0]) & (f <= band[1])
    return np.asarray(coherence)[keep], (jnp.log(jnp.abs(jnp.asarray(h_model)[keep]))
                                         - np.log(np.abs(np.asarray(h_measured)[keep])))


def debiased_coherence(coherence, averages: int) -> np.ndarray:
    """The coherence γ² whose n-average estimate is expected to read ``coherence``:
    the root in [0, 1] of γ̂² = γ² + (1 − γ²)²/n (the estimate's bias, Bendat & Piersol,
    Random Data, 4th ed., 2010, Sec. 9.3.3), 0 where γ̂² ≤ 1/n (no coherent signal)."""
    g = np.clip(np.asarray(coherence, dtype=float), 0.0, 1.0)
    n = float(averages)
    if n <= 1:
        return g
    b, c = n - 2.0, 1.0 - n * g          # x² + (n − 2) x + (1 − n γ̂²) = 0
    return np.clip(0.5 * (-b + np.sqrt(b * b - 4.0 * c)), 0.0, 1.0)


def frf_line_sigma(coherence, averages: int, sigma_model: float) -> np.ndarray:
    """σ_i of each line's ln-magnitude residual (module docstring): the model-error floor
    and the H1 random error at the debiased coherence; inf where it is 0."""
    g2 = debiased_coherence(coherence, averages)
    return np.where(g2 > 0, np.sqrt(sigma_model**2 + random_variance(coherence, averages)),
                    np.inf)


def informative_lines(coherence, freq_hz, averages: int, band=FRF_BAND_HZ) -> np.ndarray:
    """Mask over the record's lines: in the band, with coherent signal (debiased γ² > 0)."""
    f = np.asarray(freq_hz)
    return (f >= band[0]) & (f <= band[1]) & (debiased_coherence(coherence, averages) > 0)


def frf_standardised_residuals(h_model, h_measured, coherence, freq_hz, averages: int,
                                sigma_model: float, band=FRF_BAND_HZ):
    """(ln|H_model| − ln|H_measured|) / σ_i over the :func:`informative_lines` (module
    docstring: a line without coherent signal says nothing about the model)."""
    keep = informative_lines(coherence, freq_hz, averages, band)
    g2 = np.asarray(coherence)[keep]
    err = jnp.log(jnp.abs(jnp.asarray(h_model)[keep])) - np.log(np.abs(np.asarray(h_measured)[keep]))
    return err / frf_line_sigma(g2, averages, sigma_model)


def frf_rms_db(h_model, h_measured, coherence, freq_hz, averages: int, sigma_model: float,
               band=FRF_BAND_HZ) -> float:
    """RMS of 20 log10|H_model/H_measured| over the band [dB], each line weighted by
    1/σ_i² (:func:`frf_line_sigma`): the fit's own residual, in dB."""
    g2, err = _band_log_error(h_model, h_measured, coherence, freq_hz, band)
    w = frf_line_sigma(g2, averages, sigma_model) ** -2.0
    return float(20 / np.log(10) * np.sqrt(np.sum(w * np.asarray(err) ** 2) / np.sum(w)))


def frf_noise_rms_db(coherence, freq_hz, averages: int, sigma_model: float,
                     band=FRF_BAND_HZ) -> float:
    """What :func:`frf_rms_db` reads for a model without error, from the records' own
    noise: the same weighted RMS of the H1 random error alone [dB]."""
    f = np.asarray(freq_hz)
    g2 = np.asarray(coherence)[(f >= band[0]) & (f <= band[1])]
    sigma = frf_line_sigma(g2, averages, sigma_model)
    w = sigma ** -2.0
    return float(20 / np.log(10) * np.sqrt(np.sum(w * random_variance(g2, averages))
                                            / np.sum(w)))


def frf_noise_cost(coherence, freq_hz, averages: int, sigma_model: float,
                   band=FRF_BAND_HZ) -> float:
    """E[½‖r‖²] of a record's standardised residuals (:func:`frf_standardised_residuals`)
    for a model without error: ½ Σ σ_random,i² / σ_i² over its informative lines."""
    keep = informative_lines(coherence, freq_hz, averages, band)
    g2 = np.asarray(coherence)[keep]
    return float(0.5 * np.sum(random_variance(g2, averages)
                              / frf_line_sigma(g2, averages, sigma_model) ** 2))


def random_variance(coherence, averages: int) -> np.ndarray:
    """The H1 random error's share of σ_i², (1 − γ²)/(2 n γ²) at the debiased γ² of each
    line's measured ``coherence`` (module docstring); 0 where the line carries no
    weight (no coherent signal)."""
    g2 = debiased_coherence(coherence, averages)
    return np.where(g2 > 0, (1.0 - g2) / (2.0 * averages * np.where(g2 > 0, g2, 1.0)), 0.0)
