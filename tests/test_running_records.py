"""The running fit on time records: the spectrum and envelope estimators, the envelope
lines and band, the healthy record's background, the candidates' fields
(motorjax.fit.running_records, motorjax.envelope)."""

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from motorjax import ConfigError, load_config
from motorjax.bearing.frequencies import bearing_frequencies
from motorjax.effects import with_effect
from motorjax.envelope import envelope_power_spectrum, mean_envelope_power
from motorjax.errors import InputError
from motorjax.fit.job import RunningTarget, model_features, running_targets
from motorjax.fit.model import FitModel
from motorjax.fit.running_records import background, envelope_lines_hz, read_background, \
    spectrum_of, welch_amplitude
from motorjax.io import FIT, MOTOR, TIME, MeasurementSet, Record
from motorjax.io.mat import mat_vector

ROOT = Path(__file__).resolve().parents[1]
REAL = ROOT / "configs/cwru/real.toml"
FS = 48000.0


@pytest.fixture(scope="module")
def cfg():
    return load_config(REAL)


def _am(n: int, fs: float, carrier_hz: float, mod_hz: float, depth: float, amp: float = 1.0):
    t = np.arange(n) / fs
    return amp * (1.0 + depth * np.cos(2 * np.pi * mod_hz * t)) * np.cos(2 * np.pi * carrier_hz * t)


def test_the_envelope_line_power_is_the_squared_envelopes_line():
    """x = A (1 + m cos Ωt) cos ω_c t: |x_a|² = A² (1 + 2m cos Ωt + …), so the line at Ω
    has power (2 m A²)², exactly for Ω on a bin 3 or more bins from DC (the Hann²
    window's spectrum is 0 beyond ±2 bins)."""
    n, fs = 8192, 8192.0
    x = _am(n, fs, 2000.0, 107.0, 0.2, amp=3.0)
    f, p = envelope_power_spectrum(x, fs, (1500.0, 2500.0))
    k = int(np.argmin(np.abs(f - 107.0)))
    assert np.asarray(p)[k] == pytest.approx((2 * 0.2 * 9.0) ** 2, rel=1e-9)
    # the lines at 2Ω have (m² A²/2)²: the square of the envelope, no other component
    k2 = int(np.argmin(np.abs(f - 214.0)))
    assert np.asarray(p)[k2] == pytest.approx((0.2 ** 2 * 9.0 / 2) ** 2, rel=1e-9)


def test_the_segment_average_of_a_stationary_record_is_one_segments_estimate():
    n, fs = 4096, 8192.0
    x = _am(8 * n, fs, 2000.0, 108.0, 0.3)
    f1, p1 = envelope_power_spectrum(x[:n], fs, (1500.0, 2500.0))
    f8, p8 = mean_envelope_power(x, fs, (1500.0, 2500.0), n)
    assert np.allclose(f1, f8)
    assert np.allclose(np.asarray(p1), p8, rtol=1e-9, atol=1e-12)


def test_the_welch_amplitude_is_the_peak_amplitude_of_a_line():
    """A sine of 0.7 m/s² on a bin reads 0.7 in every segment, so in their power mean."""
    fs, n = FS, 48000
    t = np.arange(5 * n + 123) / fs
    f, a = welch_amplitude(0.7 * np.sin(2 * np.pi * 120.0 * t), fs, n)
    assert f[1] - f[0] == pytest.approx(1.0)
    assert a[120] == pytest.approx(0.7, rel=1e-9)


def _time_record(x, fs=FS, rpm=1796.0, rid="r"):
    return Record(rid, TIME, MOTOR, ("DE accelerometer", "y"), None, rpm, FIT,
                  np.arange(x.size) / fs, np.asarray(x, dtype=float))


def test_a_time_records_spectrum_keeps_its_grid_id_and_speed():
    rec = _time_record(np.random.default_rng(0).normal(size=3 * 48000 + 7))
    s = spectrum_of(rec, 1.0, 3200.0)
    assert s.kind == "spectrum" and s.id == rec.id and s.rpm == rec.rpm and s.role == FIT
    assert s.x[0] == 0.0 and s.x[-1] == pytest.approx(3200.0) and s.x.size == 3201
    with pytest.raises(InputError, match="shorter than one 1-s segment"):
        spectrum_of(_time_record(np.zeros(1000)), 1.0, 3200.0)


def test_the_envelope_lines_are_the_bearings_and_close_pairs_are_left_out(cfg):
    """The DE 6205 at 1796 RPM: BPFO, BPFI and 2·BSF as Eqs. 2.8–2.12 give them from the
    pitch and ball diameters (to the contact circles' 0.3 %); 3·BPFO = 321.9 Hz and
    2·BPFI = 324.2 Hz are 2.3 Hz apart, under a window's 5 Hz, and both left out."""
    fm = FitModel.from_config(cfg)
    bearing = fm.motor.bearings[cfg.monitored_index]
    shaft = 1796.0 / 60.0
    lines = envelope_lines_hz(bearing, shaft)
    nominal = bearing_frequencies(shaft, 9, 2 * 3.970e-3, 2 * 19.52e-3, 0.0)
    assert lines["envelope BPFO 1"] == pytest.approx(float(nominal.bpfo_hz), rel=3e-3)
    assert lines["envelope BPFI 1"] == pytest.approx(float(nominal.bpfi_hz), rel=3e-3)
    assert lines["envelope 2BSF 1"] == pytest.approx(2 * float(nominal.bsf_hz), rel=3e-3)
    # the CWRU site's multiples of the shaft rate: BPFO 3.5848, BPFI 5.4152, 2BSF 4.7135
    assert lines["envelope BPFO 1"] / shaft == pytest.approx(3.5848, rel=3e-3)
    assert lines["envelope 2BSF 1"] / shaft == pytest.approx(4.7135, rel=3e-3)
    assert "envelope BPFO 3" not in lines and "envelope BPFI 2" not in lines
    assert lines["envelope 1X"] == shaft


def _impacts(fs, seconds, rate_hz, ring_hz, seed=0):
    """Decaying rings struck at rate_hz, in white noise: an outer-race fault."""
    rng = np.random.default_rng(seed)
    n = int(seconds * fs)
    x = 0.05 * rng.normal(size=n)
    t = np.arange(int(0.009 * fs)) / fs               # to exp(-9): no edge of its own
    ring = np.exp(-t * 1000.0) * np.sin(2 * np.pi * ring_hz * t)
    for t0 in np.arange(0.0, seconds - 0.01, 1.0 / rate_hz):
        i = int(t0 * fs)
        x[i:i + ring.size] += ring
    return x


def test_an_outer_race_fault_stands_in_the_envelope_at_bpfo_and_not_at_bpfi(cfg):
    """Impacts at the DE's BPFO ringing 1.6 kHz: the kurtogram's band lies between
    envelope_min_hz and the model's band and holds the ring; there the envelope's BPFO
    line stands over 20 dB above the floor, BPFI within 6 dB of it."""
    fm = FitModel.from_config(cfg)
    bpfo = envelope_lines_hz(fm.motor.bearings[cfg.monitored_index], 1796 / 60)["envelope BPFO 1"]
    rec = _time_record(_impacts(FS, 5.0, bpfo, 1600.0))
    data = MeasurementSet("synthetic", (rec,), {}, synthetic=True)
    target = running_targets(fm, data)[0]
    lo, hi = target.envelope.band.edges_hz
    assert cfg.measurement.envelope_min_hz <= lo < 1600.0 < hi <= cfg.simulation.band_hz
    floor = 10 * np.log10(target.envelope.floor_power)
    assert target.features["envelope BPFO 1"] > floor + 20.0
    assert target.features["envelope BPFI 1"] < floor + 6.0
    assert target.spacing_hz is None           # no 2X sideband spacing from a time record


@pytest.mark.parametrize("stem, line, other", [("135", "envelope BPFO 1", "envelope BPFI 1"),
                                               ("109", "envelope BPFI 1", "envelope BPFO 1")])
def test_the_real_faults_stand_in_their_envelope_lines(cfg, stem, line, other):
    """CWRU 135 (outer race) and 109 (inner race), the DE channel at 1796 RPM: the
    fault's line stands over 20 dB above the envelope floor of the kurtogram's band
    (Smith & Randall 2015 class both as clearly diagnosable), and over the other race's
    line by 10 dB; on the normal record 97 no envelope line is 10 dB above the floor."""
    fm = FitModel.from_config(cfg)
    x = mat_vector(ROOT / f"data/cwru/{stem}.mat", f"X{int(stem):03d}_DE_time") * 9.80665
    t = running_targets(fm, MeasurementSet("cwru", (_time_record(x),), {}, synthetic=False))[0]
    floor = 10 * np.log10(t.envelope.floor_power)
    assert t.features[line] > floor + 20.0
    assert t.features[line] > t.features[other] + 10.0
    x = mat_vector(ROOT / "data/cwru/97.mat", "X097_DE_time") * 9.80665
    t = running_targets(fm, MeasurementSet("cwru", (_time_record(x),), {}, synthetic=False))[0]
    floor = 10 * np.log10(t.envelope.floor_power)
    assert max(v for k, v in t.features.items() if k.startswith("envelope")) < floor + 10.0


def test_the_background_is_what_the_model_lacks_and_never_negative(tmp_path, cfg):
    target = RunningTarget(1796.0, {"order 1X": 10.0, "order 2X": -20.0, "envelope 1X": -5.0},
                           None, 1e-6, 10, 1.0, "r", sensor="DE accelerometer")
    model = {"order 1X": 0.0, "order 2X": -10.0, "envelope 1X": -50.0}
    bg = background([target], [model])
    assert bg == {"DE accelerometer": {"order 1X": pytest.approx(9.0), "order 2X": 0.0}}
    missing = dataclasses.replace(cfg, measurement=dataclasses.replace(
        cfg.measurement, background_file=str(tmp_path / "nothing.json")))
    with pytest.raises(InputError, match="nothing.json"):
        read_background(missing)
    (tmp_path / "bg.json").write_text(json.dumps({"background": bg}))
    named = dataclasses.replace(missing, measurement=dataclasses.replace(
        cfg.measurement, background_file=str(tmp_path / "bg.json")))
    assert read_background(named) == bg


@pytest.mark.slow
def test_the_background_is_added_to_the_models_feature_power(cfg):
    """A target with background B_k: the model's level of feature k is 10 log10(P_k + B_k)
    for the P_k of the same target without it; the envelope lines are unchanged."""
    fm = FitModel.from_config(cfg)
    rec = _time_record(_impacts(FS, 2.0, 107.0, 1500.0))
    plain = running_targets(fm, MeasurementSet("synthetic", (rec,), {}, synthetic=True))[0]
    bg = {"order 1X": 1e-3, "overall 10-3200 Hz": 2.0}
    with_bg = dataclasses.replace(plain, background=bg)
    values = fm.initial_values()
    a = model_features(fm, values, plain)[0]
    b = model_features(fm, values, with_bg)[0]
    for k, p in bg.items():
        assert float(b[k]) == pytest.approx(10 * np.log10(10 ** (float(a[k]) / 10) + p),
                                            rel=1e-9)
    assert float(b["order 2X"]) == float(a["order 2X"])
    assert float(b["envelope BPFO 1"]) == float(a["envelope BPFO 1"])


@pytest.mark.parametrize("table, message", [
    ("[measurement]\nenvelope_min_hz = 0.0", "envelope_min_hz' must be > 0"),
    ("[candidates.outer_race_defect]\ndepth_m = 1e-6", "candidates.outer_race_defect.depth_m"),
    ("[candidates.outer_race_defect]\nbearing = \"FE\"", "candidates.outer_race_defect.bearing"),
])
def test_time_records_need_an_envelope_band_and_candidates_set_no_fitted_field(
        tmp_path, table, message):
    bad = tmp_path / "bad.toml"
    bad.write_text(f'base = "{REAL}"\n{table}\n')
    with pytest.raises(ConfigError, match=message):
        load_config(bad)


def test_a_candidate_takes_its_configured_fields_and_the_monitored_bearing(cfg):
    on = with_effect(cfg, "outer_race_defect", depth_m=1e-6).effects["outer_race_defect"]
    assert (on.width_rad, on.bearing, on.depth_m) == (0.0076, "DE", 1e-6)
    plain = dataclasses.replace(cfg, candidates={})
    assert with_effect(plain, "outer_race_defect").effects["outer_race_defect"].width_rad == 0.05
