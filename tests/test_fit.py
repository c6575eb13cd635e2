"""Model updating: parameter transforms, loss gradients, resume, bad input, and the
default job on the virtual rig's data (recovery, 1X, held-out records)."""

import json
import math
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import motorjax as mj
from motorjax import ConfigError, load_config
from motorjax.fit import PARAMETERS, FitError, FitSettings, fit
from motorjax.fit.__main__ import main as fit_main
from motorjax.fit.features import measured_spacing_hz
from motorjax.fit.job import (RUNNING_RPM, SPACING_SIGMA_HZ, RunningTarget,
                              frf_pairs, model_features, spectrum_record, stages_to_run,
                              frf_stage_residual, running_residual, running_stage_residual)
from motorjax.fit.model import FitModel
from motorjax.fit.running_records import raw_records
from motorjax.io import FIT, read_set
from motorjax.errors import InputError
from motorjax.rig import RigSettings
from motorjax.rig.acquisition import running_spectrum

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / "configs" / "atlas.toml"
DATA = ROOT / "data" / "atlas_rig"


@pytest.fixture(scope="module")
def cfg():
    return load_config(CONFIG)


@pytest.fixture(scope="module")
def data():
    return read_set(DATA)


@pytest.fixture(scope="module")
def fm(cfg):
    return FitModel.from_config(cfg)


@pytest.fixture(scope="module")
def frf_data(data):
    """The rig set without its running records: fits of the FRF stages, whose before/after
    metrics then need no simulation."""
    from motorjax.io import MeasurementSet
    return MeasurementSet("frf_only", tuple(r for r in data.records
                                            if r.kind in ("frf", "coherence")), data.nodes)


def test_the_transforms_derivative_is_the_closed_form_and_finite_when_saturated():
    """dp/du of p = lo + (hi − lo) σ(u) is (hi − lo) σ(1 − σ); of the log transform
    p = exp(ln lo + (ln hi − ln lo) σ(u)) it is p (ln hi − ln lo) σ(1 − σ), to rounding
    (1e-12); at |u| = 40 it is finite and ≥ 0."""
    for p in PARAMETERS.values():
        for u in (-3.0, 0.0, 1.7):
            s = 1.0 / (1.0 + math.exp(-u))
            if p.transform == "log":
                expected = float(p.to_physical(u)) * math.log(p.hi / p.lo) * s * (1 - s)
            else:
                expected = (p.hi - p.lo) * s * (1 - s)
            assert p.dp_du(u) == pytest.approx(expected, rel=1e-12), p.name
        for u in (-40.0, 40.0):
            assert math.isfinite(p.dp_du(u)) and p.dp_du(u) >= 0.0


def test_an_effect_magnitude_has_its_null_at_its_lower_bound_and_an_angle_has_not():
    """The effect fields on a log range (compliances, masses, depths, forces) start at
    their null; the linear ones (angles, a contact-angle change) and the model's own
    parameters do not."""
    assert PARAMETERS["joint_compliance.kt_compliance_m3_per_n"].null_is_lower_bound
    assert PARAMETERS["outer_race_defect.depth_m"].null_is_lower_bound
    assert not PARAMETERS["outer_race_defect.angle_rad"].null_is_lower_bound
    assert not PARAMETERS["contact_angle.delta_angle_rad"].null_is_lower_bound
    assert not PARAMETERS["armature_modulus_pa"].null_is_lower_bound      # log, not an effect


def test_transforms_round_trip_and_keep_inside_bounds():
    for p in PARAMETERS.values():
        mid = math.sqrt(p.lo * p.hi) if p.transform == "log" and p.lo > 0 else 0.5 * (p.lo + p.hi)
        assert float(p.to_physical(p.to_internal(mid))) == pytest.approx(mid, rel=1e-12, abs=1e-15)
        for u in (-40.0, 40.0):
            v = float(p.to_physical(jnp.asarray(u)))
            assert p.lo <= v <= p.hi and p.at_bound(v)
            # a fitted value on its bound has an internal variable that maps back to it
            back = float(p.to_physical(jnp.asarray(p.to_internal(v, closed=True))))
            assert back == pytest.approx(v, rel=1e-12, abs=1e-15 * abs(p.hi))
        with pytest.raises(InputError, match=p.name):
            p.to_internal(p.hi * 2 if p.hi > 0 else 1.0)
        with pytest.raises(InputError, match=p.name):        # a start must lie inside
            p.to_internal(p.hi)


def test_lscf_identifies_the_modes_of_a_two_mode_frf_through_a_window():
    """sdypy-EMA's LSCF on an analytic inertance (two modes 1.6 octaves apart, one
    near the band's upper edge) seen through an exponential window e^(−t/τ), i.e. at
    s = iω + 1/τ: f_n within 0.1 % and, corrected for the window, ζ within 2 %
    (the poles of a noise-free rational FRF are exact up to the fit's conditioning)."""
    from motorjax.fit.modal import identify_modes

    f = np.arange(0.0, 3200.5, 1.0)
    tau = 1.0 / np.log(100.0)
    s = 2j * np.pi * f + 1.0 / tau
    fn, zeta = np.array([500.0, 3100.0]), np.array([0.02, 0.01])
    wn = 2 * np.pi * fn
    h = s**2 * np.sum(1.0 / (s[:, None]**2 + 2 * zeta * wn * s[:, None] + wn**2), axis=1)
    modes = identify_modes(f, h, window_s=tau)
    np.testing.assert_allclose([m.frequency_hz for m in modes], fn, rtol=1e-3)
    np.testing.assert_allclose([m.damping_ratio for m in modes], zeta, rtol=0.02)
    near = identify_modes(f, h, window_s=tau, near_hz=[3090.0, 510.0])
    np.testing.assert_allclose([m.frequency_hz for m in near], fn[::-1], rtol=1e-3)


def _fd_check(residual, u0, rel=0.02):
    jac = np.asarray(jax.jacfwd(residual)(jnp.asarray(u0)))
    h = 1e-5
    for i in range(len(u0)):
        e = np.zeros(len(u0))
        e[i] = h
        fd = (np.asarray(residual(jnp.asarray(u0 + e))) - np.asarray(residual(jnp.asarray(u0 - e)))) / (2 * h)
        g_ad, g_fd = jac[:, i], fd
        assert np.all(np.isfinite(g_ad))
        big = np.abs(g_fd) > 0.05 * np.abs(g_fd).max()
        np.testing.assert_allclose(g_ad[big], g_fd[big], rtol=rel)


def test_frf_loss_gradient_matches_finite_differences(fm, data):
    names = ["armature_modulus_pa", "steel_modulus_pa", "damping_ratio"]
    values = fm.initial_values()
    fixed = {k: jnp.asarray(v) for k, v in values.items() if k not in names}
    res = frf_stage_residual(fm, frf_pairs(data, ("stator",), "fit"), names, fixed, 10)
    u0 = np.asarray([PARAMETERS[n].to_internal(values[n] * 1.1) for n in names])
    _fd_check(res, u0)


@pytest.mark.slow
def test_frf_loss_gradient_wrt_effect_parameters_matches_finite_differences(data):
    """Effect fields are updating parameters: the assembly stage of configs/atlas_fit.toml."""
    fm_fx = FitModel.from_config(load_config(ROOT / "configs" / "atlas_fit.toml"))
    names = ["damping_ratio", "lamination_damping.loss_factor",
             "joint_compliance.kt_compliance_m3_per_n"]
    values = fm_fx.initial_values()
    fixed = {k: jnp.asarray(v) for k, v in values.items() if k not in names}
    res = frf_stage_residual(fm_fx, frf_pairs(data, ("assembly",), "fit"), names, fixed, 10)
    u0 = np.asarray([PARAMETERS[n].to_internal(values[n]) for n in names])
    # the loss ½‖r‖² (what the fit descends): at a near-degenerate assembly mode pair a few
    # single lines (3 of 4944) follow the broadened eigen-derivative, not the exact one
    loss = lambda u: 0.5 * jnp.sum(res(u) ** 2)  # noqa: E731
    g_ad = np.asarray(jax.grad(loss)(jnp.asarray(u0)))
    h = 1e-5
    g_fd = np.array([(float(loss(jnp.asarray(u0 + h * e))) - float(loss(jnp.asarray(u0 - h * e))))
                     / (2 * h) for e in np.eye(len(u0))])
    assert np.all(np.isfinite(g_ad))
    np.testing.assert_allclose(g_ad, g_fd, rtol=0.02)


@pytest.mark.slow
def test_running_loss_gradient_matches_finite_differences_and_is_finite_at_zero_clearance(cfg, data):
    """The forward-mode derivative J·d of the running residual (what the fit's jacfwd
    builds column by column) against a central difference along one random direction d,
    as ``jax.test_util.check_grads`` does: every column is checked at once (a wrong
    column moves J·d unless d's weights cancel it exactly) for one tangent instead of
    five; then at zero clearance J·d is finite, so every column is."""
    # a non-structural effect's field too (re-applied to the motor at each evaluation)
    fm = FitModel.from_config(mj.with_effect(cfg, "misalignment", force_2x_n=0.5))
    values = fm.initial_values()
    target = RunningTarget.from_record(spectrum_record(data, RUNNING_RPM, "fit"))
    names = ["unbalance_kg_m", "tangential_6x_n", "radial_8x_n", "misalignment.force_2x_n",
             "clearance_m"]
    fixed = {k: jnp.asarray(v) for k, v in values.items() if k not in names}
    residual = jax.jit(running_residual(fm, target, names, fixed))
    u0 = np.asarray([PARAMETERS[n].to_internal(values[n] * 1.2) for n in names])
    d = np.random.default_rng(0).uniform(0.5, 1.0, len(names)) * np.array([1, -1, 1, -1, 1])
    jvp = jax.jit(lambda u: jax.jvp(residual, (u,), (jnp.asarray(d),))[1])
    h = 1e-5
    fd = (np.asarray(residual(jnp.asarray(u0 + h * d)))
          - np.asarray(residual(jnp.asarray(u0 - h * d)))) / (2 * h)
    g_ad = np.asarray(jvp(jnp.asarray(u0)))
    assert np.all(np.isfinite(g_ad))
    big = np.abs(fd) > 0.05 * np.abs(fd).max()
    np.testing.assert_allclose(g_ad[big], fd[big], rtol=0.02)
    # the clearance bound 0 is reached only as u → −∞; there the Jacobian stays finite
    u_edge = u0.copy()
    u_edge[-1] = -30.0
    assert np.all(np.isfinite(np.asarray(jvp(jnp.asarray(u_edge)))))


def _components_only(cfg, max_iterations=6):
    free = ("armature_modulus_pa", "steel_modulus_pa", "damping_ratio")
    return FitSettings(free=free, initial={"armature_modulus_pa": 8.34e9,
                                           "steel_modulus_pa": 2.272e11, "damping_ratio": 0.026},
                       max_iterations=max_iterations)


@pytest.mark.slow
def test_an_interrupted_job_resumes_to_the_same_parameters(cfg, frf_data, tmp_path):
    """Killed in its first local fit, resumed from the checkpoint: the same result. With
    the start search, so that the checkpoint must also record which of the three starts
    ran (a fit without the search is the one-start case of the same loop); on the KT
    cover's moduli, whose grid is the cheapest."""
    data = frf_data
    settings = FitSettings(
        free=("kt_modulus_pa", "kt_skirt_modulus_pa", "damping_ratio"),
        initial={"kt_modulus_pa": 3.52e10, "kt_skirt_modulus_pa": 5.13e9}, max_iterations=6)
    full = fit(cfg, data, settings=settings, out_dir=tmp_path / "full", search=True,
               progress=lambda *_: None)

    class Killed(Exception):
        pass


    def dying(msg):
        if "iteration 2," in str(msg):
            raise Killed
    (tmp_path / "cut").mkdir()
    with pytest.raises(Killed):
        fit(cfg, data, settings=settings, out_dir=tmp_path / "cut", search=True, progress=dying)
    ckpt = json.loads((tmp_path / "cut" / ".checkpoint.json").read_text())
    assert ckpt["lm"]["iteration"] >= 1
    resumed = fit(cfg, data, settings=settings, out_dir=tmp_path / "cut", resume=True, search=True,
                  progress=lambda *_: None)
    for name, p in full.parameters.items():
        assert resumed.parameters[name]["value"] == pytest.approx(p["value"], rel=1e-10)


def test_bad_inputs_give_clear_errors_and_no_outputs(cfg, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(f'base = "{CONFIG}"\n[fit]\nfree = ["armature_modulus", "damping_ratio"]\n')
    with pytest.raises(ConfigError, match="unknown parameter 'armature_modulus'"):
        load_config(bad)
    bad.write_text(f'base = "{CONFIG}"\n[fit.initial]\nclearance_m = 1e-3\n')
    with pytest.raises(ConfigError, match="fit.initial.clearance_m"):
        load_config(bad)
    # a set without a fit spectrum of the motor, which the running parameters need
    from motorjax.io import MeasurementSet, write_set
    full = read_set(DATA)
    frfs = tuple(r for r in full.records if r.kind in ("frf", "coherence"))
    write_set(tmp_path / "frf_only", MeasurementSet("frf_only", frfs, full.nodes))
    with pytest.raises(FitError, match="has no spectrum of the motor with role fit"):
        fit(cfg, read_set(tmp_path / "frf_only"), settings=FitSettings(), progress=lambda *_: None)
    # a free field of an effect the config does not switch on
    with pytest.raises(FitError, match=r"does not switch the effect on: add an \[effects.joint_compliance\]"):
        fit(cfg, full, settings=FitSettings(free=("joint_compliance.kt_compliance_m3_per_n",)),
            progress=lambda *_: None)
    # the CLI: one-line error, exit 2, no fit.json
    from motorjax.cli import run
    out = tmp_path / "out"
    (tmp_path / "broken").mkdir()
    assert run(fit_main, [str(CONFIG), "--data", str(tmp_path / "broken"), "--out", str(out)]) == 2
    assert not (out / "fit.json").exists()


@pytest.mark.slow
def test_a_fit_stopped_by_the_iteration_cap_says_so(cfg, frf_data):
    settings = _components_only(cfg, max_iterations=1)
    res = fit(cfg, frf_data, settings=settings, search=False, progress=lambda *_: None)
    assert res.converged is False
    assert any("did not converge" in m and "iteration cap" in m for m in res.messages)
    assert res.to_json()["converged"] is False


@pytest.mark.slow
def test_a_gaussian_prior_pulls_a_parameter_by_its_weight(cfg, frf_data, tmp_path):
    """A tight prior (0.01 % std) at 8 GPa outweighs the stator FRFs, which alone give
    6.415 GPa (the truth); the prior's residual is (E − mean)/std."""
    base = _components_only(cfg)
    settings = FitSettings(free=base.free, initial=base.initial, max_iterations=6,
                           prior={"armature_modulus_pa": (8.0e9, 8.0e5)})
    res = fit(cfg, frf_data, settings=settings, search=False, progress=lambda *_: None)
    e = res.parameters["armature_modulus_pa"]["value"]
    assert e == pytest.approx(8.0e9, rel=0.01) and abs(e / 6.415005e9 - 1) > 0.2
    bad = tmp_path / "prior.toml"
    bad.write_text(f'base = "{CONFIG}"\n[fit.prior]\nradial_16x_n = [1.0, 0.0]\n')
    with pytest.raises(ConfigError, match="fit.prior.radial_16x_n"):
        load_config(bad)


@pytest.mark.slow
def test_a_parameter_the_data_cannot_see_gets_null_std_and_correlations(cfg, frf_data):
    """The screws exist only in the assemblies: the components' FRFs have zero
    sensitivity to their modulus. Its std and correlations are null (undefined), not 0,
    and the job says the data do not determine it."""
    settings = FitSettings(free=("armature_modulus_pa", "screw_modulus_pa"),
                           initial={"armature_modulus_pa": 7.0e9}, max_iterations=2)
    res = fit(cfg, frf_data, settings=settings, search=False, progress=lambda *_: None)
    stage = res.stages[0]
    assert stage["unseen"] == ["screw_modulus_pa"]
    assert res.parameters["screw_modulus_pa"]["std"] is None
    assert res.parameters["armature_modulus_pa"]["std"] > 0
    corr = stage["correlation"]
    assert corr[0][1] is None and corr[1][0] is None and corr[0][0] == pytest.approx(1.0)
    assert any("do not determine ['screw_modulus_pa']" in m for m in res.messages)
    json.dumps(res.to_json(), allow_nan=False)                 # valid JSON: null, not NaN


def _with_fit_speeds(data, rpms):
    """``data`` with the motor spectra at ``rpms`` given role fit, the others held out."""
    import dataclasses

    return dataclasses.replace(data, records=tuple(
        dataclasses.replace(r, role="fit" if r.rpm in rpms else "heldout")
        if r.kind == "spectrum" and r.part == "motor" else r for r in data.records))


def test_the_running_stage_fits_every_spectrum_with_role_fit(cfg, data):
    """S1 alone on the shipped set; with 8500 RPM given role fit too, both (slowest
    first); with 8500 RPM alone, the running stage still runs on it."""
    assert [r.rpm for r in raw_records(data, cfg, FIT)] == [10000.0]
    assert [r.rpm for r in raw_records(_with_fit_speeds(data, (8500.0, 10000.0)), cfg, FIT)] == \
        [8500.0, 10000.0]
    only_8500 = _with_fit_speeds(data, (8500.0,))
    assert "running" in [stage.name for _, stage, _ in stages_to_run(cfg, cfg.fit, only_8500)]
    with pytest.raises(FitError, match="has no spectrum of the motor with role fit"):
        stages_to_run(cfg, cfg.fit, _with_fit_speeds(data, ()))


@pytest.mark.slow
def test_a_second_fitted_speed_adds_its_features_to_the_running_stage(fm, data):
    """With 8500 RPM given role fit, the running stage's residual is the 8500 RPM
    spectrum's features then S1's, each as fitted alone."""
    two = _with_fit_speeds(data, (8500.0, 10000.0))
    targets = [RunningTarget.from_record(r) for r in raw_records(two, fm.cfg, FIT)]
    values = fm.initial_values()
    names = ["unbalance_kg_m"]
    fixed = {k: jnp.asarray(v) for k, v in values.items() if k not in names}
    u = jnp.asarray([PARAMETERS["unbalance_kg_m"].to_internal(values["unbalance_kg_m"])])
    both = np.asarray(running_stage_residual(fm, targets, names, fixed)(u))
    alone = [np.asarray(running_residual(fm, t, names, fixed)(u)) for t in targets]
    assert both.size == sum(a.size for a in alone) > 2 * 19        # the orders at each speed
    np.testing.assert_array_equal(both, np.concatenate(alone))


def test_a_spectrum_on_another_frequency_grid_is_an_error_not_a_cut(fm, data):
    """The features sum the same bins on both sides; a 0.5 Hz measured grid against the
    model's 1 Hz one is refused before any simulation, naming the record."""
    import dataclasses

    rec = spectrum_record(data, RUNNING_RPM, "fit")
    half = dataclasses.replace(rec, x=0.5 * rec.x, id="half-grid")
    target = RunningTarget.from_record(half)
    with pytest.raises(FitError, match=r"record 'half-grid': measured on a 0.5 Hz grid .* "
                                       r"the model's spectrum has a 1 Hz grid"):
        model_features(fm, fm.initial_values(), target)
    uneven = dataclasses.replace(rec, x=rec.x ** 1.01, id="uneven")
    with pytest.raises(FitError, match="uniform grid"):
        RunningTarget.from_record(uneven)
    # a spectrum with no line beside 2X at all (monotonic there): an error naming it
    flat = dataclasses.replace(rec, data=np.linspace(1.0, 2.0, rec.x.size), id="flat")
    with pytest.raises(FitError, match=r"record 'flat' \(10000 RPM\): sideband search around "
                                       r"2X = 333.333 Hz: no spectral line between"):
        RunningTarget.from_record(flat)


def test_a_density_factor_moves_the_fitted_parts_modes_as_the_config_does(cfg, fm):
    """The part density factors are parameters (held fixed, or considered): in the fit
    model ρ → 1.02 ρ on the stator's materials gives the same modes as a config with
    stator_density_scale = 1.02 (every mode × 1/√1.02), and a finite derivative."""
    import dataclasses

    heavy = dataclasses.replace(cfg, flexbody=dataclasses.replace(cfg.flexbody,
                                                                  stator_density_scale=1.02))
    f0 = np.asarray(fm.part_body("stator", {}).omega)
    f1 = np.asarray(fm.part_body("stator", {"stator_density_scale": jnp.float64(1.02)}).omega)
    f_cfg = np.asarray(FitModel.from_config(heavy).part_body("stator", {}).omega)
    elastic = f0 > 2 * np.pi * 100
    np.testing.assert_allclose(f1[elastic], f0[elastic] / np.sqrt(1.02), rtol=1e-9)
    np.testing.assert_allclose(f1, f_cfg, rtol=1e-9)
    np.testing.assert_allclose(np.asarray(fm.part_body("KT", {"stator_density_scale": 1.02}).omega),
                               np.asarray(fm.part_body("KT", {}).omega), rtol=1e-12)
    d = jax.grad(lambda s: fm.part_body("stator", {"stator_density_scale": s}).omega[8])(1.0)
    assert np.isfinite(float(d)) and float(d) < 0


def test_the_consider_covariance_covers_a_fixed_parameter_known_only_to_its_std():
    """A straight line y = a·x + θ·x² + noise, fitted for a with θ held at θ₀ while the
    truth draws θ ~ N(θ₀, σ_θ²): the noise-only σ covers the truth far less than the
    nominal 95 % within ±2σ; with the consider term S σ_θ² Sᵀ (S = −(JᵀJ)⁻¹ Jᵀ J_θ)
    it covers 95 % (± 3 binomial standard errors of 4000 draws, 1 %)."""
    from motorjax.fit.job import consider_covariance

    rng = np.random.default_rng(0)
    x = np.linspace(0.0, 1.0, 50)
    sigma, sigma_theta, a_true = 0.01, 0.05, 1.0
    j, j_theta = x[:, None] / sigma, (x ** 2)[:, None] / sigma
    info = np.linalg.inv(j.T @ j)
    var_total = info[0, 0] + consider_covariance(j, j_theta, [sigma_theta])[0, 0]
    hits_noise, hits_total = 0, 0
    for _ in range(4000):
        theta = rng.normal(0.0, sigma_theta)
        y = a_true * x + theta * x ** 2 + rng.normal(0.0, sigma, x.size)
        a_hat = float((info @ j.T @ (y / sigma))[0])           # LS with θ held at θ₀ = 0
        hits_noise += abs(a_hat - a_true) <= 2 * np.sqrt(info[0, 0])
        hits_total += abs(a_hat - a_true) <= 2 * np.sqrt(var_total)
    assert hits_noise / 4000 < 0.5
    assert hits_total / 4000 == pytest.approx(0.9545, abs=0.01)


@pytest.mark.parametrize("table, match", [
    ("armature_modulus_pa = 1e9", "fit.consider.armature_modulus_pa': a considered parameter "
                                  "must be a known parameter that is not in fit.free"),
    ("screw_modulus_pa = -1e9", "fit.consider.screw_modulus_pa': expected its std > 0"),
    ("no_such_thing = 0.01", "fit.consider.no_such_thing'")])
def test_a_considered_parameter_must_be_known_fixed_and_have_a_positive_std(tmp_path, table,
                                                                            match):
    bad = tmp_path / "consider.toml"
    bad.write_text(f'base = "{ROOT / "configs" / "atlas_fit.toml"}"\n[fit.consider]\n{table}\n')
    with pytest.raises(ConfigError, match=match):
        load_config(bad)


def test_the_damping_model_error_counts_each_mode_once_and_pools_the_scatter():
    """One mode seen by two records of one structure counts once; an assembly stage that
    sees one mode gets the scatter of every mode identified so far, s_ζ/√1."""
    from motorjax.fit.modal import distinct_damping, mean_damping_error

    one_mode = {"a": [[1759.0, 0.0215]], "b": [[1758.7, 0.0217]]}
    assert distinct_damping(one_mode) == pytest.approx([0.0216])
    earlier = [0.0144, 0.0198, 0.0162, 0.0243, 0.0166, 0.0200, 0.0283, 0.0157]
    s = np.std(earlier + [0.0216], ddof=1)
    assert mean_damping_error([0.0216], earlier) == pytest.approx(s)
    assert mean_damping_error(earlier, []) == pytest.approx(np.std(earlier, ddof=1) / np.sqrt(8))
    assert mean_damping_error([0.02, 0.03], []) is None          # too few to tell a scatter


def test_the_sideband_spacing_weight_is_the_estimators_own_error_on_the_rigs_grid():
    """SPACING_SIGMA_HZ against what it stands for: the RMS error of the measured 2X
    sideband spacing (parabola through the peak bin, Hann, 1 Hz grid) over random
    sub-bin positions of the three lines, through the rig's own analyser chain (its
    averages, tacho jitter and sensor noise; sidebands 20 dB under the carrier, Fig. 5.4).
    The weight may not claim more precision than the estimator has, nor under-weight the
    residual by more than 2x."""
    rig = RigSettings()
    rng = np.random.default_rng(7)
    fs = rig.running.analyser_hz
    t = np.arange(int(fs)) / fs                        # 1 s: the 1 Hz grid of the rig
    errors = []
    for _ in range(100):
        rpm = RUNNING_RPM + rng.uniform(-30.0, 30.0)
        ratio = rng.uniform(0.03, 0.09)                # spacing / shaft frequency
        speeds = rpm + rig.tacho_jitter_rpm * rng.standard_normal(rig.averages)
        lines = ((0, 1.0), (-1, 0.1), (1, 0.1))       # 2X and its sidebands, 20 dB under
        signals = [sum(a * np.cos(2 * np.pi * (2 + k * ratio) * (s / 60) * t
                                  + rng.uniform(0, 2 * np.pi)) for k, a in lines)
                   for s in speeds]
        freq, amp = running_spectrum(np.asarray(signals), fs, rng, rig.running)
        errors.append(measured_spacing_hz(freq, amp, rpm / 60) - ratio * rpm / 60)
    rms = float(np.sqrt(np.mean(np.square(errors))))
    assert SPACING_SIGMA_HZ / 2 <= rms <= SPACING_SIGMA_HZ, rms


def test_the_stopping_rules_are_read_from_the_fit_table(tmp_path):
    """fit.edm_tolerance: Minuit's 2e-4 [χ²] by default (decision 0007), a positive
    number when given; anything else is a one-line error naming the key."""
    from motorjax.least_squares import MINUIT_EDM

    assert load_config(CONFIG).fit.edm_tolerance == MINUIT_EDM == 2e-4
    given = tmp_path / "edm.toml"
    given.write_text(f'base = "{CONFIG}"\n[fit]\nedm_tolerance = 1e-6\n')
    assert load_config(given).fit.edm_tolerance == 1e-6
    for bad in ("0.0", "-1e-4", '"small"', "true"):
        given.write_text(f'base = "{CONFIG}"\n[fit]\nedm_tolerance = {bad}\n')
        with pytest.raises(ConfigError, match=r"fit.edm_tolerance': expected a positive number"):
            load_config(given)
