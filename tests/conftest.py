"""Shared fixtures: the default Atlas model, the thesis reference figures."""

import os
import shutil
import tempfile
import tomllib
from pathlib import Path

# One XLA compilation cache for the session, shared by both xdist workers and by every
# process they start (notebook kernels, command-line subprocesses, Dask workers), so that
# a function several processes compile alike is compiled once. The controller makes the
# directory before the workers start; they inherit it through the environment. The size
# limit turns on JAX's file lock around each entry (jax/_src/lru_cache.py), so that no
# process reads an entry another is still writing. A developer's own
# JAX_COMPILATION_CACHE_DIR is used as it is and kept.
SESSION_CACHE = "JAX_COMPILATION_CACHE_DIR" not in os.environ
if SESSION_CACHE:
    os.environ["JAX_COMPILATION_CACHE_DIR"] = tempfile.mkdtemp(prefix="motorjax-xla-cache-")
    os.environ.setdefault("JAX_COMPILATION_CACHE_MAX_SIZE", str(4 * 2**30))
    # every compile, also the many small ones of eager operations (each under JAX's
    # default 1 s): with the cache warm, a new process's import, default motor and first
    # 2-speed sweep take 9.0 s instead of 14.7 s
    os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "0")

import jax  # noqa: E402  (after the cache's environment)
import pytest  # noqa: E402

jax.config.update("jax_enable_x64", True)


def pytest_unconfigure(config):
    """The process that made the session's compilation cache removes it."""
    if SESSION_CACHE and not hasattr(config, "workerinput"):
        shutil.rmtree(os.environ["JAX_COMPILATION_CACHE_DIR"], ignore_errors=True)


@pytest.hookimpl(optionalhook=True)
def pytest_configure_node(node):
    """pytest-xdist's controller, as a worker starts: put the worker on a core of its own
    before it imports anything, so that every thread pool it creates (numpy's BLAS,
    XLA's) is sized to that core. Unpinned, two workers' pools on 2 cores ran a grid
    search 6–16× slower each than one process alone; started on a core each, 1.35×
    (python bench/side_by_side.py of commit 37e43df; bench/RESULTS.md at 6bb3e22,
    "Processes side by side")."""
    cores = sorted(os.sched_getaffinity(0))
    if len(cores) < 2:
        return
    pid = node.gateway.remote_exec("import os; channel.send(os.getpid())").receive()
    core = cores[int(node.gateway.id.removeprefix("gw")) % len(cores)]
    for thread in os.listdir(f"/proc/{pid}/task"):
        os.sched_setaffinity(int(thread), {core})

# The test files of the longest runs, longest first (their slowest tests in the
# fresh-clone suites of 2026-12-24 and -25, bench/RESULTS.md: the notebooks 45-185 s
# each, the fit job's fixture 308-359 s, the diagnosis cases 56-86 s, the Dask sweeps
# 47-73 s, the CWRU rig 48-58 s, the resumed fit 44-86 s, the thesis fit 55-118 s, the
# rig's set 52 s and its speeds 44 s, the full-FE checks of the shipped and the truths'
# reductions 16-45 s each, the seat compliance and adaptive paths 42-45 s, the
# damping-per-mode gradients 47 s, the defect line 44 s). xdist's loadfile hands files
# to its two workers in collection order (addopts' --no-loadscope-reorder: by default
# xdist >= 3.8 orders them by their number of tests instead), so a long file collected
# late keeps one worker busy after the other has run out of work.
LONGEST_FIRST = ("test_notebooks.py", "test_fit_job.py", "test_diagnose.py",
                 "test_scale_out.py", "test_reliability.py", "test_cwru_motor.py",
                 "test_fit.py", "test_fit_thesis.py", "test_rig.py", "test_flexbody_cli.py",
                 "test_simulate.py", "test_fit_robust.py", "test_mode_damping.py",
                 "test_effects.py", "test_diagnose_thesis.py", "test_truths.py")


def pytest_collection_modifyitems(config, items):
    """Collect the files of LONGEST_FIRST before the others (a stable sort: each file's
    tests keep their order)."""
    def rank(item):
        name = item.path.name
        return LONGEST_FIRST.index(name) if name in LONGEST_FIRST else len(LONGEST_FIRST)
    items.sort(key=rank)


ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def reference():
    """Thesis figures copied into data/atlas_reference.toml (with their sources)."""
    with open(ROOT / "data" / "atlas_reference.toml", "rb") as fh:
        return tomllib.load(fh)


@pytest.fixture(scope="session")
def config_path():
    return ROOT / "configs" / "atlas.toml"

