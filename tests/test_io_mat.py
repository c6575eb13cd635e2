"""Time records from MAT files (motorjax.io.mat, ``python -m motorjax.io import-mat``): the
CWRU development records round-trip into a measurement set with their values, rate and
units, and bad input is a one-line error that changes nothing."""

import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from scipy.io import loadmat, savemat

from helpers import run_cli
from motorjax.io import read_set
from motorjax.io.__main__ import main
from motorjax.io.uff import STANDARD_GRAVITY

ROOT = Path(__file__).resolve().parents[1]
NORMAL = ROOT / "data" / "cwru" / "97.mat"
CWRU = ROOT / "configs" / "cwru" / "cwru.toml"


def _import(out, *extra, file=NORMAL, var="X097_DE_time", sensor="DE accelerometer"):
    return run_cli(main, "import-mat", file, "--var", var, "--fs", "48000", "--config", CWRU,
                   "--sensor", sensor, "--out", out, *extra)


@pytest.mark.slow
def test_a_cwru_record_round_trips_with_its_values_rate_and_units(tmp_path):
    """Both channels of the normal record, in g at 48 kHz, the speed from the file's own
    X097RPM. Read back through the fit's path: acceleration × 9.80665 m/s² per g (ISO
    80000-3) to the 12 significant digits pyuff writes the UFF's double-precision data
    with (%20.11e in the standard's E20.12 field: 5e-12 relative), the rate to the 6 of
    its record 7 (the abscissa increment is E13.5 in the UFF standard: 5e-6 relative),
    the sample count exact."""
    raw = loadmat(str(NORMAL))
    out = tmp_path / "normal"
    for var, sensor in (("X097_DE_time", "DE accelerometer"), ("X097_FE_time", "FE accelerometer")):
        code, stdout, stderr = _import(out, "--unit", "g", "--rpm-var", "X097RPM", "--role",
                                       "fit", var=var, sensor=sensor)
        assert code == 0, stderr
        assert "243938 samples at 48000 Hz" in stdout
    mset = read_set(out)
    assert not mset.synthetic and len(mset.records) == 2
    for rec, var, sensor in zip(mset.records, ("X097_DE_time", "X097_FE_time"),
                                ("DE accelerometer", "FE accelerometer")):
        assert (rec.kind, rec.part, rec.role, rec.rpm) == ("time", "motor", "fit", 1796.0)
        assert rec.response == (sensor, "y")                 # radial at 12 o'clock is +y
        want = raw[var].ravel() * STANDARD_GRAVITY
        assert rec.data.size == want.size == 243938
        np.testing.assert_allclose(rec.data, want, rtol=5e-12, atol=0)
        assert 1.0 / (rec.x[1] - rec.x[0]) == pytest.approx(48000.0, rel=5e-6)
        assert rec.x[0] == 0.0
    assert mset.nodes["DE accelerometer"][0] != mset.nodes["FE accelerometer"][0]


def _small_mat(tmp_path) -> tuple[Path, np.ndarray]:
    """A 1000-sample channel and its speed, as the CWRU files store them (n×1, 1×1)."""
    p = tmp_path / "small.mat"
    x = np.random.default_rng(0).normal(size=1000)
    savemat(str(p), {"acc": x.reshape(-1, 1), "rpm": np.array([[1797]], dtype=np.uint16)})
    return p, x


@pytest.mark.parametrize("unit, factor", [("g", STANDARD_GRAVITY), ("m/s^2", 1.0)])
def test_the_stated_unit_alone_decides_the_conversion(tmp_path, unit, factor):
    """g is converted (× 9.80665), m/s² kept: the values to pyuff's 12 digits (above), the
    rate to record 7's 6, the speed from the file's variable."""
    path, x = _small_mat(tmp_path)
    code, _, stderr = _import(tmp_path / "set", "--unit", unit, "--rpm-var", "rpm", "--role",
                              "heldout", file=path, var="acc")
    assert code == 0, stderr
    rec = read_set(tmp_path / "set").records[0]
    np.testing.assert_allclose(rec.data, x * factor, rtol=5e-12, atol=0)
    assert 1.0 / (rec.x[1] - rec.x[0]) == pytest.approx(48000.0, rel=5e-6)
    assert (rec.rpm, rec.role, rec.id) == (1797.0, "heldout", "time/1797/DE accelerometer/small/acc")


def _bad_mat(tmp_path) -> Path:
    p = tmp_path / "bad.mat"
    x = np.arange(10.0)
    x[3] = np.nan
    savemat(str(p), {"acc": x.reshape(-1, 1), "two": np.ones((3, 2)), "rpm": np.array([[1797]])})
    return p


@pytest.mark.parametrize("var, extra, message", [
    ("nope", ("--rpm", "1797"), r"bad.mat: no variable 'nope'; the file has \['acc', 'rpm', 'two'\]"),
    ("acc", ("--rpm", "1797"), r"bad.mat: variable 'acc' has 1 non-finite samples, the first at index 3"),
    ("two", ("--rpm", "1797"), r"bad.mat: variable 'two' must be a real numeric vector, got float64 of shape \(3, 2\)"),
    ("acc", ("--rpm-var", "two"), r"bad.mat: variable 'two' must be a real numeric vector"),
    ("acc", ("--rpm", "-5"), r"bad.mat: the speed must be a positive number of RPM, got -5.0"),
])
def test_bad_mat_input_is_a_one_line_error_and_writes_nothing(tmp_path, var, extra, message):
    out = tmp_path / "set"
    code, _, stderr = _import(out, "--unit", "g", "--role", "fit", *extra, file=_bad_mat(tmp_path),
                              var=var)
    assert code == 2 and len(stderr.strip().splitlines()) == 1
    assert re.search(message, stderr), stderr
    assert not out.exists()


def test_the_unit_and_the_rate_must_be_given(tmp_path, capsys):
    """Neither is in the file: leaving one out is argparse's usage error (exit 2)."""
    for missing in ("--unit", "--fs"):
        args = ["import-mat", NORMAL, "--var", "X097_DE_time", "--fs", "48000", "--unit", "g",
                "--rpm", "1797", "--config", CWRU, "--sensor", "DE accelerometer", "--role",
                "fit", "--out", tmp_path / "x"]
        i = args.index(missing)
        del args[i:i + 2]
        with pytest.raises(SystemExit) as stop:
            main([str(a) for a in args])
        assert stop.value.code == 2
        assert f"the following arguments are required: {missing}" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_a_set_of_other_records_or_a_repeated_id_is_refused_and_kept(tmp_path):
    """A vendor's or the rig's set with FRFs would be converted by the rewrite: refused,
    its files untouched; a second import of the same record: refused, the set as it was."""
    rig = tmp_path / "atlas_rig"
    shutil.copytree(ROOT / "data" / "atlas_rig", rig)
    before = {p.name: p.read_bytes() for p in rig.iterdir()}
    code, _, stderr = _import(rig, "--unit", "g", "--rpm", "1797", "--role", "fit")
    assert code == 2 and "holds records other than running time records" in stderr
    assert {p.name: p.read_bytes() for p in rig.iterdir()} == before
    path, _ = _small_mat(tmp_path)
    out = tmp_path / "small"
    assert _import(out, "--unit", "g", "--rpm", "1797", "--role", "fit", file=path,
                   var="acc")[0] == 0
    kept = (out / "manifest.toml").read_text()
    code, _, stderr = _import(out, "--unit", "g", "--rpm", "1797", "--role", "fit", file=path,
                              var="acc")
    assert code == 2 and "already has a record 'time/1797/DE accelerometer/small/acc'" in stderr
    assert (out / "manifest.toml").read_text() == kept


def test_a_sensor_the_config_lacks_is_named(tmp_path):
    code, _, stderr = _import(tmp_path / "x", "--unit", "g", "--rpm", "1797", "--role", "fit",
                              sensor="NDE accelerometer")
    assert code == 2 and "no sensor 'NDE accelerometer'; the config's [[sensors]]: " \
        "['DE accelerometer', 'FE accelerometer']" in stderr
