"""Model updating away from its development data (issue 13): the start search that
finds the global basin, and the noise-level test that says when a fit did not fit.

The data are hammer FRFs from the virtual rig's higher-fidelity twin (scattered modal
damping, all reduced modes, the sensor mass), made here for truths the shipped data
set does not have."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from motorjax import load_config
from motorjax.fit import FitSettings, fit
from motorjax.fit.model import FitModel
from motorjax.io import MeasurementSet, read_set
from motorjax.rig import HAMMER_TESTS, hammer_record, mean_damping
from motorjax.rig.acquisition import window_time_constant_s

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parent.parent
FIT_CONFIG = ROOT / "configs" / "atlas_fit.toml"
TRUTH = ROOT / "configs" / "atlas_truth.toml"


def _hammer_set(cfg, parts, seed=3) -> MeasurementSet:
    records = []
    for part, resp, ref, role in HAMMER_TESTS:
        if part in parts:
            records.extend(hammer_record(cfg, part, resp, ref, role, seed))
    nodes = read_set(ROOT / "data" / "atlas_rig").nodes
    return MeasurementSet("hard", tuple(records), nodes, True, "",
                          window_time_constant_s())


@pytest.fixture(scope="module")
def hard_case():
    """A truth whose stator modes sit ≥ 15 % above the job's start, with half its damping."""
    base = load_config(TRUTH)
    model = load_config(FIT_CONFIG)
    start = {"armature_modulus_pa": 3.6e9,
             "steel_modulus_pa": 1.52e11, "damping_ratio": 0.02}
    truth_fb = dataclasses.replace(base.flexbody, damping_ratio=0.01,
                                   armature_modulus_pa=model.flexbody.armature_modulus_pa,
                                   steel_modulus_pa=2.2e11)
    truth = dataclasses.replace(base, flexbody=truth_fb)
    fm_truth, fm_start = FitModel.from_config(truth), FitModel.from_config(model)
    f_truth = np.asarray(fm_truth.part_body("stator", {}).omega)
    f_start = np.asarray(fm_start.part_body("stator", start).omega)
    elastic = f_truth > 2 * np.pi * 100
    first = np.argmin(np.where(elastic, f_truth, np.inf))
    offset = f_truth[first] / f_start[first] - 1
    # one fitted ζ for every mode: the start search is what this case tests, and one ζ
    # stands for the mean of the truth's ζ over the stator's modes in the FRF band (with
    # damping per mode the fitted ζ is the unpaired modes' alone)
    settings = FitSettings(free=("armature_modulus_pa", "steel_modulus_pa", "damping_ratio"),
                           initial=start, max_iterations=25, damping="single")
    zeta = mean_damping(truth, ("stator",))
    return model, _hammer_set(truth, ("stator",)), settings, truth_fb, zeta, offset


def test_a_hard_case_is_recovered_from_the_default_start(hard_case):
    model, data, settings, truth, zeta, offset = hard_case
    assert offset > 0.15                                  # the case is as hard as stated
    res = fit(model, data, settings=settings, progress=lambda *_: None)
    p = res.parameters
    assert res.converged, res.messages
    # issue 5's tolerances: moduli 3 %, damping 20 % of the truth's mean ζ
    assert p["armature_modulus_pa"]["value"] == pytest.approx(truth.armature_modulus_pa, rel=0.03)
    assert p["steel_modulus_pa"]["value"] == pytest.approx(truth.steel_modulus_pa, rel=0.03)
    assert p["damping_ratio"]["value"] == pytest.approx(zeta, rel=0.20)
    assert res.stages[0]["noise_ratio"] < 2.0


def test_a_welded_model_on_data_with_compliant_joints_is_reported_as_not_fitting():
    """configs/atlas.toml's model class (welded covers, no sensor, no lamination damping)
    on the assembly FRFs of the twin with compliant joints: the assembly stage can only
    move the damping, ends far above the noise level, and says it is model form."""
    welded = load_config(ROOT / "configs" / "atlas.toml")
    data = _hammer_set(load_config(TRUTH), ("assembly",))
    res = fit(welded, data, settings=FitSettings(free=("damping_ratio",)),
              progress=lambda *_: None)
    stage = res.stages[0]
    assert stage["stage"] == "assembly"
    assert stage["noise_ratio"] > 2.0
    assert not res.converged
    assert any("model class cannot fit" in m for m in res.messages)
