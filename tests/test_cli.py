"""Command lines: bearing calculator, sweep: outputs and one-line errors."""

import json
import subprocess
import sys

import numpy as np
import pytest

from motorjax.cli import UsageError
from motorjax.sweep import parse_rpm_range


def _cli(*args):
    return subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True,
                          timeout=600)


def test_bearing_json(config_path, reference):
    r = _cli("motorjax.bearing", str(config_path), "--contact-angle", "0.2", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    for key in ("k_inner_N_per_m1.5", "k_outer_N_per_m1.5", "bpfo_hz", "bpfi_hz", "bsf_hz", "ftf_hz"):
        assert key in out
    assert out["bpfo_hz"] == pytest.approx(reference["bpfo"]["bpfo_hz"], rel=reference["bpfo"]["tolerance_rel"])
    assert out["k_inner_N_per_m1.5"] / 1e3**1.5 == pytest.approx(5.53e5, rel=0.005)


def test_bearing_table_and_bad_angle(config_path):
    r = _cli("motorjax.bearing", str(config_path))
    assert r.returncode == 0 and "BPFO" in r.stdout and "contact radius inner" in r.stdout
    bad = _cli("motorjax.bearing", str(config_path), "--contact-angle", "1.0")
    assert bad.returncode == 2 and bad.stderr.startswith("error: --contact-angle")
    assert "Traceback" not in bad.stderr


def test_bad_config_gives_one_line_error(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("[bearing]\nfoo = 1\n")
    r = _cli("motorjax.bearing", str(p))
    assert r.returncode == 2 and "unknown key 'bearing.foo'" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_rpm_range_includes_stop_and_single_speed():
    np.testing.assert_allclose(parse_rpm_range("6500:10000:50"), np.arange(6500, 10001, 50))
    assert parse_rpm_range("10000:10000:50").tolist() == [10000.0]


@pytest.mark.parametrize("text", ["6500:10000", "a:b:c", "0:100:10", "100:50:10", "100:200:0",
                                  "100:200:30"])
def test_malformed_rpm_range(text):
    with pytest.raises(UsageError, match="--rpm"):
        parse_rpm_range(text)


def test_sweep_command_writes_campbell(config_path, tmp_path):
    r = _cli("motorjax.sweep", str(config_path), "--rpm", "9000:10000:1000", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    data = np.load(tmp_path / "campbell.npz")
    assert data["rpm"].tolist() == [9000.0, 10000.0]
    assert data["amplitude_db"].shape == (2, data["freq_hz"].size)
    assert data["freq_hz"].max() <= 3200.0 and bool(data["ok"].all())
    assert (tmp_path / "campbell.png").stat().st_size > 10_000
    assert "2/2 speeds" in r.stdout


def test_sweep_malformed_range_exits_2(config_path, tmp_path):
    r = _cli("motorjax.sweep", str(config_path), "--rpm", "9000-10000", "--out", str(tmp_path))
    assert r.returncode == 2 and r.stderr.startswith("error: --rpm")
    assert not (tmp_path / "campbell.npz").exists()
