"""Config loader: unknown/missing keys, ranges, non-finite values, base configs."""

import math

import pytest

from motorjax import ConfigError, load_config


def _write(tmp_path, text, name="c.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def _with(config_path, tmp_path, replace_from, replace_to):
    text = config_path.read_text()
    assert replace_from in text
    return _write(tmp_path, text.replace(replace_from, replace_to, 1))


def test_default_config_loads(config_path):
    cfg = load_config(config_path)
    assert cfg.bearing.n_balls == 8 and cfg.housing.n_armatures == 12
    assert cfg.flywheel.mass_kg == pytest.approx(1.750)


def test_unknown_key_names_file_and_key(config_path, tmp_path):
    p = _with(config_path, tmp_path, "n_balls = 8", "n_balls = 8\nball_count = 8")
    with pytest.raises(ConfigError, match=r"c\.toml: unknown key 'bearing\.ball_count'"):
        load_config(p)


def test_missing_key(config_path, tmp_path):
    p = _with(config_path, tmp_path, "n_balls = 8", "")
    with pytest.raises(ConfigError, match=r"missing key 'bearing\.n_balls'"):
        load_config(p)


def test_negative_clearance(config_path, tmp_path):
    p = _with(config_path, tmp_path, "clearance_m = 18e-6", "clearance_m = -1e-6")
    with pytest.raises(ConfigError, match=r"'bearing\.clearance_m': expected a value >= 0"):
        load_config(p)


@pytest.mark.parametrize("angle", ["-0.1", "0.8"])
def test_contact_angle_outside_zero_to_quarter_pi(config_path, tmp_path, angle):
    p = _with(config_path, tmp_path, "contact_angle_rad = 0.3", f"contact_angle_rad = {angle}")
    with pytest.raises(ConfigError, match=r"bearing\.contact_angle_rad"):
        load_config(p)
    assert math.pi / 4 < 0.8


@pytest.mark.parametrize("value", ["nan", "inf"])
def test_non_finite_parameter(config_path, tmp_path, value):
    p = _with(config_path, tmp_path, "mass_kg = 0.75", f"mass_kg = {value}")
    with pytest.raises(ConfigError, match=r"'rotor\.mass_kg': expected a finite number"):
        load_config(p)


def test_wrong_type(config_path, tmp_path):
    p = _with(config_path, tmp_path, "n_balls = 8", 'n_balls = "eight"')
    with pytest.raises(ConfigError, match="expected an integer"):
        load_config(p)


def test_base_config_is_merged(config_path, tmp_path):
    p = _write(tmp_path, f'base = "{config_path}"\n[bearing]\nclearance_m = 1e-5\n')
    cfg = load_config(p)
    assert cfg.bearing.clearance_m == 1e-5 and cfg.bearing.n_balls == 8


def test_invalid_toml(tmp_path):
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config(_write(tmp_path, "[bearing\n"))


def test_a_switch_must_be_true_or_false(config_path, tmp_path):
    p = _with(config_path, tmp_path, "seat_compliance = true", 'seat_compliance = "yes"')
    with pytest.raises(ConfigError, match="flexbody.seat_compliance.*expected true or false"):
        load_config(p)
