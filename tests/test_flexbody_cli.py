"""The engineers' flexbody command and the shipped reduced housing models."""

import json
import re

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from helpers import run_cli
from motorjax import load_config
from motorjax.flexbody.housing import load_part
from motorjax.flexbody.fe import HousingGeometry, assemble, material_table
from motorjax.flexbody.reduce import bind_lattice_dofs, constrained_matrices, interface_nodes, \
    natural_frequencies_full


def _cli(*args):
    """``python -m motorjax.flexbody ARGS``, in-process: (exit code, stdout, stderr)."""
    from motorjax.flexbody.__main__ import main
    return run_cli(main, *args)


def test_json_frequencies_of_the_stator(config_path):
    code, stdout, stderr = _cli(config_path, "--part", "stator", "--json")
    assert code == 0, stderr
    out = json.loads(stdout)
    from motorjax import load_config
    n_modes = load_config(config_path).flexbody.n_modes          # the config's elastic modes
    assert out["part"] == "stator" and len(out["frequencies_hz"]) == n_modes
    assert all(a <= b for a, b in zip(out["frequencies_hz"], out["frequencies_hz"][1:]))


def test_frf_plot_and_unknown_node(config_path, tmp_path):
    png = tmp_path / "frf.png"
    code, _, stderr = _cli(config_path, "--part", "stator", "--frf", "accelerometer:y",
                           "armature 3:x", "--out", png)
    assert code == 0, stderr
    assert png.stat().st_size > 10_000
    code, _, stderr = _cli(config_path, "--part", "stator", "--frf", "nowhere:y", "armature 3:x",
                           "--out", png)
    assert code == 2 and "unknown node 'nowhere'" in stderr


def test_energy_shares_are_the_stator_modes_modulus_sensitivities(config_path, capsys):
    """``--energy``: each mode's strain energy share of a material equals 2 ∂ln f/∂ln E_m
    (Rayleigh quotient; here against the eigen-derivative, an independent route; exact,
    1e-8 allows the eigen-solver's rounding, 1e-11 measured). In-plane motion does not
    strain the stack's transverse shear (ε_xz = ε_yz = 0); the out-of-plane mode is the one
    that G_t moved from 1956 to 1657 Hz (docs/theory/flexbody.md), ½ s ln(43.2/76.2) = ln(1657/1956) needs
    a share s of about 0.6."""
    from motorjax.flexbody.__main__ import main

    assert main([str(config_path), "--part", "stator", "--energy", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    strain = np.array(out["strain_energy_share"])
    kinetic = np.array(out["kinetic_energy_share"])
    np.testing.assert_allclose(strain.sum(axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(kinetic.sum(axis=1), 1.0, atol=1e-12)
    shear = out["materials"].index("lamination shear")
    assert np.all(kinetic[:, shear] == 0.0)                 # a stiffness without mass
    _, body, e, rho = load_part(load_config(config_path), "stator")
    n = 6
    log_f = lambda log_e: jnp.log(body.natural_frequencies_hz(jnp.exp(log_e), rho, n))  # noqa: E731
    sensitivity = np.asarray(jax.jacfwd(log_f)(jnp.log(e)))
    np.testing.assert_allclose(strain[:n], 2 * sensitivity, atol=1e-8)
    f = np.array(out["frequencies_hz"])
    in_plane = [int(np.argmin(abs(f - x))) for x in (986.0, 1516.0, 3133.0)]
    out_of_plane = int(np.argmin(abs(f - 1657.0)))
    assert np.all(strain[in_plane, shear] < 0.02)
    assert 0.4 < strain[out_of_plane, shear] < 0.8
    assert main([str(config_path), "--part", "stator", "--energy"]) == 0
    table = capsys.readouterr().out.splitlines()
    assert table[0] == "stator: strain energy share [%] by material"
    assert len(table) == 2 * (2 + f.size) and "lamination shear" in table[1]


def test_modulus_outside_the_declared_range_is_an_error(config_path, tmp_path):
    text, n = re.subn(r"(?m)^armature_modulus_pa = \S+", "armature_modulus_pa = 900e9",
                      config_path.read_text(), count=1)     # the [flexbody] value
    assert n == 1
    cfg_path = tmp_path / "c.toml"
    cfg_path.write_text(text.replace('"../data/housing"', f'"{config_path.parent.parent / "data" / "housing"}"'))
    code, _, stderr = _cli(cfg_path, "--part", "stator")
    assert code == 2 and "outside the declared range" in stderr


@pytest.mark.slow
@pytest.mark.parametrize("part", ["KT", "KTA", "stator", "assembly", "housing"])
def test_shipped_reduced_part_matches_full_fe(config_path, part):
    """Elastic modes below 3.5 kHz at the config's moduli: reduced within 0.5 % of full FE
    (scipy eigsh), free-free with empty bores as hammer-tested; the motor's housing with
    the same RBE2 seats on both sides."""
    _, body, e, rho = load_part(load_config(config_path), part)
    red, full = reduced_and_full_hz(part, body, e, rho, 26)
    band = full < 3500.0
    assert band.sum() >= 1
    np.testing.assert_allclose(red[band], full[band], rtol=0.005)


def reduced_and_full_hz(part: str, body, e, rho, n: int):
    """(reduced, full FE) elastic natural frequencies [Hz] of a built-in part at the
    moduli ``e`` and densities ``rho`` (the first ``n`` modes, rigid ones dropped)."""
    g = HousingGeometry()
    fe = assemble(g, part)
    mats = material_table(dict(zip(body.materials, e)), dict(zip(body.materials, rho)))
    k, m = constrained_matrices(fe, bind_lattice_dofs(fe, g, interface_nodes(g, part)), mats)
    full = natural_frequencies_full(k, m, n)[6:]
    return np.asarray(body.natural_frequencies_hz(e, rho, full.size)), full


@pytest.mark.slow
def test_stator_calibration_reproduces_table_4_4(config_path, reference):
    """The armature and lamination moduli identified from the stator's measured in-plane
    modes alone, the stack's transverse shear modulus from the out-of-plane mode (the
    thesis' FE value, 1657 Hz: not measurable), starting from the reduction's nominal
    100 GPa / 200 GPa / isotropic 76.9 GPa."""
    from motorjax.flexbody.calibration import calibrate_part

    cfg = load_config(config_path)
    reduced, body, e, rho = load_part(cfg, "stator")
    start = jnp.array([reduced.nominal_modulus[m] for m in body.materials])
    modal = reference["modal"]
    cal = calibrate_part(body, start, rho, "stator", modal["stator_measured_hz"],
                         modal["stator_out_of_plane_hz"])
    assert cal.converged
    tol = 100 * modal["component_tolerance_rel"]
    measured = np.asarray(cal.sources) == "measured"
    assert measured.sum() == 3
    assert np.all(np.abs(cal.error_percent[measured]) <= tol), cal.table()
    # the out-of-plane stator mode near 1.6-1.7 kHz (Table 4.4's FE value, 1657 Hz)
    assert 1600.0 <= cal.model_hz_after[~measured][0] <= 1700.0, cal.table()
    for m in ("armature", "lamination shear"):
        lo, hi = reduced.modulus_range[m]
        assert lo < cal.modulus[m] < hi
    # the shipped config carries these calibrated moduli
    assert cfg.flexbody.armature_modulus_pa == pytest.approx(cal.modulus["armature"], rel=1e-3)
    assert cfg.flexbody.steel_modulus_pa == pytest.approx(cal.modulus["steel"], rel=1e-3)
    assert cfg.flexbody.lamination_shear_modulus_pa == pytest.approx(
        cal.modulus["lamination shear"], rel=1e-3)


def test_calibration_command_json(config_path):
    from motorjax.flexbody.calibrate import main
    code, stdout, stderr = run_cli(main, config_path, "--part", "stator", "--json")
    assert code == 0, stderr
    out = json.loads(stdout)
    assert out["converged"] and max(abs(x) for x in out["error_percent"]) <= 2.0


@pytest.mark.parametrize("item, message", [
    ("screws=150e9,230e9", r"no material 'screws' in the built-in housing"),
    ("screw=150e9", r"expected MATERIAL=LO,HI in Pa"),
    ("screw=220e9,230e9", r"expected 0 < LO <= the nominal 2.1e\+11 Pa <= HI")])
def test_a_bad_build_range_is_a_one_line_error(config_path, tmp_path, item, message):
    from motorjax.flexbody.build import main

    code, _, stderr = run_cli(main, "--config", config_path, "--out", tmp_path, "--parts",
                              "KT", "--range", item)
    assert code == 2 and len(stderr.strip().splitlines()) == 1
    assert re.search(message, stderr), stderr
    assert not list(tmp_path.iterdir())                     # nothing built


@pytest.mark.slow
@pytest.mark.parametrize("part", ["assembly", "housing"])
def test_the_truths_reduction_follows_full_fe_over_the_screws_range(config_path, part):
    """data/housing_truth (bench/fit_recovery.py's truths): the assembly and the housing
    enriched over the screws' modulus as well, over the parameter's declared range of
    150-230 GPa. At its lower end, the farther from the nominal 210 GPa, the elastic
    modes below 3.5 kHz are within the build's 0.5 % of full FE, as the shipped
    reduction's are at the nominal (both ends measured: docs/theory/rig.md)."""
    import dataclasses

    from motorjax.parameters import PARAMETERS

    cfg = load_config(config_path)
    screw = PARAMETERS["screw_modulus_pa"]
    at = dataclasses.replace(cfg, flexbody=dataclasses.replace(
        cfg.flexbody, screw_modulus_pa=screw.lo,
        reduced_model_dir=str(config_path.parent.parent / "data" / "housing_truth")))
    reduced, body, e, rho = load_part(at, part)
    assert tuple(reduced.modulus_range["screw"]) == (screw.lo, screw.hi)
    red, full = reduced_and_full_hz(part, body, e, rho, 16)
    band = full < 3500.0
    assert band.sum() >= 6
    np.testing.assert_allclose(red[band], full[band], rtol=0.005)
