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
    assert [b.name for b in cfg.bearings] == ["KTA", "KT"]
    assert cfg.bearing("KT").n_balls == 8 and cfg.housing.n_armatures == 12
    assert cfg.flywheel.mass_kg == pytest.approx(1.750)


def test_unknown_key_names_file_and_key(config_path, tmp_path):
    p = _with(config_path, tmp_path, "n_balls = 8", "n_balls = 8\nball_count = 8")
    with pytest.raises(ConfigError, match=r"c\.toml: unknown key 'bearings\[0\]\.ball_count'"):
        load_config(p)


def test_missing_key(config_path, tmp_path):
    p = _with(config_path, tmp_path, "n_balls = 8", "")
    with pytest.raises(ConfigError, match=r"missing key 'bearings\[0\]\.n_balls'"):
        load_config(p)


def test_negative_clearance(config_path, tmp_path):
    p = _with(config_path, tmp_path, "clearance_m = 18e-6", "clearance_m = -1e-6")
    with pytest.raises(ConfigError, match=r"'bearings\[0\]\.clearance_m': expected a value >= 0"):
        load_config(p)


@pytest.mark.parametrize("angle", ["-0.1", "0.8"])
def test_contact_angle_outside_zero_to_quarter_pi(config_path, tmp_path, angle):
    p = _with(config_path, tmp_path, "contact_angle_rad = 0.3", f"contact_angle_rad = {angle}")
    with pytest.raises(ConfigError, match=r"bearings\[0\]\.contact_angle_rad"):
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
    """A [[bearings]] table of a base bearing's name changes that bearing's fields only."""
    p = _write(tmp_path, f'base = "{config_path}"\n[[bearings]]\nname = "KT"\n'
                         'clearance_m = 1e-5\n')
    cfg = load_config(p)
    assert cfg.bearing("KT").clearance_m == 1e-5 and cfg.bearing("KT").n_balls == 8
    assert cfg.bearing("KTA").clearance_m == 18e-6


@pytest.mark.parametrize("section,message", [
    ("[bearing]\nclearance_m = 1e-5\n", "key 'bearing': the one \\[bearing\\] table is gone: "
                                         "write one \\[\\[bearings\\]\\] table per position"),
    ("[shaft]\nbearing_kt_z_m = 0.08\n", "key 'shaft': the \\[shaft\\] table is gone: each "
                                          "\\[\\[bearings\\]\\] table gives its own z_m"),
])
def test_the_first_schemas_bearing_tables_are_refused(config_path, tmp_path, section, message):
    p = _write(tmp_path, f'base = "{config_path}"\n{section}')
    with pytest.raises(ConfigError, match=message):
        load_config(p)


def test_bearings_need_two_distinct_names(config_path, tmp_path):
    p = _write(tmp_path, f'base = "{config_path}"\n[[bearings]]\nname = "KT"\n'
                         '[[bearings]]\nname = "DE"\nz_m = 0.2\n')
    with pytest.raises(ConfigError, match=r"missing key 'bearings\[2\]\.inner_groove_radius_m'"):
        load_config(p)
    text = config_path.read_text().replace('name = "KTA"', 'name = "KT"', 1)
    with pytest.raises(ConfigError, match=r"key 'bearings': names \['KT', 'KT'\] must differ"):
        load_config(_write(tmp_path, text))


def test_an_effect_names_one_of_the_bearings(config_path, tmp_path):
    p = _write(tmp_path, f'base = "{config_path}"\n[effects.outer_race_defect]\n'
                         'depth_m = 1e-6\nbearing = "DE"\n')
    with pytest.raises(ConfigError, match=r"key 'effects\.outer_race_defect\.bearing': 'DE' "
                       r"names no bearing; expected one of \['KTA', 'KT', 'both'\]"):
        load_config(p)
    p = _write(tmp_path, f'base = "{config_path}"\n[effects.misalignment]\n'
                         'force_1x_n = 1.0\nbearing = "both"\n')
    with pytest.raises(ConfigError, match=r"expected one of \['KTA', 'KT'\]"):
        load_config(p)


def test_invalid_toml(tmp_path):
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config(_write(tmp_path, "[rotor\n"))


def test_a_switch_must_be_true_or_false(config_path, tmp_path):
    p = _with(config_path, tmp_path, "seat_compliance = true", 'seat_compliance = "yes"')
    with pytest.raises(ConfigError, match="flexbody.seat_compliance.*expected true or false"):
        load_config(p)
