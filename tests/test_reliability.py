"""Reliability: seeded subsets of every fault class of docs/reliability.md.

The benchmark (``bench/fuzz.py``) runs 1000 cases per reader; here a seeded few
hundred, so that a change breaking a class fails the suite. Each case must end one
of the right ways (motorjax.faults): read exactly as before, or a one-line error that
names file, record or line, and field (key, for configs).
"""

import subprocess
import sys
import tempfile
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from motorjax.faults import config as config_faults
from motorjax.faults import measurement_set as set_faults
from motorjax.io import MeasurementError, read_set
from motorjax.load import load_config

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "data" / "atlas_rig"
FIT_CONFIG = ROOT / "configs" / "atlas_fit.toml"


def test_damaged_measurement_sets_read_as_before_or_fail_with_one_line(tmp_path):
    """300 seeded cases over the shipped set, every mutation class drawn."""
    expected = {}
    for file in set_faults.data_files(SHIPPED):
        set_faults.base_case(SHIPPED, tmp_path / f"base-{file}", file)
        expected[file] = set_faults.fingerprint(read_set(tmp_path / f"base-{file}"))
    outcomes, mutations = Counter(), Counter()
    for seed in range(1000, 1300):
        folder = tmp_path / f"case-{seed}"
        case = set_faults.make_case(SHIPPED, folder, seed)
        file = next(f for f in expected if (folder / f).exists())
        outcome, message = set_faults.judge(folder, case, expected[file])
        assert outcome in set_faults.RIGHT, (case, outcome, message)
        outcomes[outcome] += 1
        mutations[case.mutation] += 1
    assert set(mutations) == set(set_faults.MUTATIONS)
    assert outcomes["error"] > 250


def test_the_check_command_exits_2_with_one_line_on_a_damaged_set(tmp_path):
    """The same judgement through a real ``python -m motorjax.io check`` process."""
    for seed in (3, 4, 5):
        folder = tmp_path / f"case-{seed}"
        case = set_faults.make_case(SHIPPED, folder, seed)
        run = subprocess.run([sys.executable, "-m", "motorjax.io", "check", str(folder)],
                             capture_output=True, text=True, cwd=ROOT)
        assert run.returncode == 2, (case, run.stderr)
        lines = run.stderr.strip().split("\n")
        assert len(lines) == 1 and lines[0].startswith("error: ") and case.file in lines[0]
        assert "Traceback" not in run.stderr


def _first_58(folder: Path, name: str) -> tuple[list[str], int]:
    lines = (folder / name).read_text().split("\n")
    return lines, next(i for i, ln in enumerate(lines) if ln.strip() == "58")


def test_a_shifted_abscissa_increment_is_an_error_not_another_grid(tmp_path):
    """Deleting the last exponent digit of record 7's abscissa_inc leaves a field that
    float() reads as 10× the increment; the layout check names the field instead."""
    set_faults.base_case(SHIPPED, tmp_path, "spectrum_motor.uff")
    lines, head = _first_58(tmp_path, "spectrum_motor.uff")
    rec7 = lines[head + 7]
    assert rec7[43:56].strip().endswith("e-01") or rec7[43:56].strip().endswith("e+00")
    lines[head + 7] = rec7[:55] + rec7[56:]
    (tmp_path / "spectrum_motor.uff").write_text("\n".join(lines))
    with pytest.raises(MeasurementError, match=r"spectrum_motor\.uff: dataset 58 #0 .*record 7 "
                                               r"field abscissa_inc"):
        read_set(tmp_path)


def test_node_coordinates_in_mm_are_converted_to_m(tmp_path):
    """A nodes file whose dataset 164 says mm holds coordinates in mm (SI = file / factor)."""
    set_faults.base_case(SHIPPED, tmp_path, "spectrum_motor.uff")
    before = read_set(tmp_path).nodes
    text = (tmp_path / "nodes.uff").read_text()
    lines = text.split("\n")
    for i, ln in enumerate(lines):
        if ln.strip() == "15":
            for k in range(i + 1, len(lines)):
                if lines[k].strip() == "-1":
                    break
                xyz = [float(lines[k][40 + 13 * j:53 + 13 * j]) * 1000.0 for j in range(3)]
                lines[k] = lines[k][:40] + "".join(f"{v:13.5E}" for v in xyz)
    text = "\n".join(lines).replace("1.0000000000000000D+00   1.0000000000000000D+00",
                                    "1.0000000000000000D+03   1.0000000000000000D+00", 1)
    (tmp_path / "nodes.uff").write_text(text)
    after = read_set(tmp_path).nodes
    for name, (num, xyz) in before.items():
        assert after[name][0] == num
        np.testing.assert_allclose(after[name][1], xyz, rtol=1e-5, atol=1e-12)


def test_damaged_configs_fail_with_one_line_naming_the_key():
    """300 seeded cases over configs/atlas_fit.toml and its base atlas.toml."""
    cfg = load_config(FIT_CONFIG)
    mutations = Counter()
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(2000, 2300):
            folder = Path(tmp) / "cases" / f"case-{seed}"
            case = config_faults.make_case(FIT_CONFIG, folder, seed, cfg)
            outcome, message = config_faults.judge(folder, FIT_CONFIG.name, case)
            assert outcome == "error", (case, outcome, message)
            mutations[case.mutation] += 1
    assert set(mutations) == set(config_faults.MUTATIONS)
