"""The records the running fit compares: a set's motor spectra, or its motor time records.

``measurement.running_records`` says which. ``"spectrum"`` (the Atlas' rig, and test
software's autopower exports): the set's motor spectrum records as they are.
``"time"`` (a real recording imported with ``python -m motorjax.io import-mat``): each
motor time record gives two things the model is compared on.

* **Its spectrum**, by the model's own estimator on the model's record length: Hann,
  peak-scaled amplitudes (:func:`motorjax.signal.amplitude_spectrum`) of consecutive
  segments of n = round(``simulation.record_s`` · f_s) samples, power-averaged,
  A = (mean_k A_k²)^½ (Welch's average without overlap; Bendat & Piersol, Random
  Data, 4th ed., 2010, Sec. 11.5), up to ``simulation.band_hz``. Nothing is resampled:
  the grid is f_s/n, the record's own.
* **Its envelope**: the band by the kurtogram within ``measurement.envelope_min_hz`` and
  ``simulation.band_hz`` (the model's band: :func:`motorjax.envelope.best_band`), and
  the levels of the monitored bearing's defect lines in the segment-averaged envelope
  power spectrum (:func:`motorjax.envelope.mean_envelope_power`),

      L = 10 log10(Σ_{|f − f_c| ≤ 2.5 Hz} P(f) + P_floor)   [dB re 1 (m/s²)⁴],

  as the order levels of :mod:`motorjax.fit.features`: P_floor, the median envelope
  power between 5 Hz and the band's width (the squared envelope of a band B wide has no
  content above B) times the bins in a line's window, is added to the model's level
  too, so that lines under the measured floor carry no weight. The lines
  (:func:`envelope_lines_hz`): 1X (the inner race's load-zone modulation), k·BPFO,
  k·BPFI and k·2BSF for k = 1…3 (Randall & Antoni, MSSP 25, 2011, Sec. 2), from the
  bearing's contact circles. Two lines closer than a window's width (5 Hz) cannot be
  told apart and are both left out: at 1796 RPM on the CWRU 6205, 3·BPFO = 321.9 Hz and
  2·BPFI = 324.2 Hz.

**The healthy record's background.** A real motor's spectrum holds lines no model
class has: on the CWRU normal record the fitted class stays 10–27 dB under 4X–27X. A
defect's impacts then lower the cost by filling those orders in with their broadband
response, not by their own signature (on the normal record a 2 µm outer-race bump took
the order cost from 4065 to 1890 at an unchanged envelope). So the fit on a healthy
record writes what the class lacks there, per spectrum feature,

    B_k = max(P_measured,k − P_model,k, 0)   [(m/s²)²],

(``background.json`` of ``python -m motorjax.fit``, :func:`background`), and a config
that names it (``measurement.background_file``) adds B_k to the model's feature power
on every record: the model then predicts the healthy machine's spectrum plus what its
physics changes. The diagnosis' raw defect lines k·BPFO and k·BPFI are among the
features B is taken on: the CWRU rig's own lines near 148, 162 and 192 Hz are in every
record, and 162 Hz is within 0.3 % of BPFI, so a healthy baseline without them leaves
the normal record's gap at its own rig line (66 % of it at BPFI 1, −23.7 dB). The
envelope lines carry no background: their band is each record's own.

**The level weight.** A level estimated from k averaged segments has a random error of
(10/ln 10)/√k dB where the bin is noise (the normalised random error 1/√k of an
autospectral density estimate of n_d averages: Bendat & Piersol, Random Data, 4th ed.,
2010, Ch. 8), and the lines of a
real record's envelope sit at or near its floor. A time record's levels are therefore
weighted by σ = (σ_0² + (4.34 dB)²/k)^½, σ_0 = 1 dB (the rig spectra's weight,
:data:`motorjax.fit.job.LEVEL_SIGMA_DB`): 2.2 dB for the CWRU's 5 one-second segments
(:func:`level_sigma_db`). For a line far above the floor it overstates the error.

The 2X sideband spacing of :class:`~motorjax.fit.job.RunningTarget` (the Atlas
thesis' bearing signature in the raw spectrum) is not sought in a time record: there
the envelope carries the bearing's modulation.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path

import jax.numpy as jnp
import numpy as np

from motorjax.envelope import Band, best_band, mean_envelope_power
from motorjax.errors import InputError
from motorjax.fit.features import LINE_HALF_WIDTH_HZ, line_power, noise_floor_power
from motorjax.io import MOTOR, SPECTRUM, TIME
from motorjax.signal import amplitude_spectrum

HARMONICS = 3
ENVELOPE_FLOOR_FROM_HZ = 5.0


@dataclass(frozen=True)
class EnvelopeTarget:
    """A time record's envelope features (module docstring) and what the model side
    needs to compute its own: the band and the segment's length."""

    band: Band
    segment_s: float              # the averaged segments' duration [s]: the model's record
    segments: int                 # how many were averaged
    lines_hz: dict                # {name: centre [Hz]}
    levels: dict                  # {name: level [dB re 1 (m/s²)⁴]}
    floor_power: float            # [(m/s²)⁴]


def level_sigma_db(segments: int, sigma0_db: float) -> float:
    """σ of a time record's level residuals [dB] (module docstring)."""
    return float(np.hypot(sigma0_db, 10.0 / np.log(10.0) / np.sqrt(segments)))


def segment_samples(rec, record_s: float) -> int:
    """n = round(record_s · f_s) of a time record, f_s from its own sample spacing."""
    fs = 1.0 / float(rec.x[1] - rec.x[0])
    n = int(round(record_s * fs))
    if rec.data.size < n:
        raise InputError(f"record {rec.id!r}: {rec.data.size} samples at {fs:g} Hz are "
                         f"shorter than one {record_s:g}-s segment (simulation.record_s)")
    return n


def welch_amplitude(x, sample_hz: float, n: int):
    """(frequencies [Hz], (mean_k A_k²)^½) of the Hann peak amplitudes of ``x``'s
    consecutive ``n``-sample segments (module docstring)."""
    k = x.size // n
    f, a = amplitude_spectrum(jnp.asarray(np.asarray(x[:k * n]).reshape(k, n)), sample_hz)
    return np.asarray(f), np.sqrt(np.mean(np.asarray(a) ** 2, axis=0))


def spectrum_of(rec, record_s: float, band_hz: float):
    """The motor spectrum record [m/s² peak] of a time record (module docstring): same
    id, role, speed and sensor, its frequencies 0…``band_hz`` on the record's grid."""
    n = segment_samples(rec, record_s)
    fs = 1.0 / float(rec.x[1] - rec.x[0])
    f, a = welch_amplitude(rec.data, fs, n)
    keep = f <= band_hz + 1e-9
    return dataclasses.replace(rec, kind=SPECTRUM, x=f[keep], data=a[keep])


def envelope_lines_hz(bearing, shaft_hz: float, harmonics: int = HARMONICS) -> dict:
    """{name: Hz} of the envelope lines of a bearing at a shaft frequency (module
    docstring): with the cage ratio c of its contact circles, FTF = c f, BPFO = N c f,
    BPFI = N (1 − c) f and BSF = (1 − c) f r_i/r_b (the ball's spin relative to the
    cage, :mod:`motorjax.effects.ball_defect`); pairs closer than 5 Hz left out."""
    c = float(bearing.cage_ratio())
    circles = bearing.circles()
    spin = float(circles.inner_radius / (0.5 * circles.effective_ball_diameter))
    base = {"BPFO": bearing.n_balls * c * shaft_hz, "BPFI": bearing.n_balls * (1 - c) * shaft_hz,
            "2BSF": 2.0 * (1 - c) * shaft_hz * spin}
    lines = {"envelope 1X": shaft_hz}
    lines.update({f"envelope {name} {k}": k * f for name, f in base.items()
                  for k in range(1, harmonics + 1)})
    close = {a for a in lines for b in lines if a != b
             and abs(lines[a] - lines[b]) < 2 * LINE_HALF_WIDTH_HZ}
    return {k: v for k, v in lines.items() if k not in close}


def envelope_levels(freq_hz, power, lines_hz: dict, floor_power: float) -> dict:
    """{name: 10 log10(Σ P over ±2.5 Hz + P_floor) [dB]} of the envelope lines."""
    return {k: 10.0 * jnp.log10(line_power(freq_hz, jnp.sqrt(power), c) + floor_power)
            for k, c in lines_hz.items()}


def envelope_target(rec, cfg, bearing) -> EnvelopeTarget:
    """A time record's :class:`EnvelopeTarget` on ``cfg``'s record length and bands, at
    ``bearing``'s lines (module docstring)."""
    fs = 1.0 / float(rec.x[1] - rec.x[0])
    try:
        band = best_band(rec.data, fs, min_hz=cfg.measurement.envelope_min_hz,
                         max_hz=cfg.simulation.band_hz)
    except ValueError as exc:
        raise InputError(f"record {rec.id!r}: envelope band: {exc}") from None
    n = segment_samples(rec, cfg.simulation.record_s)
    f, p = mean_envelope_power(rec.data, fs, band.edges_hz, n)
    lo, hi = band.edges_hz
    inside = (f >= ENVELOPE_FLOOR_FROM_HZ) & (f <= hi - lo)
    floor = noise_floor_power(f[inside], np.sqrt(p[inside]))
    lines = envelope_lines_hz(bearing, rec.rpm / 60.0)
    levels = {k: float(v) for k, v in envelope_levels(f, p, lines, floor).items()}
    return EnvelopeTarget(band, n / fs, rec.data.size // n, lines, levels, floor)


def raw_records(data, cfg, role: str) -> list:
    """The motor records of ``role`` the running fit uses, as stored (spectra or time
    records: ``measurement.running_records``), slowest first."""
    kind = SPECTRUM if cfg.measurement.running_records == "spectrum" else TIME
    return sorted((r for r in data.records if r.kind == kind and r.part == MOTOR
                   and r.role == role), key=lambda r: r.rpm)


def motor_records(fm, data, role: str) -> list[tuple]:
    """[(spectrum record, EnvelopeTarget or None)] of the motor's running records of
    ``role``, slowest first (module docstring); ``fm``: the FitModel, whose monitored
    bearing gives the envelope lines."""
    cfg = fm.cfg
    recs = raw_records(data, cfg, role)
    if cfg.measurement.running_records == "spectrum":
        return [(r, None) for r in recs]
    bearing = fm.motor.bearings[cfg.monitored_index]
    return [(spectrum_of(r, cfg.simulation.record_s, cfg.simulation.band_hz),
             envelope_target(r, cfg, bearing)) for r in recs]


def background(targets: list, model_feats: list) -> dict:
    """{sensor: {feature: B_k [(m/s²)²]}} (module docstring) of fit targets and the
    model's features at them (:func:`motorjax.fit.job.model_features`), the envelope
    lines left out."""
    out = {}
    for t, feats in zip(targets, model_feats):
        b = out.setdefault(t.sensor, {})
        for k, level in t.features.items():
            if not k.startswith("envelope"):
                b[k] = max(10.0 ** (level / 10.0) - 10.0 ** (float(feats[k]) / 10.0), 0.0)
    return out


def write_background(bg: dict, record_ids: list) -> bytes:
    """background.json's bytes: the powers by sensor and the records they come from."""
    return json.dumps({"unit": "(m/s^2)^2", "records": record_ids, "background": bg},
                      indent=1).encode()


def read_background(cfg) -> dict:
    """{sensor: {feature: power}} of ``measurement.background_file``, {} if none named."""
    name = cfg.measurement.background_file
    if not name:
        return {}
    path = Path(name)
    try:
        bg = json.loads(path.read_text())["background"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise InputError(f"{cfg.source}: measurement.background_file {str(path)!r}: expected "
                         f"the background.json of python -m motorjax.fit ({exc})") from None
    return bg
