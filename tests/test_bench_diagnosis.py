"""The diagnosis benchmark's statistics of its null cases (bench/diagnosis.py): the
false-positive rate's exact interval, the screen's gate share and the uniform QQ band."""

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

BENCH = Path(__file__).resolve().parents[1] / "bench"


@pytest.fixture(scope="module")
def bench():
    sys.path.insert(0, str(BENCH))                  # bench/diagnosis.py imports fit_recovery
    try:
        spec = importlib.util.spec_from_file_location("bench_diagnosis", BENCH / "diagnosis.py")
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    finally:
        sys.path.remove(str(BENCH))
    return module


def null_case(p_values):
    return {"effect": None, "screened": {"verdict": "none", "rows": [
        {"effect": f"e{i}", "p_value": p} for i, p in enumerate(p_values)]}}


def test_the_false_positive_interval_is_clopper_pearsons(bench):
    """At k = 0 the exact upper bound is 1 − (α/2)^(1/n): 0.2059 for 16 nulls, the
    interval the family's 16 nulls give (Clopper & Pearson 1934); at k = n the lower
    bound mirrors it; 5 of 20 gives [0.0866, 0.4910] (the exact interval's tables)."""
    assert bench.binomial_interval(0, 16) == [0.0, pytest.approx(1 - 0.025 ** (1 / 16), rel=1e-9)]
    assert bench.binomial_interval(16, 16) == [pytest.approx(0.025 ** (1 / 16), rel=1e-9), 1.0]
    lo, hi = bench.binomial_interval(5, 20)
    assert lo == pytest.approx(0.0866, abs=1e-4) and hi == pytest.approx(0.4910, abs=1e-4)
    assert bench.binomial_interval(0, 0) is None


def test_a_calibrated_screen_passes_its_gate_in_about_its_level_of_nulls(bench):
    """Uniform p-values over 10 candidates pass p < 0.01/10 in 1 − 0.999¹⁰ = 0.995 % of
    nulls; over 4000 drawn nulls the share lies within its binomial 99.9 % range."""
    rng = np.random.default_rng(3)
    n, m = 4000, 10
    share = bench.screen_gate_share([null_case(rng.uniform(size=m)) for _ in range(n)])
    expected = 1 - (1 - bench.SCREEN_LEVEL / m) ** m
    assert abs(share - expected) < 3.3 * np.sqrt(expected * (1 - expected) / n)
    assert bench.screen_gate_share([null_case([0.0009, 0.5]), null_case([0.006, 0.9])]) == 0.5


def test_the_qq_band_is_the_order_statistics_beta_law(bench):
    """The i-th of n uniform order statistics is Beta(i, n+1−i): mean i/(n+1); for
    n = 1 the 95 % band is [0.025, 0.975]; the smallest of 20 has its 2.5 % point at
    1 − 0.975^(1/20)."""
    expected, lo, hi = bench.uniform_qq_band(1)
    assert expected[0] == 0.5 and lo[0] == pytest.approx(0.025) and hi[0] == pytest.approx(0.975)
    expected, lo, hi = bench.uniform_qq_band(20)
    np.testing.assert_allclose(expected, np.arange(1, 21) / 21)
    assert lo[0] == pytest.approx(1 - 0.975 ** (1 / 20), rel=1e-9)
    assert np.all(lo < expected) and np.all(expected < hi)


def test_the_family_holds_five_cases_of_every_effect_sixteen_nulls_and_four_outside(bench):
    """The family's design (issue 44): at least 48 withheld cases, 16 nulls and 4 causes
    outside the library, each with its own noise seed, drawn from the family's name."""
    import motorjax as mj

    cases = bench.family_cases("test", mj.load_config("configs/atlas.toml"))
    effects = [c["effect"] for c in cases]
    causes = [c["cause"] for c in cases if c["cause"]]
    assert len([c for c in cases if c["effect"] is None and not c["cause"]]) == 16
    assert len(effects) - effects.count(None) >= 48
    assert sorted(causes) == ["ball_size_variation"] * 2 + ["weak_magnet"] * 2
    assert all(effects.count(e) == bench.FAMILY_PER_EFFECT for e in bench.NAMES)
    assert len({c["seed"] for c in cases}) == len(cases)
    assert bench.family_cases("test", mj.load_config("configs/atlas.toml"))[0] == cases[0]


def test_the_familys_race_faults_come_from_the_truth_mechanisms(bench):
    """A family's race defects and waviness are made by the rig's truth mechanisms at the
    candidate's drawn magnitude, through a case file's JSON; their truth configs leave the
    candidate out, and the other effects keep the candidate's formula."""
    import json

    import motorjax as mj
    from motorjax.truths.races import OuterRaceSpall, WavinessSpectrum

    cases = json.loads(json.dumps(bench.family_cases("test", mj.load_config("configs/atlas.toml"))))
    truth_cfg = mj.load_config("configs/atlas_truth.toml")
    fit_cfg = mj.load_config("configs/atlas_fit.toml")
    by_effect = {}
    for c in cases:
        by_effect.setdefault(c["effect"], []).append(c)
    spall = by_effect["outer_race_defect"][0]
    m = bench.mechanism_of(spall)
    assert isinstance(m, OuterRaceSpall) and m.depth_m == spall["params"]["depth_m"]
    assert 0.5e-6 <= m.depth_m <= 2e-6 and 0.5e-3 <= m.length_m <= 2e-3
    assert bench.rig_settings(spall).mechanisms == (m,)
    truth, _ = bench.case_configs(spall, truth_cfg, fit_cfg)
    assert "outer_race_defect" not in truth.effects
    waves = bench.mechanism_of(by_effect["race_waviness"][0])
    assert isinstance(waves, WavinessSpectrum) and len(waves.waves) == 23
    misaligned = by_effect["misalignment"][0]
    assert misaligned["mechanism"] is None and bench.rig_settings(misaligned).mechanisms == ()
    truth, _ = bench.case_configs(misaligned, truth_cfg, fit_cfg)
    assert "misalignment" in truth.effects
    rates = bench.top1_by_mechanism([{**spall, "screened": {"verdict": "outer_race_defect"}},
                                     {**misaligned, "screened": {"verdict": "none"}}])
    assert rates == {"outer_race_defect": {"OuterRaceSpall": 1.0},
                     "misalignment": {"candidate": 0.0}}


def test_the_causes_outside_the_library_reach_the_truth_and_are_judged_by_their_own_rule(bench):
    """The weakened magnet adds its EM orders to the truth's config, the oversized ball
    is the rig's mechanism; "unexplained" or a flagged stand-in is right for them, a
    bare name wrong, and they are not counted as nulls."""
    import json

    import motorjax as mj
    from motorjax.truths.races import BallSizeVariation

    cases = json.loads(json.dumps(bench.family_cases("test", mj.load_config("configs/atlas.toml"))))
    magnet = next(c for c in cases if c["cause"] == "weak_magnet")
    ball = next(c for c in cases if c["cause"] == "ball_size_variation")
    truth, model = bench.case_configs(magnet, mj.load_config("configs/atlas_truth.toml"),
                                      mj.load_config("configs/atlas_fit.toml"))
    assert {"weak_magnet_5x", "weak_magnet_7x"} <= {o.name for o in truth.excitation.orders}
    assert not any(o.name.startswith("weak_magnet") for o in model.excitation.orders)
    assert 0.05 <= magnet["params"]["weakness"] <= 0.3
    assert isinstance(bench.mechanism_of(ball), BallSizeVariation)
    judged = lambda verdict, flagged: bench.right_verdict(  # noqa: E731
        {**ball, "screened": {"verdict": verdict, "stand_in": {"effects": [verdict]}
                              if flagged else None}})
    assert judged("unexplained", False) and judged("ball_defect", True)
    assert not judged("ball_defect", False) and not judged("none", False)
    null = next(c for c in cases if c["effect"] is None and not c["cause"])
    run = [{**c, "screened": {"verdict": "none"}} for c in (null, ball)]
    assert bench.null_cases(run) == [run[0]]
