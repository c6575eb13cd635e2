"""The main job (README's first command) on the default rig data: what it recovers.

The rig's truth is the default motor plus compliant joints, lamination damping and a
5 g sensor, with every housing mode below 55 kHz, scattered modal damping and EM forces,
nuisance parameters off their nominal values and a finer step (docs/theory/rig.md). The main job's
model class (configs/atlas_fit.toml) has those effects, with the sensor mass known and
the other two free, each paired mode's damping from the test (``damping = "per_mode"``)
and the part masses free about their weighing, so every fitted parameter exists in the
truth. Tolerances: moduli
3 % (a natural frequency ∝ √E, so 3 % in E is 1.5 % in f, inside the 2 % a component
mode may miss, data/atlas_reference.toml); unbalance 5 % (0.4 dB in the 1X line it
sets, within the 1 dB level weight of the running residual,
motorjax.fit.job.LEVEL_SIGMA_DB); EM amplitudes 10 %, which the data do not determine
when the truth's phases are its own (the test below); damping 20 % (the project's requirement for
modal damping, the least repeatable modal parameter; not derived); 1X 0.31 dB (the
thesis' own model reached 0.31 dB).
The effect parameters get tolerances derived from those: see the tests."""

import contextlib
import io
import json
from pathlib import Path

import pytest

from motorjax.cli import run
from motorjax.fit.__main__ import main as fit_main

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parent.parent
TRUTH = {"armature_modulus_pa": 6.420942e9, "steel_modulus_pa": 1.982036e11,
         "kt_modulus_pa": 5.028230e10, "kt_skirt_modulus_pa": 3.943729e9,
         "kta_modulus_pa": 1.962529e10, "kta_skirt_modulus_pa": 2.063946e10,
         "unbalance_kg_m": 2.0e-4 * 0.065, "damping_ratio": None,   # see the truth fixture
         "tangential_6x_n": 2.0, "tangential_12x_n": 1.0, "tangential_18x_n": 0.5,
         "radial_8x_n": 3.0, "radial_16x_n": 1.0}                   # configs/atlas_truth.toml
SHEAR_TRUTH = 4.489e10       # Pa, configs/atlas_truth.toml: +4 % from the calibrated start
DENSITY_TRUTH = {"kt_density_scale": 1.01, "kta_density_scale": 0.99,
                 "stator_density_scale": 1.01}                      # configs/atlas_truth.toml


@pytest.fixture(scope="module")
def truth():
    from motorjax import load_config
    from motorjax.rig import mean_damping

    # the mean of the truth's scattered ζ over the modes the FRF stages see
    return {**TRUTH, "damping_ratio": mean_damping(load_config(ROOT / "configs" /
                                                               "atlas_truth.toml"))}


TOLERANCE = {**{k: 0.03 for k in TRUTH if k.endswith("modulus_pa")}, "unbalance_kg_m": 0.05,
             "damping_ratio": 0.20,
             **{k: 0.10 for k in TRUTH if k.startswith(("tangential", "radial"))}}


@pytest.fixture(scope="module")
def job(tmp_path_factory):
    """The main job, run in-process through its command line (exit status 0: converged)."""
    out = tmp_path_factory.mktemp("fit")
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = run(fit_main, [str(ROOT / "configs" / "atlas_fit.toml"), "--out", str(out)])
    assert code == 0, stderr.getvalue()
    return out, json.loads((out / "fit.json").read_text()), stdout.getvalue()


def test_outputs_follow_the_contract(job):
    out, res, r = job
    assert {"parameters", "metrics", "converged", "iterations", "seconds"} <= set(res)
    for p in res["parameters"].values():
        assert {"value", "unit", "initial", "std"} <= set(p)
    for m in res["metrics"].values():
        assert set(m) == {"before", "after"}
    for name in ("report.md", "frf_overlay.png", "spectrum_overlay.png"):
        assert (out / name).stat().st_size > 0
    assert not (out / ".checkpoint.json").exists()
    assert "iteration" in r
    assert res["converged"] is True and all(s["converged"] for s in res["stages"])
    assert not any(s["at_bound"] for s in res["stages"])


def test_every_frf_stage_ends_within_its_error_budget_and_not_below_its_noise(job):
    """½‖r‖² of the standardised FRF residuals lies between what the records' noise alone
    gives a perfect model (``noise_only_level``: ½ Σ σ_random²/σ², the lines' H1 random
    error against their full σ) and the job's limit, 2 × m/2 (motorjax.fit.job.
    NOISE_RATIO_LIMIT; σ holds the 0.43 dB model-error floor too, so a model that fits
    better than the floor ends below m/2)."""
    for s in job[1]["stages"]:
        if s["stage"] != "running":
            assert s["noise_only_level"] <= s["cost_after"] <= 2.0 * s["noise_level"], s["stage"]


JOINT_TRUTH = 2e-13                       # m³/N, configs/atlas_truth.toml, both covers
LOSS_FACTOR_TRUTH = 0.05                  # configs/atlas_truth.toml


@pytest.mark.parametrize("cover", ["kt", "kta"])
def test_joint_compliances_are_recovered_within_25_percent(job, cover):
    """Issue 39's tolerance for a joint: with each paired mode's damping from the test,
    the compliances no longer take up peak heights a single ζ cannot match (single ζ:
    KT at its null, KTA +111 %)."""
    name = f"joint_compliance.{cover}_compliance_m3_per_n"
    p = job[1]["parameters"][name]
    assert abs(p["initial"] / JOINT_TRUTH - 1) > 0.25            # started 30 % away
    assert p["value"] == pytest.approx(JOINT_TRUTH, rel=0.25)


def test_no_report_line_claims_an_effect_absent_without_the_evidence(job):
    """"The data prefer the effect absent" only with a likelihood-ratio test behind it
    (motorjax.fit.job.null_evidence); on the shipped data no effect field ends at its
    null at all."""
    out, res, _ = job
    assert not any(s["at_null"] for s in res["stages"])
    assert "prefer the effect absent" not in (out / "report.md").read_text()


def test_the_assembly_cross_frf_ends_within_1_db(job):
    """Issue 39's target for the cross FRF KT hammer:z → accelerometer:y (the fit's own
    weighted dB rms, motorjax.fit.features.frf_rms_db); its records' noise alone reads
    0.55 dB of it (fit.json's noise_floor)."""
    key = "fit FRF rms dB: frf/assembly/accelerometer:y/KT hammer:z"
    assert job[1]["metrics"][key]["after"] <= 1.0
    assert job[1]["noise_floor"]["frf/assembly/accelerometer:y/KT hammer:z"] < 1.0


def test_each_paired_mode_takes_its_measured_damping_and_the_report_tables_them(job):
    """Every structure's measured modes are paired (frequency rule: one or two response
    points), within 3 %, the assembly's carried to the motor's housing by MAC ≥ 0.9;
    report.md tables them."""
    out, res, _ = job
    pairs = {part: rows for s in res["stages"] for part, rows in s["mode_pairs"].items()}
    assert set(pairs) == {"KT", "KTA", "stator", "assembly", "housing"}
    for part, rows in pairs.items():
        assert rows and all(r["model_mode"] is not None for r in rows), part
        if part == "housing":
            assert all(r["rule"] == "MAC" and r["mac"] >= 0.9 for r in rows)
        else:
            assert all(r["rule"] == "frequency" and abs(r["offset_percent"]) <= 3 for r in rows)
    assert "## Damping per mode" in (out / "report.md").read_text()


def test_the_unpaired_axial_modes_damping_is_recovered_within_the_damping_tolerance(job):
    """The assembly's first two axial modes (≈ 2300 and 2650 Hz) carry the lamination
    damping. The first is paired and takes its measured ζ; the second is too weak for
    LSCF, so the fitted ζ and loss factor set its damping: ζ_i + (η/2) a_i
    (motorjax.effects.lamination_damping). That damping, not η alone (which also takes
    up the scatter of that mode's own ζ), is what the data determine: within the
    damping's 20 % of the truth's."""
    import jax.numpy as jnp
    import numpy as np

    from motorjax import load_config
    from motorjax.fit.job import damping_from_json, jvals
    from motorjax.fit.model import FitModel
    from motorjax.rig import part_body

    res = job[1]
    fm = FitModel.from_config(load_config(ROOT / "configs" / "atlas_fit.toml")).with_damping(
        damping_from_json(res["damping"]))
    values = fm.initial_values()
    values.update({n: p["value"] for n, p in res["parameters"].items()})
    model = fm.part_body("assembly", jvals(values), "accelerometer")
    true = part_body(load_config(ROOT / "configs" / "atlas_truth.toml"), "assembly",
                     "accelerometer")
    f_model, f_true = np.asarray(model.omega) / (2 * np.pi), np.asarray(true.omega) / (2 * np.pi)
    i = int(np.argmin(np.abs(f_model - 2650.0)))
    j = int(np.argmin(np.abs(f_true - f_model[i])))
    assert abs(f_true[j] / f_model[i] - 1) < 0.01
    assert float(model.zeta[i]) == pytest.approx(float(true.zeta[j]), rel=0.20)
    assert float(jnp.abs(model.zeta[i] - res["parameters"]["damping_ratio"]["value"])) > 0.01


def test_the_lamination_shear_modulus_is_recovered_within_the_moduli_tolerance(job):
    """Held at its calibration (to a thesis FE mode) it was a considered 10 % nuisance;
    with the masses and each mode's damping known the stator FRFs determine it."""
    p = job[1]["parameters"]["lamination_shear_modulus_pa"]
    assert p["value"] == pytest.approx(SHEAR_TRUTH, rel=0.03)
    assert abs(p["value"] / SHEAR_TRUTH - 1) < abs(p["initial"] / SHEAR_TRUTH - 1)


@pytest.mark.parametrize("name", sorted(DENSITY_TRUTH))
def test_the_part_masses_are_recovered_within_their_weighing(job, name):
    """The weighing's 1 % (the prior's std): the FRFs determine each part's mass better
    than that once each mode's damping is measured."""
    assert job[1]["parameters"][name]["value"] == pytest.approx(DENSITY_TRUTH[name], abs=0.01)


EM_AMPLITUDES = sorted(k for k in TRUTH if k.startswith(("tangential", "radial")))


@pytest.mark.parametrize("name", sorted(set(TRUTH) - set(EM_AMPLITUDES)))
def test_parameters_in_the_model_class_are_recovered(job, truth, name):
    p = job[1]["parameters"][name]
    assert abs(p["initial"] / truth[name] - 1) > 0.14            # started 15–30 % away
    assert p["value"] == pytest.approx(truth[name], rel=TOLERANCE[name])


@pytest.mark.parametrize("name", EM_AMPLITUDES)
def test_an_em_amplitude_outside_its_tolerance_is_reported_as_undetermined(job, truth, name):
    """The truth's EM phases are its own (configs/atlas_truth.toml), and one
    accelerometer at one fitted speed cannot determine them, so the data do not fix the
    amplitudes to their 10 % (docs/theory/updating.md, "EM lines without the phases"). What the
    job must not do is claim otherwise: an amplitude off by more than 10 % has a 2σ of
    at least 10 % of its value."""
    p = job[1]["parameters"][name]
    assert abs(p["initial"] / truth[name] - 1) > 0.14            # started 15–30 % away
    if abs(p["value"] / truth[name] - 1) > TOLERANCE[name]:
        assert 2 * p["std"] >= TOLERANCE[name] * p["value"]


KTA_COVERAGE = pytest.mark.xfail(strict=True, reason=(
    "finding (issue 39): the KTA modulus ends +0.24 % off at a std of 0.11 % (2.2σ). The "
    "KTA mass comes out 0.2 % off (0.9919 against 0.99) with E/ρ right to 0.04 %; the std "
    "does not carry the measured modes' ζ errors (LSCF: −0.7 % at 2972 Hz), a candidate "
    "cause not yet measured"))


EM_6X_COVERAGE = pytest.mark.xfail(strict=True, reason=(
    "finding (issue 43): 6X ends at 1.07 N against the truth's 2.0 N, 3.9σ off at a 1σ "
    "of 23 %. 61 % of what the fit knows of 6X comes from the intermodulation lines 5X "
    "and 7X (6X ∓ 1X), each weighted by its spread over eight phase draws as if its "
    "interference were independent of the 6X line's; a 6X line alone would give 1σ ≈ 62 %"))
KNOWN_MISSES = {"kta_modulus_pa": KTA_COVERAGE, "tangential_6x_n": EM_6X_COVERAGE}


@pytest.mark.parametrize("name", [pytest.param(n, marks=KNOWN_MISSES[n]) if n in KNOWN_MISSES
                                  else n for n in sorted(TRUTH)])
def test_the_truth_lies_within_two_standard_deviations(job, truth, name):
    """Honest uncertainties (issue 13): the std carries the noise and the model error the
    noise does not show (the misfit correlated over a mode's bandwidth; the damping's
    scatter between modes), so the truth lies within ±2σ; with the noise alone the
    moduli were 0.3–13σ off."""
    p = job[1]["parameters"][name]
    assert p["std"] >= p["std_noise"] > 0
    assert abs(p["value"] - truth[name]) <= 2 * p["std"]


def test_every_em_order_is_fitted_where_it_stands_10_db_above_the_floor(job):
    """The EM tolerance applies to orders 10 dB above the floor: all five are (metrics
    list exactly those orders)."""
    m = job[1]["metrics"]
    for k in (6, 8, 12, 16, 18):
        assert f"fit 10000 RPM: order {k}X error dB" in m


def test_1x_after_the_fit_is_as_close_as_the_thesis_model(job):
    """The thesis' hand-tuned Adams model reached 0.31 dB at 1X (Section 5.2). Against the
    higher-fidelity truth the fit reaches 0.30 dB (it was 0.09 dB when the truth was the
    model itself, and this test rounded the thesis' figure down to 0.3)."""
    assert abs(job[1]["metrics"]["fit 10000 RPM: 1X error dB"]["after"]) <= 0.31


def test_fit_and_held_out_records_improve(job):
    m = job[1]["metrics"]
    for key, v in m.items():
        if "FRF rms dB" in key:
            assert v["after"] < v["before"], key
    for key in ("fit 10000 RPM", "heldout 7000 RPM", "heldout 8500 RPM"):
        v = m[f"{key}: order level rms error dB"]
        assert v["after"] < v["before"], key


def test_report_pairs_the_measured_resonances_with_the_fitted_model(job):
    """The thesis-style table: LSCF f_n of each component FRF's modes, measured vs
    fitted model, within 2 % (data/atlas_reference.toml's component tolerance; the moduli
    are recovered within 3 %, f ∝ √E)."""
    text = (job[0] / "report.md").read_text()
    assert "## Natural frequencies and damping" in text
    rows = [line.split("|") for line in text.splitlines()
            if line.startswith("| frf/") and line.count("|") == 9]
    component = [r for r in rows if r[1].strip().split("/")[1] in ("KT", "KTA", "stator")]
    assert {r[1].strip().split("/")[1] for r in component} == {"KT", "KTA", "stator"}
    for r in component:
        assert abs(float(r[7])) < 2.0, r
