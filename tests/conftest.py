"""Shared fixtures: the default Atlas model, the thesis reference figures."""

import os
import tomllib
from pathlib import Path

import jax
import pytest

jax.config.update("jax_enable_x64", True)


@pytest.hookimpl(optionalhook=True)
def pytest_configure_node(node):
    """pytest-xdist's controller, as a worker starts: put the worker on a core of its own
    before it imports anything, so that every thread pool it creates (numpy's BLAS,
    XLA's) is sized to that core. Unpinned, two workers' pools on 2 cores ran a grid
    search 6–16× slower each than one process alone; started on a core each, 1.35×
    (python bench/side_by_side.py; bench/RESULTS.md, "Processes side by side")."""
    cores = sorted(os.sched_getaffinity(0))
    if len(cores) < 2:
        return
    pid = node.gateway.remote_exec("import os; channel.send(os.getpid())").receive()
    core = cores[int(node.gateway.id.removeprefix("gw")) % len(cores)]
    for thread in os.listdir(f"/proc/{pid}/task"):
        os.sched_setaffinity(int(thread), {core})

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def reference():
    """Thesis figures copied into data/atlas_reference.toml (with their sources)."""
    with open(ROOT / "data" / "atlas_reference.toml", "rb") as fh:
        return tomllib.load(fh)


@pytest.fixture(scope="session")
def config_path():
    return ROOT / "configs" / "atlas.toml"

