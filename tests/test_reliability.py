"""Reliability: seeded subsets of every fault class of docs/guides/reliability.md.

The benchmark (``bench/fuzz.py``) runs 1000 cases per reader; here a seeded few
hundred, so that a change breaking a class fails the suite. Each case must end one
of the right ways (motorjax.faults): read exactly as before, or a one-line error that
names file, record or line, and field (key, for configs).
"""

import json
import os
import random
import subprocess
import sys
import tempfile
from collections import Counter
from pathlib import Path

import jax.numpy as jnp
import numpy as np
import pytest

import motorjax as mj
from helpers import run_cli
from motorjax.faults import config as config_faults
from motorjax.faults import measurement_set as set_faults
from motorjax.faults.interrupt import differences, example_jobs, kill_and_resume, run
from motorjax.fit import FitError, FitSettings, fit
from motorjax.least_squares import NonFiniteError, compiled, levenberg_marquardt
from motorjax.io import MeasurementError, MeasurementSet, read_set
from motorjax.load import load_config
from motorjax.scale_out import sweep_parameter_sets
from motorjax.simulate import sweep
from motorjax.sweep import main as sweep_main

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "data" / "atlas_rig"
FIT_CONFIG = ROOT / "configs" / "atlas_fit.toml"


def _fuzz(source: Path, seeds, tmp_path) -> tuple[Counter, Counter]:
    expected = {}
    for file in set_faults.data_files(source):
        set_faults.base_case(source, tmp_path / f"base-{file}", file)
        expected[file] = set_faults.fingerprint(read_set(tmp_path / f"base-{file}"))
    outcomes, mutations = Counter(), Counter()
    for seed in seeds:
        folder = tmp_path / f"case-{seed}"
        case = set_faults.make_case(source, folder, seed)
        file = next(f for f in expected if (folder / f).exists())
        outcome, message = set_faults.judge(folder, case, expected[file])
        assert outcome in set_faults.RIGHT, (case, outcome, message)
        outcomes[outcome] += 1
        mutations[case.mutation] += 1
    return outcomes, mutations


def test_damaged_measurement_sets_read_as_before_or_fail_with_one_line(tmp_path):
    """300 seeded cases over the shipped set, every mutation class drawn (the binary
    ones have no binary data to act on there)."""
    outcomes, mutations = _fuzz(SHIPPED, range(1000, 1300), tmp_path)
    assert set(mutations) == set(set_faults.MUTATIONS) - set(set_faults.BINARY_ONLY)
    assert outcomes["error"] > 250


def test_damaged_binary_58b_sets_read_as_before_or_fail_with_one_line(tmp_path):
    """200 seeded cases over two real 58b FRFs (tests/data/uff_real/58b_frf_set): a
    byte deleted in the data, the ASCII header damaged, blocks repeated or cut."""
    source = Path(__file__).resolve().parent / "data" / "uff_real" / "58b_frf_set"
    outcomes, mutations = _fuzz(source, range(2000, 2200), tmp_path)
    assert set(mutations) == set(set_faults.MUTATIONS)
    assert outcomes["error"] > 150


def test_the_check_command_exits_2_with_one_line_on_a_damaged_set(tmp_path):
    """The same judgement through a real ``python -m motorjax.io check`` process, on
    three seeds that draw damage the reader must refuse (a manifest node, a truncated
    manifest, a deleted character in a data field)."""
    for seed in (3, 6, 7):
        folder = tmp_path / f"case-{seed}"
        case = set_faults.make_case(SHIPPED, folder, seed)
        run = subprocess.run([sys.executable, "-m", "motorjax.io", "check", str(folder)],
                             capture_output=True, text=True, cwd=ROOT)
        assert run.returncode == 2, (case, run.stderr)
        lines = run.stderr.strip().split("\n")
        assert len(lines) == 1 and lines[0].startswith("error: ") and case.file in lines[0]
        assert "Traceback" not in run.stderr


def _first_58(folder: Path, name: str) -> tuple[list[str], int]:
    lines = (folder / name).read_text().split("\n")
    return lines, next(i for i, ln in enumerate(lines) if ln.strip() == "58")


def test_a_shifted_abscissa_increment_is_an_error_not_another_grid(tmp_path):
    """Deleting the last exponent digit of record 7's abscissa_inc leaves a field that
    float() reads as 10× the increment; the layout check names the field instead."""
    set_faults.base_case(SHIPPED, tmp_path, "spectrum_motor.uff")
    lines, head = _first_58(tmp_path, "spectrum_motor.uff")
    rec7 = lines[head + 7]
    assert rec7[43:56].strip().endswith("e-01") or rec7[43:56].strip().endswith("e+00")
    lines[head + 7] = rec7[:55] + rec7[56:]
    (tmp_path / "spectrum_motor.uff").write_text("\n".join(lines))
    with pytest.raises(MeasurementError, match=r"spectrum_motor\.uff: dataset 58 #0 .*record 7 "
                                               r"field abscissa_inc"):
        read_set(tmp_path)


def test_node_coordinates_in_mm_are_converted_to_m(tmp_path):
    """A nodes file whose dataset 164 says mm holds coordinates in mm (SI = file / factor)."""
    set_faults.base_case(SHIPPED, tmp_path, "spectrum_motor.uff")
    before = read_set(tmp_path).nodes
    text = (tmp_path / "nodes.uff").read_text()
    lines = text.split("\n")
    for i, ln in enumerate(lines):
        if ln.strip() == "15":
            for k in range(i + 1, len(lines)):
                if lines[k].strip() == "-1":
                    break
                xyz = [float(lines[k][40 + 13 * j:53 + 13 * j]) * 1000.0 for j in range(3)]
                lines[k] = lines[k][:40] + "".join(f"{v:13.5E}" for v in xyz)
    text = "\n".join(lines).replace("1.0000000000000000D+00   1.0000000000000000D+00",
                                    "1.0000000000000000D+03   1.0000000000000000D+00", 1)
    (tmp_path / "nodes.uff").write_text(text)
    after = read_set(tmp_path).nodes
    for name, (num, xyz) in before.items():
        assert after[name][0] == num
        np.testing.assert_allclose(after[name][1], xyz, rtol=1e-5, atol=1e-12)


def test_damaged_configs_fail_with_one_line_naming_the_key():
    """300 seeded cases over configs/atlas_fit.toml and its base atlas.toml."""
    cfg = load_config(FIT_CONFIG)
    mutations = Counter()
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(2000, 2300):
            folder = Path(tmp) / "cases" / f"case-{seed}"
            case = config_faults.make_case(FIT_CONFIG, folder, seed, cfg)
            outcome, message = config_faults.judge(folder, FIT_CONFIG.name, case)
            assert outcome == "error", (case, outcome, message)
            mutations[case.mutation] += 1
    assert set(mutations) == set(config_faults.MUTATIONS)


# --------------------------------------------------------------- failing numerics in a batch

SHORT = {"simulation": {"settle_s": 0.02, "ramp_s": 0.01, "record_s": 0.02}}


@pytest.mark.slow
def test_a_diverging_speed_is_marked_and_the_other_speeds_are_unaffected():
    """At 3e6 RPM the unbalance force (∝ Ω²) drives the Hertz contacts past RK4's
    stability limit: that speed is ok = False; the others match a sweep without it to
    the vmapped-vs-loop tolerance of tests/test_simulate.py (1e-9)."""
    model = mj.atlas_example(**SHORT)
    both = sweep(model, [3000.0, 10000.0, 3.0e6])
    alone = sweep(model, [3000.0, 10000.0])
    assert both.failures() == [3.0e6]
    assert bool(jnp.all(alone.ok))
    np.testing.assert_allclose(np.asarray(both.acceleration[:2]), np.asarray(alone.acceleration),
                               rtol=1e-9, atol=1e-12)


def test_parameter_sets_without_equilibrium_are_marked_and_the_others_are_unaffected(tmp_path):
    """NaN parameters in a tolerance study: the NaN modulus leaves Newton without an
    equilibrium, the NaN 6X force a non-finite signal; both sets are ok = False with NaN
    levels, and the good set is what it is alone."""
    cfg = mj.atlas_config(**SHORT)
    rpms = np.array([9000.0, 10000.0])
    sets = [{}, {"armature_modulus_pa": float("nan")}, {"tangential_6x_n": float("nan")}]
    got = sweep_parameter_sets(cfg, rpms, sets, tmp_path / "all", speeds_per_chunk=2)
    alone = sweep_parameter_sets(cfg, rpms, sets[:1], tmp_path / "alone", speeds_per_chunk=2)
    assert got["ok"].tolist() == [[True, True], [False, False], [False, False]]
    assert np.isnan(got["amplitude_db"][1:]).all()
    np.testing.assert_array_equal(got["amplitude_db"][0], alone["amplitude_db"][0])


def test_a_motor_without_static_equilibrium_is_a_one_line_error(tmp_path):
    """No gravity and no preload: the bearings carry no load and Newton cannot converge.
    The sweep command says so in one line and writes nothing."""
    config = tmp_path / "floating.toml"
    config.write_text(f'base = "{ROOT / "configs" / "atlas.toml"}"\n[simulation]\n'
                      'gravity_m_s2 = 0.0\n[[bearings]]\nname = "KTA"\naxial_preload_n = 0.0\n'
                      '[[bearings]]\nname = "KT"\naxial_preload_n = 0.0\n')
    code, _, err = run_cli(sweep_main, config, "--rpm", "10000:10000:1", "--out", tmp_path / "out")
    assert code == 2 and err.count("\n") == 1, err
    assert err.startswith("error: static equilibrium: Newton did not converge in 200 steps")
    assert not (tmp_path / "out" / "campbell.npz").exists()


def test_levenberg_marquardt_stops_on_a_nan_jacobian_naming_its_column():
    """A Jacobian whose second column is NaN (injected): the run stops there, not at a
    NaN step nor at a "local minimum" after its retries fail; a residual that is NaN
    at the start stops it too."""
    def residual(u):
        return jnp.stack([u[0] - 1.0, u[1] + 1.0])
    res, jac = compiled(residual)
    with pytest.raises(NonFiniteError, match=r"Jacobian holds NaN or inf in column\(s\) \[1\] "
                                             r"at iteration 0"):
        levenberg_marquardt(residual, np.array([0.5, 0.0]),
                            functions=(res, lambda u: jac(u).at[:, 1].set(jnp.nan)))
    with pytest.raises(NonFiniteError, match="residual holds NaN or inf"):
        levenberg_marquardt(lambda u: u / 0.0, np.array([0.0]))


@pytest.mark.slow
def test_a_fit_stage_whose_jacobian_holds_nan_stops_with_a_clear_error(monkeypatch, tmp_path):
    """A fault injected into the stage's compiled Jacobian (its first column NaN): the
    job stops with a FitError naming stage, start and parameter, and no result."""
    from motorjax.fit import job

    def nan_first_column(residual):
        res, jac = compiled(residual)
        return res, lambda u: jac(u).at[:, 0].set(jnp.nan)
    monkeypatch.setattr(job, "compiled", nan_first_column)
    cfg = load_config(ROOT / "configs" / "atlas.toml")
    data = read_set(SHIPPED)
    frf = MeasurementSet("frf_only", tuple(r for r in data.records
                                           if r.kind in ("frf", "coherence")), data.nodes)
    with pytest.raises(FitError, match=r"stage \w+, start 1: the Jacobian holds NaN or inf in "
                                       r"column\(s\) \[0\] at iteration 0 \(parameters "
                                       r"\['damping_ratio'\]\); the fit stops"):
        fit(cfg, frf, settings=FitSettings(free=("damping_ratio",), max_iterations=2),
            out_dir=tmp_path, search=False, progress=lambda *_: None)


# --------------------------------------------------------------- resource faults

@pytest.fixture()
def short_config(tmp_path):
    path = tmp_path / "short.toml"
    path.write_text(f'base = "{ROOT / "configs" / "atlas.toml"}"\n[simulation]\n'
                    "settle_s = 0.02\nramp_s = 0.01\nrecord_s = 0.02\n")
    return path


def _refuse_writes_in(monkeypatch, folder: Path, *, from_write: int, error: OSError):
    """Fault injection into the atomic writer (motorjax.cli): from the ``from_write``-th
    file written in ``folder`` on, creating (EACCES: a read-only folder) or writing
    (ENOSPC: a full disk) fails. Files elsewhere are not touched. (As root, chmod
    cannot make a folder read-only, hence the injection.)"""
    import os
    import tempfile as tf

    real_mkstemp, real_fdopen, ours, count = tf.mkstemp, os.fdopen, set(), [0]

    def mkstemp(*a, dir=None, **kw):
        if dir is not None and Path(dir).resolve() == folder.resolve():
            count[0] += 1
            if count[0] >= from_write and error.errno == 13:
                raise error
            fd, name = real_mkstemp(*a, dir=dir, **kw)
            if count[0] >= from_write:
                ours.add(fd)
            return fd, name
        return real_mkstemp(*a, dir=dir, **kw)

    class FullDisk:
        def __init__(self, fh):
            self.fh = fh

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.fh.close()

        def write(self, data):
            raise error

    def fdopen(fd, *a, **kw):
        fh = real_fdopen(fd, *a, **kw)
        return FullDisk(fh) if fd in ours else fh
    monkeypatch.setattr(tf, "mkstemp", mkstemp)
    monkeypatch.setattr(os, "fdopen", fdopen)


def _leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir()) if folder.exists() else []


def test_a_read_only_output_folder_is_a_one_line_error_and_leaves_nothing(
        short_config, tmp_path, monkeypatch):
    out = tmp_path / "out"
    out.mkdir()
    _refuse_writes_in(monkeypatch, out, from_write=1,
                      error=PermissionError(13, "Permission denied", str(out)))
    code, _, err = run_cli(sweep_main, short_config, "--rpm", "10000:10000:1", "--out", out)
    assert code == 2 and err == f"error: {out}: Permission denied\n"
    assert _leftovers(out) == []


def test_a_full_disk_removes_the_outputs_already_written(short_config, tmp_path, monkeypatch):
    """campbell.npz is written, then the disk is full for campbell.png: neither is left
    (nor the stale pair of an earlier run, removed when the run starts)."""
    out = tmp_path / "out"
    out.mkdir()
    for name in ("campbell.npz", "campbell.png"):
        (out / name).write_text("stale")
    _refuse_writes_in(monkeypatch, out, from_write=2,
                      error=OSError(28, "No space left on device", str(out / "campbell.png")))
    code, _, err = run_cli(sweep_main, short_config, "--rpm", "10000:10000:1", "--out", out)
    assert code == 2 and err == f"error: {out / 'campbell.png'}: No space left on device\n"
    assert _leftovers(out) == []


@pytest.mark.parametrize("damage", ["missing", "truncated"])
def test_a_missing_or_truncated_housing_file_is_a_one_line_error(tmp_path, damage):
    housing = tmp_path / "housing"
    housing.mkdir()
    if damage == "truncated":
        data = (ROOT / "data" / "housing" / "housing.npz").read_bytes()
        (housing / "housing.npz").write_bytes(data[:len(data) // 3])
    config = tmp_path / "c.toml"
    config.write_text(f'base = "{ROOT / "configs" / "atlas.toml"}"\n[flexbody]\n'
                      f'reduced_model_dir = "{housing}"\n')
    code, _, err = run_cli(sweep_main, config, "--rpm", "10000:10000:1", "--out",
                           tmp_path / "out")
    assert code == 2 and err.count("\n") == 1 and str(housing / "housing.npz") in err, err
    assert ("reduced model missing" if damage == "missing" else "cannot read as .npz") in err
    assert _leftovers(tmp_path / "out") == []


# --------------------------------------------------------------- interrupted jobs

@pytest.mark.slow
@pytest.mark.skipif(not os.environ.get("MOTORJAX_LONG"), reason=(
    "84-320 s on 2 cores, by what the other core runs; the fresh-clone suite of "
    "2026-12-25 took 24:32 of CI's 25 minutes with it (180 s). MOTORJAX_LONG=1 runs it; "
    "bench/kill_resume.py kills each job five times"))
def test_a_fit_killed_with_sigkill_resumes_to_the_same_result(tmp_path):
    """One seeded kill of bench/kill_resume.py's five (the fit of the KT cover): the
    folder does not look finished after the kill, and the resumed fit.json equals the
    unbroken one to 1e-10 relative (the bench's figure, docs/guides/reliability.md). The kill
    moment is drawn over the unbroken run's wall time, so both runs must compile alike:
    the jobs run without the session's compilation cache (conftest;
    motorjax.faults.interrupt.uncached_environment). Even so, a run's wall
    time on this 2-core machine depends on what the other core runs (the same fixture
    has taken 84 to 320 s), so a run can finish, or make its last write and be only
    exiting, before its kill: that kill tested nothing, and the job is run again, killed
    at half the time (at most three runs)."""
    job = example_jobs(tmp_path, SHIPPED, ROOT / "configs" / "atlas.toml")["fit"]
    whole = run(job, tmp_path / "unbroken")
    reference = (tmp_path / "unbroken" / "fit.json").read_text()
    after = random.Random(0).uniform(0.3, 0.9) * whole
    for attempt in range(3):
        got = kill_and_resume(job, tmp_path / f"killed_{attempt}", after)
        if not got["finished_before_kill"]:
            break
        after /= 2
    assert not got["finished_before_kill"] and not got["complete_after_kill"]
    assert differences(json.loads(reference), got["result"], 1e-10) == []
