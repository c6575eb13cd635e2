"""fit.json's inputs, and ``python -m motorjax.diagnose --fit DIR`` refusing a fit of other
inputs (motorjax.fit.inputs). A diagnosis that takes up a fit runs end to end in
tests/test_cwru_motor.py (slow tier)."""

import dataclasses
import json
import re

import pytest

from helpers import run_cli
from motorjax import load_config
from motorjax.fit.inputs import config_digest, data_digest, input_digests
from motorjax.io import read_set

SHIPPED = "data/atlas_rig"


@pytest.fixture(scope="module")
def shipped(config_path):
    """(the main job's config path, its config, the shipped measurement set)."""
    path = config_path.parent / "atlas_fit.toml"
    return path, load_config(path), read_set(config_path.parent.parent / SHIPPED)


def test_the_digests_follow_the_inputs_not_the_reading(shipped, config_path, tmp_path):
    path, cfg, data = shipped
    assert input_digests(load_config(path), read_set(config_path.parent.parent / SHIPPED)) \
        == input_digests(cfg, data)
    assert config_digest(load_config(config_path)) != config_digest(cfg)
    moved = dataclasses.replace(data, records=data.records[1:])
    assert data_digest(moved) != data_digest(data)
    other = tmp_path / "c.toml"
    other.write_text(f'base = "{path}"\n[fit]\nmax_iterations = 3\n')
    assert config_digest(load_config(other)) != config_digest(cfg)


def _diagnose(*args):
    from motorjax.diagnose.__main__ import main
    return run_cli(main, *args)


def _fit_json(folder, inputs):
    folder.mkdir()
    (folder / "fit.json").write_text(json.dumps(
        {"parameters": {}, "stages": [], **({} if inputs is None else {"inputs": inputs})}))
    return folder


@pytest.mark.parametrize("inputs, message", [
    (None, r"fit\.json: no 'inputs' field"),
    ("config", r"fit\.json: fitted to another config than the config .*atlas_fit\.toml"),
    ("data", r"fit\.json: fitted to another data than the measurement set atlas_rig")])
def test_a_fit_of_other_inputs_is_refused_before_any_output(shipped, tmp_path, inputs, message):
    path, cfg, data = shipped
    own = input_digests(cfg, data)
    given = None if inputs is None else {**own, inputs: "0" * 64}
    fit_dir = _fit_json(tmp_path / "fit", given)
    code, _, stderr = _diagnose(path, "--fit", fit_dir, "--out", tmp_path / "out")
    assert code == 2 and len(stderr.strip().splitlines()) == 1
    assert re.search(message, stderr), stderr
    assert not (tmp_path / "out").exists()


def test_fit_and_resume_together_or_a_used_folder_are_refused(shipped, tmp_path):
    path, cfg, data = shipped
    fit_dir = _fit_json(tmp_path / "fit", input_digests(cfg, data))
    code, _, stderr = _diagnose(path, "--fit", fit_dir, "--resume", "--out", tmp_path / "o")
    assert code == 2 and "--fit with --resume" in stderr
    used = tmp_path / "used"
    used.mkdir()
    (used / ".diagnose_state.json").write_text("{}")
    code, _, stderr = _diagnose(path, "--fit", fit_dir, "--out", used)
    assert code == 2 and "holds an earlier diagnosis' state" in stderr
    code, _, stderr = _diagnose(path, "--fit", tmp_path / "none", "--out", tmp_path / "o2")
    assert code == 2 and "fit.json: not found" in stderr
