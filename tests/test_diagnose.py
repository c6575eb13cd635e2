"""Gap diagnosis (issue 14): the score statistic, localisation, and the verdicts.

The score statistic is checked against the refit it predicts: on a linear problem the
Lagrange-multiplier and likelihood-ratio statistics are the same number (Buse, The
American Statistician 36, 1982), bound or not."""

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from motorjax import load_config
from motorjax.diagnose import diagnose, report
from motorjax.diagnose.attribute import explains_heldout
from motorjax.diagnose.job import chosen_for_refit, larger_estimate, needed_decrease, \
    refitted_by_rule, worth_refitting
from motorjax.diagnose.profile import largest_on_scale
from motorjax.diagnose.screen import score_statistic
from motorjax.io import MeasurementSet, read_set
from motorjax.rig import HAMMER_TESTS, hammer_record
from motorjax.rig.acquisition import window_time_constant_s


@pytest.mark.parametrize("sign", [-1.0, 1.0])
def test_the_score_statistic_is_the_refits_decrease_on_a_linear_problem(sign):
    """Two stages sharing θ ≥ 0; u partialled out per stage. With the effect pointing
    the way the residual wants (sign −1) LM equals the refit's χ² decrease; pointing
    the other way the one-sided bound binds and both are 0."""
    rng = np.random.default_rng(1)
    stages = []
    for m in (40, 60):
        j_u = rng.normal(size=(m, 3))
        j_theta = rng.normal(size=(m, 1))
        r0 = rng.normal(size=m) + sign * 0.8 * j_theta[:, 0]     # the effect's imprint
        r0 -= j_u @ np.linalg.lstsq(j_u, r0, rcond=None)[0]      # at the base fit's minimum
        stages.append((r0, j_u, j_theta, np.inf))              # in noise units: s² = 1
    theta, lm = score_statistic(stages, np.zeros(1), np.full(1, 10.0))
    # the refit: θ shared, u per stage; brute force over θ on [0, 10]
    grid = np.linspace(0.0, 10.0, 100001)
    total = np.zeros_like(grid)
    before = 0.0
    for r0, j_u, j_theta, _ in stages:
        total += _refit_cost(r0, j_u, j_theta, grid)
        before += float(r0 @ r0)
    k = int(np.argmin(total))
    assert lm == pytest.approx(before - total[k], rel=1e-6, abs=1e-9)
    assert theta[0] == pytest.approx(grid[k], abs=2e-4)
    if sign > 0:
        assert lm == pytest.approx(0.0, abs=1e-12) and theta[0] == 0.0
    else:
        assert lm > 10.0


def _refit_cost(r0, j_u, j_theta, grid):
    """min over u of ‖r0 + J_θ θ + J_u u‖² at each θ of ``grid`` (one column J_θ)."""
    res = r0[:, None] + j_theta * grid[None, :]
    u = np.linalg.lstsq(j_u, -res, rcond=None)[0]
    return np.sum((res + j_u @ u) ** 2, axis=0)


def _overdispersed_stage(rng, m, sigma, imprint):
    """(r, J_u, J_θ, m − n) of a stage at its base fit's minimum: noise of std
    ``sigma`` (in units of the assumed noise) and an effect's imprint −``imprint`` J_θ."""
    j_u = rng.normal(size=(m, 3))
    j_theta = rng.normal(size=(m, 1))
    r0 = sigma * rng.normal(size=m) - imprint * j_theta[:, 0]
    r0 -= j_u @ np.linalg.lstsq(j_u, r0, rcond=None)[0]
    return r0, j_u, j_theta, m - 3


def test_the_score_is_in_units_of_the_dispersion_the_refit_reaches():
    """One stage, noise 3 × the assumed (reduced χ² ≈ 9 after the refit) and an effect
    that leaves the base fit far above that: LM is the refit's χ² decrease over the
    refit's reduced χ², the ĉ its ΔQBIC divides by, not over the base fit's, which
    counts the effect's own misfit as noise."""
    r0, j_u, j_theta, dof = _overdispersed_stage(np.random.default_rng(2), 60, 3.0, 6.0)
    theta, lm = score_statistic([(r0, j_u, j_theta, dof)], np.zeros(1), np.full(1, 10.0))
    grid = np.linspace(0.0, 10.0, 100001)
    after = _refit_cost(r0, j_u, j_theta, grid)
    k = int(np.argmin(after))
    before = float(r0 @ r0)
    assert after[k] / dof > 4.0 and before / dof > 3.0 * after[k] / dof
    assert theta[0] == pytest.approx(grid[k], abs=2e-4)
    assert lm == pytest.approx((before - after[k]) / (after[k] / dof), rel=1e-6)


def test_the_dispersions_and_the_step_are_consistent_across_stages():
    """Two stages, one overdispersed and one at the noise level, sharing θ: at the
    returned θ* each stage's s² is its refit's reduced χ² (floored at 1), and θ*
    minimises the cost weighted by those s² (a fixed point, checked by brute force)."""
    rng = np.random.default_rng(3)
    stages = [_overdispersed_stage(rng, 50, 2.5, 3.0), _overdispersed_stage(rng, 80, 1.0, 0.5)]
    theta, lm = score_statistic(stages, np.zeros(1), np.full(1, 10.0))
    grid = np.linspace(0.0, 10.0, 100001)
    costs = [_refit_cost(r0, j_u, j_t, grid) for r0, j_u, j_t, _ in stages]
    at = int(np.argmin(np.abs(grid - theta[0])))
    s2 = [max(1.0, c[at] / dof) for c, (*_, dof) in zip(costs, stages)]
    assert s2[0] > 4.0 and s2[1] == pytest.approx(1.0, abs=0.3)
    weighted = sum(c / w for c, w in zip(costs, s2))
    assert grid[int(np.argmin(weighted))] == pytest.approx(theta[0], abs=1e-3)
    before = sum(float(st[0] @ st[0]) / w for st, w in zip(stages, s2))
    assert lm == pytest.approx(before - weighted.min(), rel=1e-4)


# ------------------------------------------------------------- end to end, slow tier

ROOT = Path(__file__).resolve().parent.parent
TRUTH = ROOT / "configs" / "atlas_truth.toml"
FIT_CONFIG = ROOT / "configs" / "atlas_fit.toml"


def _hammer_set(cfg, parts, seed) -> MeasurementSet:
    """The rig's hammer tests of ``parts`` (fit and held-out records) on truth ``cfg``."""
    records = []
    for part, resp, ref, role in HAMMER_TESTS:
        if part in parts:
            records.extend(hammer_record(cfg, part, resp, ref, role, seed))
    nodes = read_set(ROOT / "data" / "atlas_rig").nodes
    return MeasurementSet(f"{'+'.join(parts)} seed {seed}", tuple(records), nodes, True, "",
                          window_time_constant_s())


def _model_class(without: str | None, free):
    cfg = load_config(FIT_CONFIG)
    effects = {k: v for k, v in cfg.effects.items() if k != without}
    return dataclasses.replace(cfg, effects=effects,
                               fit=dataclasses.replace(cfg.fit, free=tuple(free)))


@pytest.mark.slow
def test_a_withheld_joint_compliance_is_named_and_shrinks_the_held_out_gap(tmp_path):
    """The assembly hammer tests of the higher-fidelity truth (compliant joints, 2e-13
    m³/N); the model class is the main job's without joint_compliance. The diagnosis
    localises the gap on the assembly FRFs, names joint_compliance and shrinks the
    held-out KTA drive point's gap; the outputs follow the contract. Under the
    sequential refit rule (the default's refits are the same here: of the candidates,
    only the joints can be fitted to assembly hammer tests), whose refit of the joints
    explains the held-out records as well as the fit records, so the rule stops there."""
    data = _hammer_set(load_config(TRUTH), ("assembly",), seed=5)
    cfg = _model_class("joint_compliance", ["damping_ratio", "lamination_damping.loss_factor"])
    d = diagnose(cfg, data, rule="sequential", out_dir=tmp_path, progress=lambda *_: None)
    assert d["verdict"] == "joint_compliance" and d["refit_rule"] == "sequential"
    assert [r["effect"] for r in d["ranking"] if r["delta_qbic"] is not None] == \
        ["joint_compliance"]
    assert explains_heldout(d["ranking"][0]["gap_after"], d["ranking"][0]["heldout_after"])
    best = d["ranking"][0]
    assert best["effect"] == "joint_compliance" and best["delta_qbic"] < -10
    assert best["heldout_shrink"] > 0.7
    assert best["profile_decrease"] > 0                  # the nonlinear cost falls along the step
    assert d["gap"]["fit_noise_ratio"] > 2.0                     # a real gap before
    top = [f for f in d["localization"] if f["role"] == "fit" and f["share"]][0]
    assert top["part"] == "assembly" and top["feature"] == "FRF band"
    for key in ("localization", "ranking", "verdict"):
        assert key in d
    for row in d["ranking"]:
        assert {"effect", "screen_score", "secant", "chord", "profile_decrease",
                "gap_before", "gap_after", "heldout_before", "heldout_after",
                "parameters"} <= set(row)
    json.dumps(d, allow_nan=False)
    text = report.markdown(d)
    assert "Verdict: **joint_compliance**" in text and "held-out" in text
    for png in (report.residual_map_png(d["residual_map"], "test"), report.ranking_png(d)):
        assert png[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow
def test_a_null_case_gets_the_verdict_none():
    """The stator hammer tests of the truth against the main job's model class (sensor
    mass and lamination damping in it): at the noise level, and none of the candidates
    (the joints, absent from a free stator, and the running effects, which hammer tests
    do not see) changes these data, so none is needed."""
    data = _hammer_set(load_config(TRUTH), ("stator",), seed=6)
    cfg = _model_class(None, ["armature_modulus_pa", "steel_modulus_pa", "damping_ratio"])
    d = diagnose(cfg, data, progress=lambda *_: None)
    assert d["gap"]["fit_noise_ratio"] <= 2.0 and d["gap"]["heldout_noise_ratio"] <= 2.0
    assert d["verdict"] == "none"


@pytest.mark.slow
def test_candidates_screened_in_one_model_score_as_each_alone():
    """The screen adds every candidate to one model at its null (motorjax.diagnose.screen.
    candidate_residuals): an effect at its null leaves the model as it is, so each
    candidate's statistic, step and secant choice are those of the model with it alone.
    On the truth's assembly hammer tests against a class without the joints' compliance,
    the lamination damping and the sensor mass, the three screens together and alone
    agree to the 1e-9 at which forward-mode Jacobians of the two models agree (the
    first two see these data; the mass, one-sided, scores 0 at this point)."""
    from motorjax.diagnose.screen import base_stages, screen_all
    from motorjax.fit.model import FitModel

    data = _hammer_set(load_config(TRUTH), ("assembly",), seed=5)
    cfg = _model_class("joint_compliance", ["damping_ratio"])
    cfg = dataclasses.replace(cfg, effects={k: v for k, v in cfg.effects.items()
                                            if k not in ("sensor_mass", "lamination_damping")})
    fm = FitModel.from_config(cfg)
    values = fm.initial_values()
    base = base_stages(fm, data, values, [{"stage": "assembly", "free": ["damping_ratio"]}], 1)
    three = ["joint_compliance", "lamination_damping", "sensor_mass"]
    together = {s.effect: s for s in screen_all(cfg, data, values, base, three, 1)}
    for effect in three:
        alone = screen_all(cfg, data, values, base, [effect], 1)[0]
        both = together[effect]
        assert (alone.screen_score > 100) == (effect != "sensor_mass")
        assert both.screen_score == pytest.approx(alone.screen_score, rel=1e-9, abs=1e-9)
        assert both.step == pytest.approx(alone.step, rel=1e-9, abs=1e-30)
        assert (both.parameters, both.secant, both.chord, both.stages) == \
            (alone.parameters, alone.secant, alone.chord, alone.stages)


@pytest.mark.parametrize("argv, match", [
    (["--candidates", "no_such_effect"], "--candidates: unknown effect"),
    (["--candidates", "sensor_mass"], "already in the model class"),
    (["--data", "no/such/folder"], "no/such/folder"),
    (["--steps", "0"], "--steps 0: expected a whole number ≥ 1"),
    (["--thesis", "--resume"], "--thesis takes no --data or --resume"),
    (["--thesis", "--candidates", "no_such"], "not candidates of --thesis")])
def test_bad_diagnose_input_is_a_one_line_error(argv, match, tmp_path):
    from helpers import run_cli
    from motorjax.diagnose.__main__ import main

    data = [] if {"--data", "--thesis"} & set(argv) else \
        ["--data", str(ROOT / "data" / "atlas_rig")]
    code, _, err = run_cli(main, FIT_CONFIG, *data, *argv, "--out", tmp_path / "out")
    assert code == 2 and match in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()                   # nothing written


def test_the_verdict_needs_strong_evidence_and_held_out_records_that_agree():
    """ΔQBIC < −10 (Kass & Raftery's "very strong") and a smaller held-out gap name the
    effect; a candidate that fits better but predicts held-out data worse does not: then
    "none" at the noise level, else "unexplained". Held-out records at the noise level
    (≤ 2×) that stay there cannot see the effect and do not contradict it (rule R2):
    the numbers of the benchmark's joint_compliance-barely-0 (fit records 4.48×, held
    out 1.24× → 1.26×) name the joints, those of rotor_em_forces-large-0 (1.99× → 2.29×,
    over the noise test's 2) do not. Without held-out records the criterion decides."""
    from motorjax.diagnose.attribute import Gap, verdict

    at_noise, above = Gap({"s": 1.0}, 10, 1.5, 1.4), Gap({"s": 1.0}, 10, 6.0, 5.0)
    row = lambda dq, before, after: {"effect": "joint_compliance", "delta_qbic": dq,  # noqa: E731
                                     "heldout_before": before, "heldout_after": after}
    assert verdict(above, [row(-50.0, 5.0, 1.5)]) == "joint_compliance"
    assert verdict(above, [row(-50.0, 5.0, 5.5)]) == "unexplained"
    assert verdict(at_noise, [row(-50.0, 1.4, 2.1)]) == "none"
    assert verdict(above, [row(-5.0, 5.0, 1.5)]) == "unexplained"      # evidence too weak
    assert verdict(above, [row(-50.0, None, None)]) == "joint_compliance"
    assert verdict(at_noise, []) == "none"
    joints_barely = Gap({"s": 1.0}, 10, 4.48, 1.24)
    assert verdict(joints_barely, [row(-22699.9, 1.243, 1.261)]) == "joint_compliance"
    assert verdict(joints_barely, [row(-22699.9, 1.243, 2.01)]) == "unexplained"
    em_large = Gap({"s": 1.0}, 10, 1.48, 1.99)
    assert verdict(em_large, [row(-16.7, 1.992, 2.292)]) == "none"


def test_the_report_says_when_held_out_records_cannot_confirm_the_named_effect():
    """A verdict named under rule R2 says in the summary that the held-out records saw
    no gap before or after, with both numbers; one named by a shrink gives the shrink."""
    row = {"effect": "joint_compliance", "delta_qbic": -22699.9, "gap_after": 1.59,
           "heldout_before": 1.243, "heldout_after": 1.261, "heldout_shrink": -0.075,
           "parameters": {"joint_compliance.kta_compliance_m3_per_n": 9.6e-14}}
    d = {"localization": [], "verdict": "joint_compliance", "ranking": [row],
         "gap": {"fit_noise_ratio": 4.48, "heldout_noise_ratio": 1.24}}
    text = report.summary(d)
    assert "cannot confirm it" in text and "(1.24× → 1.26×, both under 2×)" in text
    assert "% of their excess" not in text
    shrunk = {**row, "heldout_before": 5.0, "heldout_after": 1.5, "heldout_shrink": 0.875}
    text = report.summary({**d, "ranking": [shrunk]})
    assert "from 5.00× to 1.50×, 88 % of their excess over the noise" in text
    assert "cannot confirm" not in text
    assert "where the updating job starts" not in text


def test_the_report_says_when_the_base_fit_had_taken_the_effect_up():
    """A named effect whose refit kept the updating job's start (rule R3; the benchmark's
    contact_angle-large-3, its base fit's unbalance 3.7× the twin's) says that the
    class's fitted values without it are not to be trusted; one that kept the base
    fit's start does not."""
    row = {"effect": "contact_angle", "delta_qbic": -266.7, "gap_after": 1.25,
           "heldout_before": 2.71, "heldout_after": 1.26, "heldout_shrink": 0.85,
           "parameters": {"contact_angle.delta_angle_rad": 0.2035},
           "refit_from": "the job's start"}
    d = {"localization": [], "verdict": "contact_angle", "ranking": [row],
         "gap": {"fit_noise_ratio": 1.29, "heldout_noise_ratio": 2.71}}
    assert "had taken part of the effect up" in report.summary(d)
    base = {**row, "refit_from": "the base fit"}
    assert "had taken part" not in report.summary({**d, "ranking": [base]})


def test_the_report_names_a_candidate_the_held_out_records_rejected():
    """A verdict "none" after a refit that the fit records support (ΔQBIC −16.7) but that
    raises the held-out gap (1.99× → 2.29×, the benchmark's rotor_em_forces-large-0)
    says so in the report's summary; a refit that shrinks the held-out gap, or one too
    weak for the criterion, is not listed there."""
    row = lambda effect, dq, after: {"effect": effect, "delta_qbic": dq,  # noqa: E731
                                     "heldout_before": 1.99, "heldout_after": after}
    d = {"localization": [], "verdict": "none",
         "gap": {"fit_noise_ratio": 1.48, "heldout_noise_ratio": 1.99},
         "ranking": [row("rotor_em_forces", -16.7, 2.29), row("contact_angle", -30.0, 1.5),
                     row("misalignment", -5.0, 2.5), row("race_waviness", None, None)]}
    text = report.summary(d)
    assert "**rotor_em_forces** fits the fit records better (ΔQBIC -16.7)" in text
    assert "from 1.99× to 2.29×" in text
    assert "contact_angle" not in text and "misalignment" not in text
    assert report.rejected_by_heldout({**d, "ranking": d["ranking"][1:]}) == ""


def test_forward_selection_puts_each_added_effect_first_in_its_order():
    """Step 1 names the sensor mass, step 2 (with it in the class) the joints, step 3
    finds nothing more: the verdict is step 1's, ``selected`` lists both in order and
    the ranking starts with their rows (each from its own step), then the last step's
    others; the selected effect joins the model class free, started at its refit."""
    from motorjax.diagnose.job import combined, with_selected

    def step(verdict, effects, model_class):
        rows = [{"effect": e, "delta_qbic": -100.0 + i} for i, e in enumerate(effects)]
        return {"verdict": verdict, "ranking": rows, "model_class": model_class,
                "candidates": effects, "gap": {"fit_noise_ratio": 3.0,
                                               "heldout_noise_ratio": 2.5},
                "localization": [], "refit_values": {}, "refit_gaps": {}}

    chain = [step("sensor_mass", ["sensor_mass", "joint_compliance", "misalignment"], []),
             step("joint_compliance", ["joint_compliance", "misalignment"], ["sensor_mass"]),
             step("none", ["misalignment", "race_waviness"], ["joint_compliance",
                                                                "sensor_mass"])]
    d = combined(chain)
    assert d["verdict"] == "sensor_mass"
    assert d["selected"] == ["sensor_mass", "joint_compliance"]
    assert [r["effect"] for r in d["ranking"]] == ["sensor_mass", "joint_compliance",
                                                   "misalignment", "race_waviness"]
    assert d["ranking"][1] is chain[1]["ranking"][0]
    assert [s["verdict"] for s in d["steps"]] == ["sensor_mass", "joint_compliance", "none"]
    assert "refit_values" not in d and "refit_gaps" not in d

    cfg = load_config(Path(__file__).resolve().parent.parent / "configs" / "atlas.toml")
    nxt = with_selected(cfg, "sensor_mass", {"sensor_mass.mass_kg": 0.004,
                                             "damping_ratio": 0.015, "unbalance_kg_m": 1e-5})
    assert nxt.effects["sensor_mass"].mass_kg == 0.004
    assert nxt.fit.free[-1] == "sensor_mass.mass_kg" and nxt.fit.free[:-1] == cfg.fit.free
    assert nxt.fit.initial["sensor_mass.mass_kg"] == 0.004
    assert nxt.fit.initial["damping_ratio"] == 0.015


def test_the_overdispersion_is_the_best_fitting_models_so_a_removed_model_error_counts():
    """ĉ_s comes from the best-fitting model compared (Burnham & Anderson 2002): a stage
    the base fit misses by model form (reduced χ² 100) is judged at the candidate's
    reduced χ² (2), so removing that error is strong evidence; judged at the base fit's
    own ĉ the same refit would look like noise. Floored at 1."""
    from motorjax.diagnose.attribute import Gap, common_overdispersion, delta_qbic
    from motorjax.diagnose.screen import BaseStage

    m = 1000
    base = [BaseStage(s, ("a",), np.zeros(1), np.zeros(m), np.zeros((m, 1)))
            for s in ("components", "assembly")]
    before = Gap({"components": 0.5 * 0.8 * (m - 1), "assembly": 0.5 * 100 * (m - 1)},
                 2 * m, 50.0, 3.0)
    after = Gap({"components": 0.5 * 0.8 * (m - 1), "assembly": 0.5 * 2 * (m - 1)},
                2 * m, 1.4, 1.2)
    c_hat = common_overdispersion(base, [before, after])
    assert c_hat == pytest.approx({"components": 1.0, "assembly": 2.0})
    assert delta_qbic(before, after, c_hat, 1) == pytest.approx(-98 * (m - 1) / 2
                                                                + np.log(2 * m))
    own = {"components": 1.0, "assembly": 100.0}     # the base fit's own ĉ
    assert delta_qbic(before, after, own, 1) > 10 * delta_qbic(before, after, c_hat, 1)


def test_a_refit_starts_strictly_inside_the_bounds_where_the_base_fit_ended_on_one():
    """joint_compliance-large-0 of the benchmark: the base fit took up the withheld
    joints with a loss factor at its upper bound 1, and the refit's start there was
    rejected. Every start is moved 10⁻⁶ of the range inside; an effect's field starts
    at least START_FLOOR × the top of its log-scaled range."""
    from motorjax.diagnose.attribute import START_FLOOR, start_inside
    from motorjax.parameters import PARAMETERS

    loss = PARAMETERS["lamination_damping.loss_factor"]
    inside = start_inside(loss.name, loss.hi)
    assert loss.lo < inside < loss.hi and loss.hi - inside == pytest.approx(1e-6 * (loss.hi - loss.lo))
    loss.to_internal(inside)                              # a valid start: no error
    assert start_inside("damping_ratio", 0.02) == 0.02   # inside already: unchanged
    c = PARAMETERS["joint_compliance.kt_compliance_m3_per_n"]
    assert start_inside(c.name, 0.0, effect=True) > START_FLOOR * c.hi


def test_a_significant_best_screen_is_refitted_even_under_the_predicted_decrease():
    """misalignment-large-0 of the benchmark: ranked first at p = 3.7e-5 with a
    first-order decrease of 23.2 noise units, under the 3 ln n − 10 its three
    parameters need; it is refitted. A best screen that is not significant at 1 % over
    the five candidates (p = 0.01) and under the gate is not."""
    n = 10**6
    gate = needed_decrease(3, n)
    assert 23.2 < gate
    screens = [{"effect": "misalignment", "screen_score": 23.2, "p_value": 3.7e-5,
                "step": {}, "parameters": ["a", "b", "c"]},
               {"effect": "outer_race_defect", "screen_score": 0.26, "p_value": 0.61,
                "step": {}, "parameters": ["d"]}] + \
        [{"effect": f"x{i}", "screen_score": 0.1, "p_value": 0.9, "step": {},
          "parameters": ["e"]}
         for i in range(3)]
    assert [s["effect"] for s in worth_refitting(screens, n)] == ["misalignment"]
    weak = [dict(screens[0], p_value=0.01)] + screens[1:]
    assert worth_refitting(weak, n) == []
    passing = [dict(screens[0], screen_score=gate + 1.0)] + screens[1:]
    assert [s["effect"] for s in worth_refitting(passing, n)] == ["misalignment"]


@pytest.mark.parametrize("peak, t_max, expected", [
    (20.0, 1e3, 27.0),          # upwards: 1, 3, 9, 27, 81 (lower than 27): stop
    (0.05, 1e3, 1 / 27),        # 3 is lower than 1: downwards to 1/27, 1/81 lower: stop
    (20.0, 5.0, 9.0),           # past the range at t = 5 only one step beyond is taken
])
def test_the_profile_follows_the_step_while_the_decrease_grows(peak, t_max, expected):
    """A decrease with one maximum at t = ``peak`` (log-quadratic): the profile stops
    after the first point that is not better, and finds the power of 3 nearest the
    peak that lies within one factor past the range."""
    calls = []

    def decrease(t):
        calls.append(t)
        return 5.0 - np.log(t / peak) ** 2

    seen = largest_on_scale(decrease, t_max)
    best = max(seen, key=seen.get)
    assert best == pytest.approx(expected)
    assert len(calls) == len(set(calls)) == len(seen) <= 10


def test_a_screen_under_the_gate_is_refitted_when_its_profile_reaches_it():
    """race_waviness-large-0 of the benchmark: the waviness screened 9.43 (p = 0.0021,
    not significant at 1 % over five candidates), under ln n − 10 for n = 15 535 fit
    residuals; the outer-race defect screened 92.9. A profile that finds a decrease
    past the gate brings the waviness into the refits; one that does not, leaves it out."""
    n = 15535
    gate = needed_decrease(1, n)
    assert 9.43 < gate
    screens = [{"effect": "outer_race_defect", "screen_score": 92.9, "p_value": 5e-22,
                "step": {}, "parameters": ["d"]},
               {"effect": "race_waviness", "screen_score": 9.43, "p_value": 0.0021,
                "step": {}, "parameters": ["a"]},
               {"effect": "misalignment", "screen_score": 0.2, "p_value": 0.98,
                "step": {}, "parameters": ["a", "b", "c"]}]
    assert [s["effect"] for s in worth_refitting(screens, n)] == ["outer_race_defect"]
    found = {"race_waviness": {"decrease": 3.0 * gate, "best": {}}}
    assert [s["effect"] for s in worth_refitting(screens, n, found)] == \
        ["outer_race_defect", "race_waviness"]
    short = {"race_waviness": {"decrease": 0.5 * gate, "best": {}}}
    assert [s["effect"] for s in worth_refitting(screens, n, short)] == ["outer_race_defect"]


def test_a_candidate_screened_on_a_chord_passes_the_gate_by_its_profile_alone():
    """joint_compliance-typical-2 of the benchmark's validation set: the joints screened
    29 644, the outer-race defect 21.6 on a chord (over the 19.7 its one parameter needs
    on n = 15 535 fit residuals), its profile found 6.5, and its refit failed the
    evidence test (ΔQBIC +5.4). Its refit is not granted; the same score on a tangent
    still is, and a profile past the gate grants it on the chord too. As the best
    screen it is refitted (a significant best screen always is)."""
    n = 15535
    gate = needed_decrease(1, n)
    assert 6.5 < gate < 21.6
    joints = {"effect": "joint_compliance", "screen_score": 29644.0, "p_value": 0.0,
              "step": {}, "parameters": ["kt", "kta"], "chord": ["kta"]}
    defect = {"effect": "outer_race_defect", "screen_score": 21.6, "p_value": 3.4e-6,
              "step": {}, "parameters": ["d"], "chord": ["d"]}
    profiles = {"joint_compliance": {"decrease": 11852.0, "best": {}},
                "outer_race_defect": {"decrease": 6.5, "best": {}}}
    chosen = worth_refitting([joints, defect], n, profiles)
    assert [s["effect"] for s in chosen] == ["joint_compliance"]
    tangent = dict(defect, chord=[])
    assert [s["effect"] for s in worth_refitting([joints, tangent], n, profiles)] == \
        ["joint_compliance", "outer_race_defect"]
    past = dict(profiles, outer_race_defect={"decrease": 2.0 * gate, "best": {}})
    assert [s["effect"] for s in worth_refitting([joints, defect], n, past)] == \
        ["joint_compliance", "outer_race_defect"]
    assert [s["effect"] for s in worth_refitting([defect], n, profiles)] == \
        ["outer_race_defect"]


def test_a_refit_starts_where_the_larger_estimate_of_its_decrease_came_from():
    """The refit of race_waviness-large-0 starts at its profile's best point (317 noise
    units found at 0.81 µm, against the screen's 9.43); a profile that finds less than
    the screen leaves the start at the screen's step."""
    screened = {"effect": "race_waviness", "screen_score": 9.43,
                "step": {"race_waviness.outer_amplitude_m": 2.1e-7}}
    best = {"race_waviness.outer_amplitude_m": 8.1e-7}
    assert larger_estimate(screened, {"race_waviness": {"decrease": 317.0, "best": best}}) \
        == (317.0, best)
    assert larger_estimate(screened, {"race_waviness": {"decrease": 2.0, "best": best}}) \
        == (9.43, screened["step"])
    assert larger_estimate(screened, None) == (9.43, screened["step"])


def test_the_best_three_screens_are_refitted_whatever_their_score():
    """contact_angle-large-3 of the benchmark: the class's base fit took the large
    contact angle up in its unbalance and EM amplitudes, so at that point the contact
    angle screened 6.0 (p = 0.05), second of five and under the 29.3 its gate needs,
    and only the EM forces (18.3) passed the gate; its refit from the job's start named
    it (ΔQBIC −267). The best three are refitted, the gated ones beyond them too, and a
    candidate no stage with fit records can fit is not."""
    n = 15535
    row = lambda effect, score, p, k: {"effect": effect, "screen_score": score,  # noqa: E731
                                      "p_value": p, "step": {}, "chord": [],
                                      "parameters": [f"p{i}" for i in range(k)]}
    screens = [row("rotor_em_forces", 18.3, 1e-4, 3), row("contact_angle", 6.0, 0.05, 2),
               row("race_waviness", 4.0, 0.05, 1), row("misalignment", 3.0, 0.4, 3),
               row("outer_race_defect", 2.0, 0.16, 1)]
    assert 6.0 < needed_decrease(2, n)
    assert [s["effect"] for s in worth_refitting(screens, n)] == ["rotor_em_forces"]
    chosen = chosen_for_refit(screens, n, {}, 3, ["components", "assembly", "running"])
    assert [s["effect"] for s in chosen] == ["rotor_em_forces", "contact_angle",
                                             "race_waviness"]
    # the gate still adds a fourth: a defect whose profile found 45 noise units
    found = {"outer_race_defect": {"decrease": 45.0, "best": {}}}
    assert [s["effect"] for s in chosen_for_refit(screens, n, found, 3, ["running"])] == \
        ["rotor_em_forces", "contact_angle", "race_waviness", "outer_race_defect"]
    # hammer tests alone: no running candidate is refitted, the joints are
    joints = row("joint_compliance", 0.5, 0.5, 2)
    assert [s["effect"] for s in chosen_for_refit(screens + [joints], n, {}, 3,
                                                  ["assembly"])] == ["joint_compliance"]


def _screen(effect, score, chord=()):
    return {"effect": effect, "screen_score": score, "p_value": 0.5, "step": {},
            "chord": list(chord), "parameters": ["p"]}


def _sequential(screens, profiles, gaps, stages=("components", "assembly", "running")):
    """The sequential rule's refits with ``gaps`` (effect → (G_fit, G_held-out) after its
    refit, None: the refit failed) standing in for the refits; (chosen, refitted)."""
    refitted = []

    def refit_of(s):
        refitted.append(s["effect"])
        g = gaps[s["effect"]]
        return {"error": "failed"} if g is None else \
            {"gap": {"fit_noise_ratio": g[0], "heldout_noise_ratio": g[1]}}
    chosen = refitted_by_rule("sequential", screens, 15535, profiles, list(stages), refit_of)
    return [s["effect"] for s in chosen], refitted


def test_the_sequential_rule_stops_at_the_first_refit_that_explains_the_held_out_records():
    """contact_angle-large-4 of validation set 3 (bench/results/diagnosis_validation3):
    by the gate's evidence the EM forces came first (score 17.6), and their refit left
    G_fit 1.27 and G_held-out 1.90 (1.50 ×: a compensation the held-out speeds do not
    share), so the rule goes on; the contact angle's (score 6.13) left 1.26 and 1.28
    and it stops there. In a null case (null-116: the defect's profile 10.2 on a chord
    leads) the first refit leaves 1.21 and 1.26, and it stops at once."""
    screens = [_screen("rotor_em_forces", 17.6), _screen("contact_angle", 6.13),
               _screen("outer_race_defect", 1.19, chord=["d"]), _screen("race_waviness", 0.99)]
    gaps = {"rotor_em_forces": (1.269, 1.901), "contact_angle": (1.261, 1.281),
            "outer_race_defect": (1.300, 2.645), "race_waviness": (1.30, 2.6)}
    assert not explains_heldout(*gaps["rotor_em_forces"])
    assert explains_heldout(*gaps["contact_angle"])
    assert _sequential(screens, {}, gaps) == (["rotor_em_forces", "contact_angle"],) * 2
    null = [_screen("outer_race_defect", 33.2, chord=["d"]), _screen("race_waviness", 10.8,
                                                                     chord=["a"]),
            _screen("misalignment", 1.76)]
    found = {"outer_race_defect": {"decrease": 10.2, "best": {}},
             "race_waviness": {"decrease": 2.92, "best": {}}}
    gaps = {"outer_race_defect": (1.211, 1.259), "race_waviness": (1.211, 1.271),
            "misalignment": (1.211, 1.274)}
    assert _sequential(null, found, gaps) == (["outer_race_defect"],) * 2


def test_the_sequential_rule_goes_on_past_a_failed_refit_and_stops_at_three():
    """A refit that failed, or a case without held-out records, has nothing to check
    the bound on: the rule goes on, to the three best by evidence at most (R3's budget),
    and never refits a candidate that no stage with fit records can fit."""
    screens = [_screen(e, 10.0 - i) for i, e in enumerate(
        ("rotor_em_forces", "contact_angle", "race_waviness", "misalignment"))]
    screens.append(_screen("joint_compliance", 50.0))
    no_heldout = dict.fromkeys(("rotor_em_forces", "contact_angle", "race_waviness",
                                "misalignment"), (1.3, None))
    assert _sequential(screens, {}, dict(no_heldout, rotor_em_forces=None),
                       stages=["running"])[0] == ["rotor_em_forces", "contact_angle",
                                                  "race_waviness"]
    # the gate's evidence orders them, a chord's by its profile alone (0 without one)
    chord = [_screen("outer_race_defect", 90.0, chord=["d"])] + screens[:2]
    assert _sequential(chord, {}, dict(no_heldout, outer_race_defect=(1.3, 1.3)),
                       stages=["running"])[0] == ["rotor_em_forces", "contact_angle",
                                                  "outer_race_defect"]


def test_an_unknown_refit_rule_is_a_clear_error():
    from motorjax.fit.job import FitError
    with pytest.raises(FitError, match="refit rule 'best': expected one of"):
        diagnose(load_config(FIT_CONFIG), None, rule="best")


def test_a_running_refit_also_starts_where_the_updating_job_started():
    """The second start of a running refit (motorjax.diagnose.attribute.job_start): the
    class's free running parameters at the main job's [fit.initial] (−30 % unbalance,
    the EM amplitudes ±30 %), not at the base fit's compensating values; the effect's
    fields and the fixed parameters stay where they were."""
    from motorjax.diagnose.attribute import job_start
    from motorjax.fit.model import FitModel

    cfg = load_config(FIT_CONFIG)
    values = {"unbalance_kg_m": 4.76e-5, "tangential_6x_n": 2.11, "radial_8x_n": 2.96,
              "clearance_m": 1.8e-5, "contact_angle.delta_angle_rad": 0.063}
    free = ["unbalance_kg_m", "tangential_6x_n", "radial_8x_n",
            "contact_angle.delta_angle_rad"]
    start = job_start(FitModel.from_config(cfg), cfg.fit, values, free,
                      ("contact_angle.delta_angle_rad",))
    assert start["unbalance_kg_m"] == pytest.approx(9.1e-6, rel=1e-6)
    assert start["tangential_6x_n"] == pytest.approx(2.6, rel=1e-6)
    assert start["radial_8x_n"] == pytest.approx(2.1, rel=1e-6)
    assert start["contact_angle.delta_angle_rad"] == 0.063
    assert start["clearance_m"] == 1.8e-5


def test_the_base_point_is_the_minimum_of_the_diagnosis_features(monkeypatch):
    """The running stage re-minimised on the diagnosis' features (decision 0004): on a
    linear residual r(u) = A u − b in the internal parameters, whose extra rows (the
    defect lines) move the least-squares solution away from the fit's (which saw the
    first rows only), LM from the fit's û lands on the full problem's solution."""
    from motorjax.diagnose import attribute
    from motorjax.fit.settings import FitSettings
    from motorjax.parameters import PARAMETERS

    rng = np.random.default_rng(3)
    a, b = rng.normal(size=(30, 2)), rng.normal(size=30)
    u_fit = np.linalg.lstsq(a[:24], b[:24], rcond=None)[0]          # the job's features
    u_all = np.linalg.lstsq(a, b, rcond=None)[0]
    monkeypatch.setattr(attribute, "stage_residual",
                        lambda fm, stage, data, free, fixed, averages: lambda u: a @ u - b)
    names = ("unbalance_kg_m", "clearance_m")        # log- and linear-transformed alike
    values = {n: float(PARAMETERS[n].to_physical(u)) for n, u in zip(names, u_fit)}
    values["damping_ratio"] = 0.02                                  # fixed: not moved
    stage = {"stage": "running", "free": list(names)}
    moved, record = attribute.rebased(None, None, values, stage, 10,
                                      FitSettings(tolerance=1e-12, edm_tolerance=1e-14), 12)
    # LM stops when the cost falls by less than tol = 1e-12 relative or its estimated
    # distance to the minimum is under 1e-14: the cost is then within ~1e-12 of its
    # minimum and u within ~1e-6
    assert record["cost"] == pytest.approx(0.5 * float((a @ u_all - b) @ (a @ u_all - b)),
                                           rel=1e-11)
    np.testing.assert_allclose(moved.u, u_all, rtol=1e-6)
    np.testing.assert_allclose(moved.r, a @ moved.u - b, rtol=1e-15)
    np.testing.assert_allclose(moved.jac, a, rtol=1e-12)
    fit_cost = 0.5 * float((a @ u_fit - b) @ (a @ u_fit - b))
    assert record["cost"] < record["cost_at_fit"] == pytest.approx(fit_cost, rel=1e-12)
    assert record["values"] == {n: pytest.approx(float(PARAMETERS[n].to_physical(u)),
                                                 rel=1e-12) for n, u in zip(names, moved.u)}


def _step(verdict, gap, refit_gap=None):
    """One forward-selection step as diagnose() keeps it: its verdict, its base gap and
    the named effect's refit gap (noise ratios only)."""
    as_gap = lambda ratios: {"stage_costs": {}, "n_fit": 100,  # noqa: E731
                             "fit_noise_ratio": ratios[0], "heldout_noise_ratio": ratios[1]}
    step = {"verdict": verdict, "gap": as_gap(gap), "refit_gaps": {}}
    if refit_gap is not None:
        step["refit_gaps"][verdict] = as_gap(refit_gap)
    return step


def test_a_named_effect_that_leaves_a_gap_above_the_noise_level_is_flagged_a_stand_in():
    """Named, and the refit leaves the fit records at 3.1× (over the 2× noise test): a
    possible stand-in, named in the report; at 1.4× and 1.3× it explains the gap. With
    two steps, the remainder is the last step's; "unexplained" after a named first step
    leaves that step's class gap."""
    from motorjax.diagnose.job import stand_in

    left = stand_in([_step("misalignment", (5.0, 4.0), (3.1, 1.5))])
    assert left == {"effects": ["misalignment"], "fit_noise_ratio": 3.1,
                    "heldout_noise_ratio": 1.5}
    assert stand_in([_step("misalignment", (5.0, 4.0), (1.4, 1.3))]) is None
    assert stand_in([_step("none", (1.2, 1.1))]) is None
    assert stand_in([_step("unexplained", (5.0, 4.0))]) is None
    two = [_step("joint_compliance", (9.0, 6.0), (3.0, 2.5)),
           _step("unexplained", (3.0, 2.5))]
    assert stand_in(two)["effects"] == ["joint_compliance"]
    words = report.stand_in_words(left)
    assert "Possibly a stand-in" in words and "3.10×" in words and "misalignment" in words
    assert report.stand_in_words(None) == ""
