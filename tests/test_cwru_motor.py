"""The second motor, the CWRU test motor (configs/cwru/): described by its config alone,
and built, measured, fitted and diagnosed with the Atlas' own commands.

Fast tests: what the config derives (parameters, stages, hammer tests, sensors) and the
one-line errors of malformed descriptions. Slow tests: the command chain on the shipped
reduced frame (data/cwru_housing/frame.npz, made by the first two commands of
configs/cwru/cwru.toml's header)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from motorjax import ConfigError, load_config
from motorjax.assemble import motor_from_config
from motorjax.diagnose.attribute import fitting_stage
from motorjax.errors import InputError
from motorjax.fit.job import stages
from motorjax.flexbody.housing import hammer_parts, housing_modes_from
from motorjax.parameters import parameter_table
from motorjax.rig import hammer_tests

ROOT = Path(__file__).resolve().parents[1]
CWRU = ROOT / "configs" / "cwru" / "cwru.toml"
TRUTH = ROOT / "configs" / "cwru" / "cwru_truth.toml"


def _derived(tmp_path, text: str) -> Path:
    """A config over the CWRU motor with ``text`` merged in."""
    p = tmp_path / "c.toml"
    p.write_text(f'base = "{CWRU}"\n{text}')
    return p


def test_the_parameters_follow_the_config():
    cfg = load_config(CWRU)
    own = [n for n, p in parameter_table(cfg).items() if p.effect is None]
    assert own == ["housing.frame.shell.modulus_pa", "housing.frame.core.modulus_pa",
                   "housing.frame.shields.modulus_pa", "damping_ratio", "unbalance_kg_m",
                   "unbalance_phase_rad", "radial_2fs_n", "slot_28x_n", "clearance_m"]
    shell = parameter_table(cfg)["housing.frame.shell.modulus_pa"]
    assert (shell.lo, shell.hi, shell.materials) == (150e9, 230e9, ("shell",))


def test_the_motor_is_its_config():
    """Other bearings at each end, other EM orders, two accelerometers, the mesh housing."""
    cfg = load_config(CWRU)
    model = motor_from_config(cfg)
    assert model.bearing_names == ("FE", "DE")
    assert [b.n_balls for b in model.bearings] == [8, 9]
    assert model.sensor_names == ("DE accelerometer", "FE accelerometer")
    np.testing.assert_allclose(np.asarray(model.sensor_directions), [[0, 1, 0], [0, 1, 0]],
                               atol=1e-12)                     # radial at 12 o'clock
    assert model.excitation.names == ("radial_2fs", "slot_28x")
    assert len(model.armature_nodes) == 12
    assert hammer_parts(cfg) == ("frame",) and housing_modes_from(cfg) == "frame"
    assert [s.name for s in stages(cfg)] == ["components", "running"]
    assert stages(cfg)[0].parts == ("frame",)
    assert fitting_stage("sensor_mass", cfg) == "components"
    with pytest.raises(InputError, match=r"cwru.toml: effect joint_compliance is fitted in "
                                         r"the assembly stage"):
        fitting_stage("joint_compliance", cfg)


def test_the_hammer_tests_follow_the_sensors():
    cfg = load_config(CWRU)
    model = motor_from_config(cfg)
    where = dict(zip(model.housing.node_names, np.zeros((len(model.housing.node_names), 3))))
    where.update({"DE accelerometer": np.array([0.0, 0.0825, 0.19]),
                  "FE accelerometer": np.array([0.0, 0.0825, 0.01])})
    assert hammer_tests(cfg, where) == (
        ("frame", "DE accelerometer:y", "DE accelerometer:y", "fit"),
        ("frame", "FE accelerometer:y", "FE accelerometer:y", "fit"),
        ("frame", "FE accelerometer:y", "DE accelerometer:y", "fit"),
        ("frame", "DE accelerometer:y", "armature 0:x", "heldout"))


def test_the_monitored_bearing_gives_the_defect_lines_and_the_effects_bearing(tmp_path):
    """The DE 6205's lines: BPFO = N f (1 − d/D cos α)/2 = 3.5848 f for 9 balls of
    0.3126 in on a 1.537 in pitch at α = 0 (the CWRU site's 3.5848 × shaft speed);
    monitoring the FE 6203 (8 balls, 0.2656 in on 1.122 in) moves them to 3.0530 f. The
    model takes the cage ratio from its contact circles (groove radii, 4 µm clearance),
    not the nominal pitch circle: within 0.1 %, a tenth of the few tenths of a per cent
    that the measured CWRU lines sit off these nominal values."""
    from motorjax.fit.job import defect_lines
    from motorjax.effects import with_effect
    from motorjax.fit.model import FitModel

    rec = type("Rec", (), {"rpm": 1797.0})
    for text, bearing, bpfo in (("", "DE", 3.5848), ('[measurement]\nmonitored_bearing = "FE"\n',
                                                     "FE", 3.0530)):
        cfg = load_config(_derived(tmp_path, text))
        assert cfg.bearings[cfg.monitored_index].name == bearing
        lines = defect_lines(rec, FitModel.from_config(cfg))
        assert lines["BPFO 1"] / (1797.0 / 60.0) == pytest.approx(bpfo, rel=1e-3)
        effect = with_effect(cfg, "outer_race_defect", depth_m=1e-6).effects
        assert effect["outer_race_defect"].bearing == bearing


def test_a_channel_reads_its_own_sensor():
    model = motor_from_config(load_config(CWRU))
    fe = model.with_channel("FE accelerometer")
    assert fe.accelerometer_node == model.sensor_nodes[1] != model.accelerometer_node
    with pytest.raises(Exception, match="no sensor 'top'"):
        model.with_channel("top")


@pytest.mark.parametrize("text, message", [
    ('[[sensors]]\nname = "NDE accelerometer"\ndirection = "y"\n',
     r"sensors\[2\] 'NDE accelerometer' is on no housing node"),
    ('[fit]\nfree = ["kt_modulus_pa"]\n',
     r"key 'fit.free': 'kt_modulus_pa' is no parameter of this motor; its own: "
     r"\['clearance_m', 'damping_ratio', 'housing.frame.core.modulus_pa'"),
    ('[[bearings]]\nname = "DE"\nz_m = 0.150\n',
     r"bearings\[1\]\.z_m = 0.15 m but the housing's DE seat is at z = 0.197 m"),
    ('[measurement]\nmonitored_bearing = "NDE"\n',
     r"key 'measurement.monitored_bearing': expected one of the \[\[bearings\]\] names "
     r"\['FE', 'DE'\], got 'NDE'"),
])
def test_malformed_descriptions_give_one_line_errors(tmp_path, text, message):
    p = _derived(tmp_path, text)
    with pytest.raises(ConfigError, match=message) as err:
        motor_from_config(load_config(p))
    assert "\n" not in str(err.value)


def _part(name: str) -> dict:
    return {"name": name, "mesh_file": "frame.msh",
            "materials": [{"name": "steel", "modulus_pa": 2e11, "poisson_ratio": 0.3}],
            "interfaces": [{"name": "DE seat", "kind": "ring"}]}


@pytest.mark.parametrize("parts, message", [
    ([_part("housing")], r"key 'housing.parts\[0\].name': 'housing' is reserved"),
    ([_part("frame"), _part("shields")], r"a mesh housing is one part .*\['frame', 'shields'\]"),
])
def test_a_mesh_housing_is_one_part_of_a_name_of_its_own(parts, message):
    from motorjax.config import mesh_housing_from_table

    table = {"model": "mesh", "suspension_hz": 5.0, "suspension_damping_ratio": 0.05,
             "parts": parts}
    with pytest.raises(ConfigError, match=message):
        mesh_housing_from_table(table, "m.toml")


def test_the_old_accelerometer_key_is_refused(tmp_path):
    atlas = ROOT / "configs" / "atlas.toml"
    p = tmp_path / "c.toml"
    p.write_text(f'base = "{atlas}"\n[housing]\naccelerometer_direction = "radial"\n')
    with pytest.raises(ConfigError, match=r"key 'housing.accelerometer_direction': the "
                                          r"accelerometer is a \[\[sensors\]\] table"):
        load_config(p)


def _run(*args, timeout=1200):
    run = subprocess.run([sys.executable, *map(str, args)], capture_output=True, text=True,
                         timeout=timeout, cwd=ROOT)
    assert run.returncode == 0, run.stderr[-2000:]
    return run


LONG = pytest.mark.skipif(not os.environ.get("MOTORJAX_LONG"), reason=(
    "the fit and diagnosis commands take 404 s on one core (2026-12-25), and the "
    "fresh-clone suite without them already takes 22:34 of CI's 25 minutes; 0.25-s "
    "records, which would halve them, leave no line for the 2X sideband search. "
    "MOTORJAX_LONG=1 runs them"))

SHORT = "[simulation]\nsettle_s = 0.1\nramp_s = 0.1\nrecord_s = 0.5\n"
"""The chain at test size: 0.5-s records (a 2 Hz grid) after a 0.1-s ramp and 0.1 s of
settling, the model with 12 elastic modes and the truth with 30; the configs' own sizes
are the documented run (docs/results/cwru-motor.md)."""


@pytest.fixture(scope="module")
def chain(tmp_path_factory):
    """(model config, truth config, the rig's measurement set) at test size."""
    d = tmp_path_factory.mktemp("cwru")
    model, truth = d / "model.toml", d / "truth.toml"
    model.write_text(f'base = "{CWRU}"\n{SHORT}[flexbody]\nn_modes = 12\n')
    truth.write_text(f'base = "{TRUTH}"\n{SHORT}[flexbody]\nn_modes = 30\n')
    _run("-m", "motorjax.rig", truth, "--out", d / "rig")
    return model, truth, d / "rig"


@pytest.mark.slow
def test_the_rig_measures_each_sensor(chain):
    from motorjax.io import read_set

    data = read_set(chain[2])
    assert data.name == "truth_rig"
    spectra = sorted((r.id, r.response, r.role) for r in data.records if r.kind == "spectrum")
    assert spectra == [
        ("spectrum/1772/DE accelerometer", ("DE accelerometer", "y"), "heldout"),
        ("spectrum/1772/FE accelerometer", ("FE accelerometer", "y"), "heldout"),
        ("spectrum/1797/DE accelerometer", ("DE accelerometer", "y"), "fit"),
        ("spectrum/1797/FE accelerometer", ("FE accelerometer", "y"), "fit")]
    frf = next(r for r in data.records if r.kind == "frf")
    assert frf.part == "frame" and frf.x[-1] == pytest.approx(6400.0)


@pytest.fixture(scope="module")
def fitted(chain):
    model, _, rig = chain
    out = rig.parent / "fit"
    _run("-m", "motorjax.fit", model, "--data", rig, "--out", out)
    return json.loads((out / "fit.json").read_text()), out


@pytest.mark.slow
@LONG
def test_the_fit_recovers_the_frame_and_shows_the_running_gap(fitted, chain):
    """The frame's moduli within 3 of their reported std of the truth's (a 99.7 %
    interval; the truth has 30 modes against 12, 20 % damping scatter and a stack
    modulus 4 % off that the fit never touches). The running data carry the outer-race
    defect the model lacks: the fit leaves the order lines more than 3 dB rms off (the
    ±1 dB weight of a line level, three times), which the diagnosis takes up."""
    fit, out = fitted
    truth = load_config(chain[1])
    modulus = {m.name: m.modulus_pa for m in truth.housing.part.materials}
    for material in ("shell", "shields"):
        p = fit["parameters"][f"housing.frame.{material}.modulus_pa"]
        assert abs(p["value"] - modulus[material]) < 3 * p["std"], (material, p)
    for sensor in ("DE", "FE"):
        gap = fit["metrics"][f"fit 1797 RPM {sensor} accelerometer: order level rms error dB"]
        assert gap["after"] > 3.0
    assert {"report.md", "fit.json", "frf_overlay.png", "spectrum_overlay.png"} <= \
        {f.name for f in out.iterdir()}


@pytest.fixture(scope="module")
def diagnosed(fitted, chain):
    """``python -m motorjax.diagnose --fit`` on the same data with the outer-race defect
    among the candidates: the fit test's job is its base fit (the same config and data,
    which the command checks by fit.json's inputs)."""
    _, fit_dir = fitted
    model, _, rig = chain
    out = rig.parent / "diagnose"
    _run("-m", "motorjax.diagnose", model, "--data", rig, "--out", out, "--fit", fit_dir,
         "--candidates", "outer_race_defect", "--steps", "1")
    return json.loads((out / "diagnosis.json").read_text())


@pytest.mark.slow
@LONG
def test_the_diagnosis_places_the_gap_at_the_defect_lines(diagnosed):
    """The gap is real (no verdict "none"), and the drive-end bearing's defect lines are
    among its features: the truth's outer-race bump puts lines at k·BPFO that the
    healthy model lacks, more than 10 dB over the model's (ten times the ±1 dB weight of
    a line level)."""
    d = diagnosed
    assert d["verdict"] != "none"
    # judged against the base point (decision 0004): the fit's running stage
    # re-minimised on these features, the defect lines among them
    moved = d["base_point"]
    assert moved["stage"] == "running" and moved["cost"] < moved["cost_at_fit"]
    assert d["gap"]["stage_costs"]["running"] == pytest.approx(moved["cost"], rel=1e-9)
    defect = [f for f in d["localization"] if f["feature"].startswith(("BPFO", "BPFI"))
              and f["role"] == "fit"]
    assert defect and max(abs(f["gap"]) for f in defect) > 10.0


@pytest.mark.slow
@LONG
def test_the_diagnosis_names_the_withheld_defect_at_its_depth(diagnosed):
    """The verdict is the truth's outer-race defect, and its fitted depth is the truth's
    2 µm rung of the bump's ladder (0.25, 1, 2, 5 µm), not a neighbour's: it lies between
    the geometric midpoints √(1·2) = 1.41 µm and √(2·5) = 3.16 µm. The running cost along
    the depth is rugged at the base point (+67 at 20 nm, +1008 at 0.2 µm, −1950 at 2 µm;
    docs/results/cwru-motor.md), so the ladder, not the score test, finds it."""
    assert diagnosed["verdict"] == "outer_race_defect"
    named = next(r for r in diagnosed["ranking"] if r["effect"] == "outer_race_defect")
    depth = named["parameters"]["outer_race_defect.depth_m"]
    assert 1.41e-6 < depth < 3.16e-6, depth
