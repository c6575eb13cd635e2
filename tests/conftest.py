"""Shared fixtures: the default Atlas model, the thesis reference figures."""

import tomllib
from pathlib import Path

import jax
import pytest

jax.config.update("jax_enable_x64", True)

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def reference():
    """Thesis figures copied into data/atlas_reference.toml (with their sources)."""
    with open(ROOT / "data" / "atlas_reference.toml", "rb") as fh:
        return tomllib.load(fh)


@pytest.fixture(scope="session")
def config_path():
    return ROOT / "configs" / "atlas.toml"

