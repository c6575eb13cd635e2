"""Scale-out on Dask distributed: many vmapped chunks over many worker processes.

A job too large for one process (a tolerance study of thousands of motors × speeds, the
withheld-effect benchmark) is cut into **chunks**; each chunk is one task, run in one
worker as one vmapped batch, so JAX's batching stays inside the worker and Dask only
moves chunks (Rocklin, Dask: parallel computation with blocked algorithms and task
scheduling, SciPy 2015). :func:`run_chunks` writes each chunk's result to its own file
as soon as it arrives, atomically: a lost worker costs only its chunk, which Dask runs
again (``retries``), and a job started again skips the chunks already on disk.

Where it runs (:func:`dask_client`): an existing cluster at ``scheduler`` (an address
such as ``tcp://10.0.0.5:8786``, default ``$MOTORJAX_SCHEDULER``), else a
``LocalCluster`` sized to the machine: one worker process per core, each single-threaded
(``WORKER_ENV``). Two JAX processes each sizing their thread pools to every core ran
6–16× slower side by side than alone (bench/RESULTS.md at 6bb3e22, "Processes side by side");
with one thread each they share the machine without contending.

:func:`sweep_parameter_sets` is the tolerance study: steady-state spectra at every speed
for every set of parameter values (``motorjax.parameters``), one chunk per parameter
set and block of speeds. Its result is the in-process one whether it runs here or over
Dask: a chunk is the same function either way.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np

from motorjax.cli import atomic_write_bytes, atomic_write_npz
from motorjax.errors import InputError
from motorjax.threads import THREADS_ENV

SCHEDULER_ENV = "MOTORJAX_SCHEDULER"
# one compute thread per worker process: XLA's CPU pools and the BLAS pools
WORKER_ENV = {"XLA_FLAGS": "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1",
              THREADS_ENV: "1",                   # motorjax.threads: no parts side by side
              "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
RETRIES = 2                   # a chunk whose worker died is run again this many times
CONNECT_TIMEOUT_S = 10        # to an existing scheduler


def dask_client(scheduler: str | None = None, n_workers: int | None = None):
    """A ``dask.distributed.Client``: to ``scheduler`` (default ``$MOTORJAX_SCHEDULER``)
    if given, else to a new ``LocalCluster`` of ``n_workers`` (default: one per core)
    single-threaded worker processes (module docstring)."""
    from dask.distributed import Client, LocalCluster

    address = scheduler or os.environ.get(SCHEDULER_ENV)
    if address:
        try:
            return Client(address, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError) as exc:
            raise InputError(f"Dask scheduler {address!r} (--scheduler or ${SCHEDULER_ENV}): "
                             f"none answered within {CONNECT_TIMEOUT_S} s ({exc})") from None
    cluster = LocalCluster(n_workers=n_workers or os.cpu_count() or 1, threads_per_worker=1,
                           processes=True, env=WORKER_ENV, dashboard_address=":0")
    return Client(cluster)


def chunk_path(out_dir: Path, key: str) -> Path:
    return Path(out_dir) / f"{key}.npz"


def load_chunk(path: Path) -> dict:
    with np.load(path) as f:
        return {k: f[k] for k in f.files}


JOB_FILE = "job.txt"


def claim_folder(out_dir: Path, job: str) -> None:
    """Mark ``out_dir`` as holding the chunks of ``job`` (a description of the whole job);
    a folder holding another job's chunks is an error, not a resume."""
    out_dir.mkdir(parents=True, exist_ok=True)
    mark = out_dir / JOB_FILE
    if mark.exists() and mark.read_text() != job:
        raise InputError(f"{out_dir}: holds the chunks of another job ({mark} differs); "
                         "give a new output folder or remove this one")
    if not mark.exists():
        atomic_write_bytes(mark, job.encode())


def run_chunks(fn, chunks: dict, out_dir, job: str, client=None, retries: int = RETRIES,
               progress=None) -> dict:
    """{key: fn(*chunks[key])} with each result (a dict of arrays) saved to
    ``out_dir/KEY.npz`` as it arrives; keys whose file exists are read, not run
    (resume of the same ``job``, :func:`claim_folder`). ``client``: a Dask client (None:
    run in this process, one chunk after the other). ``progress(done, total, key)``
    after each chunk."""
    out_dir = Path(out_dir)
    claim_folder(out_dir, job)
    results = {k: load_chunk(chunk_path(out_dir, k)) for k in chunks
               if chunk_path(out_dir, k).exists()}
    todo = [k for k in chunks if k not in results]
    total = len(chunks)

    def arrived(key, arrays):
        atomic_write_npz(chunk_path(out_dir, key), arrays)
        results[key] = arrays
        if progress is not None:
            progress(len(results), total, key)

    if client is None:
        for key in todo:
            arrived(key, fn(*chunks[key]))
    else:
        for key, arrays in each_completed(client, fn, {k: chunks[k] for k in todo}, job,
                                          retries):
            arrived(key, arrays)
    return {k: results[k] for k in chunks}


def each_completed(client, fn, tasks: dict, job: str, retries: int = RETRIES):
    """Yield (key, fn(*tasks[key])) as each task completes on the Dask ``client``, one
    task per key (its Dask key tagged with a hash of ``job``, so that two jobs on one
    cluster never share keys); a task that raised is run again ``retries`` times, and a
    dead worker's tasks are rescheduled by Dask itself."""
    from dask.distributed import as_completed

    tag = hashlib.sha256(job.encode()).hexdigest()[:12]
    futures = {client.submit(fn, *args, key=f"motorjax-{tag}-{k}", retries=retries,
                             pure=False): k for k, args in tasks.items()}
    for future in as_completed(futures):
        yield futures[future], future.result()


# ------------------------------------------------------------------ tolerance sweeps

_MODELS: dict = {}            # per worker process: the model of one config, built once


def motor_with(cfg, values: dict):
    """``cfg``'s motor with the parameters ``values`` (name → SI value,
    :data:`motorjax.parameters.PARAMETERS`; a modulus needs the FE housing), built
    once per worker for a config and reused for its chunks."""
    import jax.numpy as jnp

    from motorjax.assemble import motor_from_config
    from motorjax.fit.model import FitModel

    key = (repr(cfg), bool(values))
    if key not in _MODELS:
        if not any(k[0] == key[0] for k in _MODELS):
            _MODELS.clear()                   # one config at a time: bounded memory
        _MODELS[key] = FitModel.from_config(cfg) if values else motor_from_config(cfg)
    if not values:
        return _MODELS[key]
    return _MODELS[key].motor_at({k: jnp.asarray(v, dtype=jnp.float64)
                                  for k, v in values.items()})


def sweep_chunk(cfg, values: dict, rpms) -> dict:
    """The steady-state spectra of :func:`motor_with` (``cfg``, ``values``) at ``rpms``,
    as one vmapped batch: {"rpm", "freq_hz", "amplitude_db", "ok"}. A parameter set
    without a static equilibrium (a NaN parameter ends there too) gives ``ok`` False and
    NaN levels at every speed; a run that diverges, ``ok`` False at its speed. The other
    chunks of the job are not affected."""
    from motorjax.simulate import EquilibriumError, record_lengths, spectrum_frequencies, sweep

    rpms = np.asarray(rpms, dtype=float)
    try:
        res = sweep(motor_with(cfg, values), rpms)
    except EquilibriumError:
        pass
    else:
        return {"rpm": np.asarray(res.rpm), "freq_hz": np.asarray(res.freq_hz),
                "amplitude_db": np.asarray(res.amplitude_db), "ok": np.asarray(res.ok)}
    nominal = motor_with(cfg, {})
    freq = spectrum_frequencies(nominal, record_lengths(nominal)[1])
    return {"rpm": rpms, "freq_hz": freq, "amplitude_db": np.full((rpms.size, freq.size), np.nan),
            "ok": np.zeros(rpms.size, dtype=bool)}


def sweep_parameter_sets(cfg, rpms, parameter_sets: list[dict], out_dir, *,
                         speeds_per_chunk: int = 8, client=None, progress=None) -> dict:
    """Spectra for every parameter set × speed (module docstring): {"rpm" (n_rpm,),
    "freq_hz", "amplitude_db" (n_sets, n_rpm, n_freq), "ok" (n_sets, n_rpm)}; chunk
    files in ``out_dir``. ``client``: None runs in this process."""
    from motorjax.parameters import PARAMETERS

    rpms = np.asarray(rpms, dtype=float)
    for i, values in enumerate(parameter_sets):
        for name in values:
            if name not in PARAMETERS:
                raise InputError(f"parameter set {i}: unknown parameter {name!r}; expected "
                                 f"one of {sorted(PARAMETERS)}")
    blocks = [rpms[k:k + speeds_per_chunk] for k in range(0, rpms.size, speeds_per_chunk)]
    chunks = {f"set{i:05d}_rpm{j:04d}": (cfg, values, block)
              for i, values in enumerate(parameter_sets) for j, block in enumerate(blocks)}
    job = (f"sweep_parameter_sets\nconfig: {cfg!r}\nrpm: {rpms.tolist()!r}\n"
           f"speeds per chunk: {speeds_per_chunk}\nparameter sets: {parameter_sets!r}\n")
    got = run_chunks(sweep_chunk, chunks, out_dir, job, client=client, progress=progress)
    rows = [[got[f"set{i:05d}_rpm{j:04d}"] for j in range(len(blocks))]
            for i in range(len(parameter_sets))]
    return {"rpm": rpms, "freq_hz": rows[0][0]["freq_hz"],
            "amplitude_db": np.stack([np.concatenate([c["amplitude_db"] for c in r])
                                      for r in rows]),
            "ok": np.stack([np.concatenate([c["ok"] for c in r]) for r in rows])}
