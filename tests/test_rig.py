"""The virtual rig: acquisition chain (H1, coherence, hammer FRFs), reproducibility,
and the default data set with its measured Campbell diagram."""

import dataclasses
from pathlib import Path

import jax.numpy as jnp
import numpy as np
import pytest

from motorjax.load import atlas_config

from motorjax import load_config
from motorjax.flexbody.housing import modal_damping
from motorjax.io import read_set, write_set
from motorjax.assemble import motor_from_config
from motorjax.rig import RigSettings, hammer_record, jittered_speeds, measure, part_body, \
    running_records
from motorjax.rig.fidelity import differing_axes
from motorjax.simulate import sweep
from motorjax.rig.acquisition import HammerSettings, hammer_test
from motorjax.errors import InputError

ROOT = Path(__file__).resolve().parent.parent
TRUTH = ROOT / "configs" / "atlas_truth.toml"
DATA = ROOT / "data" / "atlas_rig"


def _sdof(f_n=900.0, zeta=0.02, m=0.3, window_tau=None):
    """Inertance s²/(m(s² + 2ζω_n s + ω_n²)) at s = iω, or, seen through an exponential
    window e^(−t/τ), at s = iω + 1/τ (the windowed impulse response's transform)."""
    def inertance(f):
        s = 2j * np.pi * np.asarray(f) + (0.0 if window_tau is None else 1.0 / window_tau)
        wn = 2 * np.pi * f_n
        return s**2 / (m * (s**2 + 2 * zeta * wn * s + wn**2))
    return inertance


def test_h1_converges_to_a_known_frf_as_averages_grow():
    h = _sdof()
    errors = []
    for n in (2, 8, 64):
        s = HammerSettings(averages=n, response_noise_m_s2=2.0, exp_end=0.5)
        f, h1, coh = hammer_test(h, np.random.default_rng(1), s)
        band = (f > 200) & (f < 3000)
        tau = -s.record_s / np.log(s.exp_end)
        exact = _sdof(window_tau=tau)(f)
        errors.append(np.median(np.abs(h1[band] / exact[band] - 1)))
        # the error is the random error the coherence predicts, ε = √(1−γ²)/(|γ|√(2N))
        # (Bendat & Piersol 2010, Eq. 9.73): no bias is left once the window is modelled
    assert errors[0] > errors[1] > errors[2]
    eps = np.sqrt(1 - coh[band]) / (np.sqrt(coh[band]) * np.sqrt(2 * n))   # at N = 64
    assert errors[-1] < 2.0 * np.median(eps)


def test_coherence_is_near_one_at_high_snr():
    s = HammerSettings(averages=10, force_noise_n=1e-4, response_noise_m_s2=1e-4)
    f, _, coh = hammer_test(_sdof(), np.random.default_rng(0), s)
    band = (f > 100) & (f < 3000)
    assert np.min(coh[band]) > 0.99


def test_hammer_frf_of_a_part_matches_the_model_frf_within_noise():
    cfg = load_config(TRUTH)
    body = part_body(cfg, "KT", "KT hammer")
    s = HammerSettings()
    tau = -s.record_s / np.log(s.exp_end)
    windowed = dataclasses.replace(body, zeta=body.zeta + 1.0 / (body.omega * tau))
    frf = lambda b: (lambda f: b.frf(2 * np.pi * jnp.asarray(f), "KT hammer", "z",  # noqa: E731
                                     "KT hammer", "z"))
    f, h1, coh = hammer_test(frf(body), np.random.default_rng(3), s)
    model = np.asarray(frf(windowed)(f))
    good = (coh > 0.98) & (f > 100)
    assert good.sum() > 0.5 * f.size
    # 5 %: |Ĥ1|'s random error at γ² > 0.98 over 10 averages is √((1−γ²)/(2nγ²)) < 3.2 %
    # (Bendat & Piersol Eq. 9.73), plus the force window's leakage near the peaks
    np.testing.assert_allclose(np.abs(h1[good]), np.abs(model[good]), rtol=0.05)


TINY = RigSettings(hammer=HammerSettings(averages=3), averages=2,
                   hammer_tests=(("KT", "KT hammer:z", "KT hammer:z", "fit"),),
                   other_rpm=(), runup_rpm=(9000.0, 10000.0))


def test_a_fit_speed_must_be_one_the_rig_measures():
    with pytest.raises(InputError, match=r"fit_rpm \[9000.0\] are not measured; expected "
                                         r"speeds among other_rpm \[7000.0, 8500.0\]"):
        RigSettings(fit_rpm=(9000.0,)).for_config(atlas_config())   # the config's heldout_rpm
    with pytest.raises(InputError, match=r"fit_rpm \[9000.0\] are not measured"):
        RigSettings(other_rpm=(7000.0,), fit_rpm=(9000.0,))


@pytest.mark.slow
def test_the_speeds_in_fit_rpm_get_role_fit_and_the_others_stay_held_out():
    settings = dataclasses.replace(TINY, other_rpm=(8000.0, 9000.0), fit_rpm=(9000.0,),
                                   runup_rpm=())
    mset, _ = measure(TRUTH, seed=0, settings=settings, progress=lambda *_: None)
    roles = {r.rpm: r.role for r in mset.records if r.kind == "spectrum"}
    assert roles == {8000.0: "heldout", 9000.0: "fit", 10000.0: "fit"}


@pytest.fixture(scope="module")
def tiny_sets(tmp_path_factory):
    out = {}
    for tag, seed in (("a", 0), ("b", 0), ("c", 1)):
        folder = tmp_path_factory.mktemp(tag)
        mset, _ = measure(TRUTH, seed=seed, settings=TINY, progress=lambda *_: None)
        write_set(folder, mset, file_of=lambda r: f"{r.kind}_{r.part}.uff")
        out[tag] = folder
    return out


@pytest.mark.slow
def test_same_seed_gives_identical_files(tiny_sets):
    a, b = tiny_sets["a"], tiny_sets["b"]
    names = sorted(p.name for p in a.iterdir())
    assert names == sorted(p.name for p in b.iterdir())
    for name in names:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name


@pytest.mark.slow
def test_different_seeds_differ_only_by_the_random_parts(tiny_sets):
    a, c = read_set(tiny_sets["a"]), read_set(tiny_sets["c"])
    assert [r.id for r in a.records] == [r.id for r in c.records]
    assert a.nodes == c.nodes
    s_a, s_c = a.get("spectrum/10000"), c.get("spectrum/10000")
    assert not np.array_equal(s_a.data, s_c.data)
    # the deterministic part agrees: the 6X line (≫ noise) within the tacho jitter
    k = int(round(6 * 10000 / 60))
    # 1 dB: the line's scalloping as the ±3 RPM jitter moves it by up to 0.3 Hz in the bin
    assert 20 * np.log10(s_a.data[k] / s_c.data[k]) == pytest.approx(0.0, abs=1.0)
    f_a = a.get("frf/KT/KT hammer:z/KT hammer:z")
    f_c = c.get("frf/KT/KT hammer:z/KT hammer:z")
    assert not np.array_equal(f_a.data, f_c.data)
    # the modes (deterministic) sit at the same lines whatever the noise
    for lo, hi in ((900.0, 1100.0), (1950.0, 2150.0)):     # one dominant mode each
        band = (f_a.x >= lo) & (f_a.x <= hi)
        assert f_a.x[band][np.argmax(np.abs(f_a.data[band]))] == \
            pytest.approx(f_c.x[band][np.argmax(np.abs(f_c.data[band]))], abs=1.0)  # 1 bin


def test_the_default_data_set_is_valid_and_has_fit_and_heldout_records():
    mset = read_set(DATA)
    assert mset.synthetic and "SYNTHETIC" in mset.description
    kinds = {r.kind for r in mset.records}
    assert {"frf", "coherence", "spectrum", "runup", "time"} <= kinds
    assert mset.select(role="heldout") and mset.select(role="fit")
    assert mset.get("spectrum/10000").role == "fit"
    size = sum(p.stat().st_size for p in DATA.iterdir())
    assert size < 20e6


def test_the_measured_campbell_diagram_has_order_lines_with_the_right_slopes():
    data = np.load(DATA / "campbell.npz")
    rpm, f, a = data["rpm"], data["freq_hz"], data["amplitude_db"]
    for order in (6, 8, 12):
        peaks = []
        for r, row in zip(rpm, a):
            centre = order * r / 60
            near = np.abs(f - centre) < 5
            peaks.append(f[near][np.argmax(row[near])])
        slope = np.polyfit(rpm, peaks, 1)[0]
        # 0.5 %: peaks picked on the 1 Hz grid over a 100-RPM-step run-up, ±0.5 Hz each
        assert slope == pytest.approx(order / 60, rel=0.005), order


def test_the_measured_campbell_diagram_shows_the_resonance_regions():
    """The 16X line (radial EM order) peaks where it crosses a natural frequency of the
    truth's motor housing."""
    import motorjax as mj
    data = np.load(DATA / "campbell.npz")
    rpm, f, a = data["rpm"], data["freq_hz"], data["amplitude_db"]
    level = [row[np.abs(f - 16 * r / 60) < 2.5].max() for r, row in zip(rpm, a)]
    k = int(np.argmax(level))
    assert 0 < k < len(rpm) - 1 and level[k] > np.median(level) + 10.0
    housing = mj.motor_from_config(load_config(TRUTH)).housing
    natural = np.asarray(housing.omega[6:]) / (2 * np.pi)
    assert np.min(np.abs(natural / (16 * rpm[k] / 60) - 1)) < 0.03


# ----------------------------------------------------------- the shipped data set

def test_a_shipped_hammer_frf_regenerates_from_the_committed_code_and_seed():
    """data/atlas_rig is python -m motorjax.rig configs/atlas_truth.toml --seed 0: each
    record has its own stream, so one hammer test regenerates alone. On the machine
    that wrote the set it regenerates to 1e-9 relative (UFF58 keeps 12 significant
    digits); on another CPU or LAPACK build the lines below the first elastic mode,
    where the inertance is the small difference of the rigid-body and elastic terms,
    carry rounding up to 1e-5 relative (seen: 9.4e-6 at 0–200 Hz, ≤ 1.4e-8 above). The
    criterion that does not depend on the build: at every line the regenerated FRF is
    within 1 % of the line's own H1 random error σ_H = |H| √((1 − γ²)/(2 n γ²)) (Bendat &
    Piersol, Random Data, 4th ed., 2010, Ch. 9; n = 10 averages), so no estimate from these
    data could tell the two apart; seen: 0.24 %. A changed seed, window or model moves
    lines by many σ_H."""
    shipped = read_set(DATA)
    cfg = load_config(TRUTH)
    frf, coh = hammer_record(cfg, "KT", "KT hammer:z", "KT hammer:z", "fit", seed=0)
    old_frf, old_coh = shipped.get(frf.id), shipped.get(coh.id)
    for new, old in ((frf, old_frf), (coh, old_coh)):
        np.testing.assert_allclose(new.x, old.x, rtol=1e-12)
    g = old_coh.data
    sigma_h = np.abs(old_frf.data) * np.sqrt((1 - g) / (2 * 10 * g))
    assert np.max(np.abs(frf.data - old_frf.data) / sigma_h) <= 0.01
    # the coherence's own random error is √2 (1 − γ²)/√n · γ (ibid.)
    sigma_g = np.sqrt(2) * (1 - g) * np.sqrt(g) / np.sqrt(10)
    assert np.max(np.abs(coh.data - g) / np.maximum(sigma_g, 1e-300)) <= 0.01


@pytest.mark.slow
def test_a_shipped_running_spectrum_regenerates_from_the_committed_code_and_seed():
    shipped = read_set(DATA)
    cfg = load_config(TRUTH)
    settings = RigSettings().for_config(cfg)
    rpm = settings.other_rpm[0]
    model = motor_from_config(cfg)
    speeds = jittered_speeds(rpm, 0, settings)
    acc = np.asarray(sweep(model, speeds).acceleration)
    new = running_records(cfg, rpm, acc, model.settings.sample_hz, 0, settings,
                          ("accelerometer", "y"))[0]
    old = shipped.get(new.id)
    # relative to the record's norm: the shipped sweep ran 48 speeds sharded over two
    # devices, this one 4 on one, and the different batching reorders float sums
    # (4.6e-9 relative in a few bins 40 dB under the lines, 1e-16 of the signal)
    assert np.linalg.norm(new.data - old.data) <= 1e-9 * np.linalg.norm(old.data)
    assert np.max(np.abs(new.data - old.data)) <= 1e-9 * np.max(old.data)


def test_the_truth_differs_from_the_fitted_model_on_every_fidelity_axis():
    """Issue 12: mode count, seat compliance (on in both: the truth keeps it with its
    150 modes), damping scatter, EM scatter, nuisance parameters."""
    truth, model = load_config(TRUTH), load_config(ROOT / "configs" / "atlas_fit.toml")
    assert truth.flexbody.n_modes == 150 > model.flexbody.n_modes
    assert truth.flexbody.seat_compliance and model.flexbody.seat_compliance
    assert truth.flexbody.damping_scatter >= 0.1 and model.flexbody.damping_scatter == 0.0
    assert truth.excitation.amplitude_scatter > 0.0 == model.excitation.amplitude_scatter
    moved = {label for label, _ in differing_axes(truth, model)}
    assert {"lamination shear modulus", "part densities", "suspension", "RK4 step",
            "retained modes (at the step they need)", "modal damping scatter",
            "EM amplitude scatter"} <= moved
    # the nuisance values are off by a few per cent, not more
    for a, b in ((truth.flexbody.lamination_shear_modulus_pa,
                  model.flexbody.lamination_shear_modulus_pa),
                 (truth.housing.suspension_hz, model.housing.suspension_hz),
                 (truth.flexbody.kt_density_scale, model.flexbody.kt_density_scale)):
        assert 0.005 < abs(a / b - 1) < 0.1


def test_the_truths_damping_is_scattered_per_mode_and_the_models_uniform():
    truth, model = load_config(TRUTH), load_config(ROOT / "configs" / "atlas_fit.toml")
    z_truth = np.asarray(modal_damping(truth.flexbody, 150, "assembly"))
    z_model = np.asarray(modal_damping(model.flexbody, 60, "assembly"))
    assert np.std(np.log(z_truth)) == pytest.approx(0.2, rel=0.15)    # σ, 150 draws: ±12 %
    assert np.all(z_model == model.flexbody.damping_ratio)
