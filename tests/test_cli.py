"""Command lines: bearing calculator, sweep: outputs and one-line errors."""

import json
import subprocess
import sys

import numpy as np
import pytest

from helpers import run_cli
from motorjax.bearing.__main__ import main as bearing_main
from motorjax.cli import UsageError
from motorjax.sweep import main as sweep_main
from motorjax.sweep import parse_rpm_range


def _cli(*args):
    """A real ``python -m`` subprocess: what a user's shell sees."""
    return subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True,
                          timeout=600)


def test_bearing_json(config_path, reference):
    code, stdout, stderr = run_cli(bearing_main, config_path, "--contact-angle", "0.2", "--json")
    assert code == 0, stderr
    out = json.loads(stdout)
    for key in ("k_inner_N_per_m1.5", "k_outer_N_per_m1.5", "bpfo_hz", "bpfi_hz", "bsf_hz", "ftf_hz"):
        assert key in out
    assert out["bpfo_hz"] == pytest.approx(reference["bpfo"]["bpfo_hz"], rel=reference["bpfo"]["tolerance_rel"])
    assert out["k_inner_N_per_m1.5"] / 1e3**1.5 == pytest.approx(
        reference["hertz"]["k_inner_n_per_mm15"], rel=reference["hertz"]["tolerance_rel"])


def test_bearing_table_and_bad_angle(config_path):
    code, stdout, _ = run_cli(bearing_main, config_path)
    assert code == 0 and "BPFO" in stdout and "contact radius inner" in stdout
    code, _, stderr = run_cli(bearing_main, config_path, "--contact-angle", "1.0")
    assert code == 2 and stderr.startswith("error: --contact-angle")
    assert "Traceback" not in stderr


def test_bad_config_gives_one_line_error(tmp_path):
    """Through a real subprocess: one line on stderr, no traceback, exit status 2."""
    p = tmp_path / "bad.toml"
    p.write_text("[rotor]\nfoo = 1\n")
    r = _cli("motorjax.bearing", str(p))
    assert r.returncode == 2 and "bad.toml: missing key 'bearings'" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_only_input_errors_are_one_line_errors_a_fault_of_motorjax_keeps_its_traceback(capsys):
    """``motorjax.cli.run`` prints an InputError (and a file-system fault) as one line
    and returns 2; a plain ValueError or KeyError, a broken invariant inside motorjax,
    is not dressed up as the user's mistake: it propagates with its traceback."""
    from motorjax.cli import run
    from motorjax.errors import InputError

    def failing(exc):
        def main(argv):
            raise exc
        return main

    assert run(failing(InputError("data/x.uff: record 3: expected a spectrum"))) == 2
    assert capsys.readouterr().err == "error: data/x.uff: record 3: expected a spectrum\n"
    assert run(failing(FileNotFoundError(2, "No such file or directory", "a.toml"))) == 2
    assert capsys.readouterr().err == "error: a.toml: No such file or directory\n"
    for internal in (ValueError("shapes must be (n_nodes, 3, n_modes)"), KeyError("stage")):
        with pytest.raises(type(internal)):
            run(failing(internal))


def test_rpm_range_includes_stop_and_single_speed():
    np.testing.assert_allclose(parse_rpm_range("6500:10000:50"), np.arange(6500, 10001, 50))
    assert parse_rpm_range("10000:10000:50").tolist() == [10000.0]


@pytest.mark.parametrize("text", ["6500:10000", "a:b:c", "0:100:10", "100:50:10", "100:200:0",
                                  "100:200:30"])
def test_malformed_rpm_range(text):
    with pytest.raises(UsageError, match="--rpm"):
        parse_rpm_range(text)


def test_sweep_command_writes_campbell(config_path, tmp_path):
    code, stdout, stderr = run_cli(sweep_main, config_path, "--rpm", "9000:10000:1000",
                                   "--out", tmp_path)
    assert code == 0, stderr
    data = np.load(tmp_path / "campbell.npz")
    assert data["rpm"].tolist() == [9000.0, 10000.0]
    assert data["amplitude_db"].shape == (2, data["freq_hz"].size)
    assert data["freq_hz"].max() <= 3200.0 and bool(data["ok"].all())
    assert (tmp_path / "campbell.png").stat().st_size > 10_000
    assert "2/2 speeds" in stdout


def test_sweep_malformed_range_exits_2(config_path, tmp_path):
    code, _, stderr = run_cli(sweep_main, config_path, "--rpm", "9000-10000", "--out", tmp_path)
    assert code == 2 and stderr.startswith("error: --rpm")
    assert not (tmp_path / "campbell.npz").exists()
