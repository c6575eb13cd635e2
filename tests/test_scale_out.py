"""Scale-out on Dask (motorjax.scale_out): chunks saved as they arrive, resumed, retried
after a lost worker, and the sweep identical in-process and over Dask."""

import os
import subprocess
import sys
from pathlib import Path

import cloudpickle
import numpy as np
import pytest

import motorjax as mj
from helpers import run_cli
from motorjax.sweep import main as sweep_main
from motorjax.scale_out import WORKER_ENV, dask_client, run_chunks, sweep_parameter_sets
from motorjax.errors import InputError

ROOT = Path(__file__).resolve().parent.parent
# the workers cannot import this test module: its functions travel by value
cloudpickle.register_pickle_by_value(sys.modules[__name__])


def square(x):
    return {"y": np.asarray(x, dtype=float) ** 2}


def test_chunks_are_saved_and_a_rerun_runs_only_the_missing_ones(tmp_path):
    calls = []

    def counted(x):
        calls.append(x)
        return square(x)
    chunks = {f"c{i}": (np.arange(3) + i,) for i in range(4)}
    first = run_chunks(counted, chunks, tmp_path, "squares 0-3")
    (tmp_path / "c2.npz").unlink()                      # as if its worker had been lost
    calls.clear()
    again = run_chunks(counted, chunks, tmp_path, "squares 0-3")
    assert len(calls) == 1 and np.array_equal(calls[0], chunks["c2"][0])
    for k in chunks:
        np.testing.assert_array_equal(again[k]["y"], first[k]["y"])
        np.testing.assert_array_equal(again[k]["y"], chunks[k][0] ** 2.0)


def test_a_folder_of_another_job_is_an_error_not_a_resume(tmp_path):
    run_chunks(square, {"a": (1.0,)}, tmp_path, "job one")
    with pytest.raises(InputError, match="holds the chunks of another job"):
        run_chunks(square, {"a": (1.0,)}, tmp_path, "job two")


def dies_once(x, marker):
    """Kill this worker process the first time chunk ``x`` runs (a lost worker)."""
    flag = Path(marker) / f"died_{x}"
    if x == 1 and not flag.exists():
        flag.write_text("")
        os._exit(1)
    return square(x)


def test_a_lost_worker_costs_its_chunk_only_and_the_chunk_is_run_again(tmp_path):
    out, marker = tmp_path / "out", tmp_path / "marker"
    marker.mkdir()
    with dask_client(n_workers=2) as client:
        got = run_chunks(dies_once, {f"c{i}": (i, str(marker)) for i in range(4)}, out,
                         "dies once", client=client)
    assert (marker / "died_1").exists()                       # the worker did die
    assert {k: float(v["y"]) for k, v in got.items()} == {"c0": 0.0, "c1": 1.0, "c2": 4.0,
                                                          "c3": 9.0}
    assert sorted(p.name for p in out.glob("*.npz")) == [f"c{i}.npz" for i in range(4)]


SWEEP_SETS = [{}, {"armature_modulus_pa": 6.0e9, "unbalance_kg_m": 2.0e-5}]
SWEEP_RPM = [8000.0, 10000.0]
SHORT = "[simulation]\nsettle_s = 0.1\nrecord_s = 0.25\n"   # what is compared is bit-identity


@pytest.mark.slow
def test_the_sweep_is_the_same_in_process_and_over_dask(tmp_path):
    """Two parameter sets × 2 speeds in chunks of one speed, over a 2-worker LocalCluster
    and in one process with the workers' thread settings (WORKER_ENV): bit for bit.
    (XLA's multi-threaded CPU kernels sum in another order: in a process with its
    default threads the spectra differ by about 1e-9 relative, docs/guides/scale-out.md.)
    Short records (0.25 s after 0.1 s): identity does not depend on the length."""
    config = tmp_path / "short.toml"
    config.write_text(f'base = "{ROOT / "configs" / "atlas.toml"}"\n{SHORT}')
    code = ("import sys, numpy as np, motorjax as mj; from motorjax.scale_out import "
            "sweep_parameter_sets as s; "
            f"s(mj.load_config(sys.argv[2]), np.array({SWEEP_RPM}), {SWEEP_SETS!r}, sys.argv[1], "
            "speeds_per_chunk=1)")
    env = {**os.environ, **WORKER_ENV}
    subprocess.run([sys.executable, "-c", code, str(tmp_path / "here"), str(config)], env=env,
                   check=True)
    cfg = mj.load_config(config)
    here = sweep_parameter_sets(cfg, np.array(SWEEP_RPM), SWEEP_SETS, tmp_path / "here",
                                speeds_per_chunk=1)          # read back: every chunk is there
    with dask_client(n_workers=2) as client:
        there = sweep_parameter_sets(cfg, np.array(SWEEP_RPM), SWEEP_SETS, tmp_path / "dask",
                                     speeds_per_chunk=1, client=client)
    for k in ("rpm", "freq_hz", "amplitude_db", "ok"):
        np.testing.assert_array_equal(here[k], there[k])
    assert here["ok"].all() and here["amplitude_db"].shape[:2] == (2, 2)
    # the second set is another motor: its spectra differ
    assert np.max(np.abs(here["amplitude_db"][1] - here["amplitude_db"][0])) > 1.0


def test_the_sweep_command_rejects_a_worker_count_below_one(tmp_path):
    code, _, stderr = run_cli(sweep_main, ROOT / "configs" / "atlas.toml", "--rpm",
                              "9000:10000:1000", "--workers", "0", "--out", tmp_path)
    assert code == 2 and stderr.startswith("error: --workers 0: expected a whole number ≥ 1")
    assert not any(tmp_path.iterdir())


@pytest.mark.slow
def test_the_sweep_command_over_two_workers_saves_its_chunks_and_resumes(tmp_path):
    """3 speeds in chunks of 2 over a 2-worker LocalCluster: campbell.npz and one chunk
    file per task; after one chunk is lost, a rerun computes only that one again and
    writes the same campbell.npz (short records, as above)."""
    config = tmp_path / "short.toml"
    config.write_text(f'base = "{ROOT / "configs" / "atlas.toml"}"\n{SHORT}')
    tmp_path = tmp_path / "out"
    args = (config, "--rpm", "8000:10000:1000", "--chunk", "2",
            "--workers", "2", "--out", tmp_path)
    code, stdout, stderr = run_cli(sweep_main, *args)
    assert code == 0, stderr
    first = dict(np.load(tmp_path / "campbell.npz"))
    chunks = sorted(p.name for p in (tmp_path / "chunks").glob("*.npz"))
    assert chunks == ["set00000_rpm0000.npz", "set00000_rpm0001.npz"]
    assert first["rpm"].tolist() == [8000.0, 9000.0, 10000.0] and first["ok"].all()
    assert "3/3 speeds" in stdout and "2 worker(s)" in stdout
    kept = (tmp_path / "chunks" / chunks[0]).stat().st_mtime_ns
    (tmp_path / "chunks" / chunks[1]).unlink()
    code, stdout, stderr = run_cli(sweep_main, *args)
    assert code == 0, stderr
    assert (tmp_path / "chunks" / chunks[0]).stat().st_mtime_ns == kept   # not run again
    again = dict(np.load(tmp_path / "campbell.npz"))
    for k in first:
        np.testing.assert_array_equal(again[k], first[k])


def test_a_scheduler_that_does_not_answer_is_a_one_line_error(tmp_path, monkeypatch):
    monkeypatch.setenv("MOTORJAX_SCHEDULER", "tcp://127.0.0.1:9")      # nothing listens there
    code, _, stderr = run_cli(sweep_main, ROOT / "configs" / "atlas.toml", "--rpm",
                              "9000:10000:1000", "--out", tmp_path)
    assert code == 2 and stderr.startswith("error: Dask scheduler 'tcp://127.0.0.1:9'")
    assert len(stderr.strip().splitlines()) == 1 and not (tmp_path / "campbell.npz").exists()
