"""The main job (README's first command) on the default rig data: what it recovers.

The rig's truth is the default motor plus compliant joints, lamination damping and a
5 g sensor, with every housing mode below 55 kHz, scattered modal damping and EM forces,
nuisance parameters off their nominal values and a finer step (docs/rig.md). The main job's
model class (configs/atlas_fit.toml) has those effects, with the sensor mass known and
the other two free, so every fitted parameter exists in the truth. Tolerances: moduli
3 % (a natural frequency ∝ √E, so 3 % in E is 1.5 % in f, inside the 2 % a component
mode may miss, data/atlas_reference.toml); unbalance 5 % and EM amplitudes 10 % (0.4 and
0.8 dB in the order lines they set, within the 1 dB level weight of the running
residual, motorjax.fit.job.LEVEL_SIGMA_DB); damping 20 % (the project's requirement for
modal damping, the least repeatable modal parameter; not derived); 1X 0.31 dB (the
thesis' own model reached 0.31 dB).
The effect parameters get tolerances derived from those: see the tests."""

import contextlib
import io
import json
from pathlib import Path

import pytest

from motorjax.cli import run
from motorjax.effects.joint_compliance import joint_modulus, layer_thickness
from motorjax.fit.__main__ import main as fit_main

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parent.parent
TRUTH = {"armature_modulus_pa": 6.420942e9, "steel_modulus_pa": 1.982036e11,
         "kt_modulus_pa": 5.028230e10, "kt_skirt_modulus_pa": 3.943729e9,
         "kta_modulus_pa": 1.962529e10, "kta_skirt_modulus_pa": 2.063946e10,
         "unbalance_kg_m": 2.0e-4 * 0.065, "damping_ratio": None,   # see the truth fixture
         "tangential_6x_n": 2.0, "tangential_12x_n": 1.0, "tangential_18x_n": 0.5,
         "radial_8x_n": 3.0, "radial_16x_n": 1.0}                   # configs/atlas_truth.toml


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


def test_every_frf_stage_ends_at_the_noise_level(job):
    """½‖r‖² of the standardised FRF residuals ≈ m/2 when only noise is left; the job's
    limit is 2× (motorjax.fit.job.NOISE_RATIO_LIMIT)."""
    for s in job[1]["stages"]:
        if s["stage"] != "running":
            assert 0.5 < s["noise_ratio"] < 2.0, s["stage"]


JOINT_TRUTH = 2e-13                       # m³/N, configs/atlas_truth.toml, both covers
LOSS_FACTOR_TRUTH = 0.05                  # configs/atlas_truth.toml


@pytest.mark.xfail(strict=True, reason=(
    "finding (issue 12): against the higher-fidelity truth the two assembly FRFs do not "
    "determine the joint compliances: the single-ζ model meets peaks whose damping is "
    "scattered by 20 % per mode, and the compliances absorb it (KT ends at its null, "
    "welded; KTA +111 %), started at the truth too (docs/rig.md)"))
@pytest.mark.parametrize("cover", ["kt", "kta"])
def test_joint_compliances_are_recovered_within_what_the_moduli_tolerance_implies(job, cover):
    """The data see a joint only through its layer's modulus E_j = E_s/(1 + E_s c/h)
    (motorjax.effects.joint_compliance). Holding E_j to the moduli's 3 % allows
    δc/c = 3 % · (1 + h/(E_s c)): 22 % on KT's soft skirt, 7 % on KTA's."""
    name = f"joint_compliance.{cover}_compliance_m3_per_n"
    p = job[1]["parameters"][name]
    e_s, h = TRUTH[f"{cover}_skirt_modulus_pa"], layer_thickness()
    tol = 0.03 * (1 + h / (e_s * JOINT_TRUTH))
    assert abs(p["initial"] / JOINT_TRUTH - 1) > 0.25            # started 30 % away
    assert p["value"] == pytest.approx(JOINT_TRUTH, rel=tol)
    e_j = joint_modulus(e_s, p["value"], h) / joint_modulus(e_s, JOINT_TRUTH, h)
    assert abs(e_j - 1) < 0.03


def test_lamination_loss_factor_is_recovered_within_the_damping_tolerance(job):
    """The loss factor adds ζ_i = (η/2)·a_i (motorjax.effects.lamination_damping): a
    damping ratio, so the damping's 20 %."""
    p = job[1]["parameters"]["lamination_damping.loss_factor"]
    assert abs(p["initial"] / LOSS_FACTOR_TRUTH - 1) > 0.25
    assert p["value"] == pytest.approx(LOSS_FACTOR_TRUTH, rel=0.20)


@pytest.mark.parametrize("name", sorted(TRUTH))
def test_parameters_in_the_model_class_are_recovered(job, truth, name):
    p = job[1]["parameters"][name]
    assert abs(p["initial"] / truth[name] - 1) > 0.14            # started 15–30 % away
    assert p["value"] == pytest.approx(truth[name], rel=TOLERANCE[name])


@pytest.mark.parametrize("name", sorted(TRUTH))
def test_the_truth_lies_within_two_standard_deviations(job, truth, name):
    """Honest uncertainties (issue 13): the std carries the noise and the model error the
    noise does not show (the part densities, known to 1 %, and the lamination shear
    modulus considered; the damping's scatter between modes), so the truth lies within
    ±2σ; with the noise alone the moduli were 3–50σ off (E/ρ identified, ρ ±1 %)."""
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
