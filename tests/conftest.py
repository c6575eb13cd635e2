"""Shared fixtures: the default Atlas model, the thesis reference figures.

The test processes (pytest-xdist's workers) share one JAX persistent compilation cache
for the run, so that a function compiled in one worker (the default motor's
steady-state scan, say) is loaded, not compiled again, in the other. The cache lives
in a temporary folder made at the start of the run and removed at its end: a run never
sees the compiled code of an earlier one, so its time is what a clean clone's is."""

import os
import shutil
import tempfile
import tomllib
from pathlib import Path

import jax
import pytest

CACHE_ENV = "MOTORJAX_TEST_COMPILATION_CACHE"

jax.config.update("jax_enable_x64", True)

ROOT = Path(__file__).resolve().parents[1]


def pytest_configure(config):
    if not hasattr(config, "workerinput") and CACHE_ENV not in os.environ:  # the controller
        os.environ[CACHE_ENV] = tempfile.mkdtemp(prefix="motorjax-jax-cache-")
        config._motorjax_cache = os.environ[CACHE_ENV]
    jax.config.update("jax_compilation_cache_dir", os.environ[CACHE_ENV])
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.5)


def pytest_unconfigure(config):
    cache = getattr(config, "_motorjax_cache", None)
    if cache:
        shutil.rmtree(cache, ignore_errors=True)


@pytest.fixture(scope="session")
def reference():
    """Thesis figures copied into data/atlas_reference.toml (with their sources)."""
    with open(ROOT / "data" / "atlas_reference.toml", "rb") as fh:
        return tomllib.load(fh)


@pytest.fixture(scope="session")
def config_path():
    return ROOT / "configs" / "atlas.toml"
