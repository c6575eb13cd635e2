"""What an updating job's result was computed from, so that a later job can take it up.

``fit.json`` carries ``inputs``: {"config": the SHA-256 of the config's table with its
``base`` chain merged (:func:`motorjax.schema.read_toml`: the files' text as read, paths
made absolute), "data": the SHA-256 of the measurement set as read (its header, nodes and
every record's fields, abscissa and values; a UFF file by its name, not its folder)}.
``python -m motorjax.diagnose --fit DIR`` takes DIR/fit.json as its base fit only when
both digests are those of its own config and data (:func:`check_inputs`): a fit of
another config or set would be diagnosed as if it were this one's.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

from motorjax.errors import InputError
from motorjax.schema import read_toml


def config_digest(cfg) -> str:
    """SHA-256 of the config's merged table (module docstring)."""
    table = read_toml(Path(cfg.source))
    return hashlib.sha256(json.dumps(table, sort_keys=True, default=str).encode()).hexdigest()


def data_digest(mset) -> str:
    """SHA-256 of a read measurement set's content (module docstring)."""
    h = hashlib.sha256()
    h.update(repr((mset.name, mset.synthetic, mset.description, mset.exponential_window_s,
                   sorted((k, v[0], v[1]) for k, v in mset.nodes.items()))).encode())
    for r in mset.records:
        h.update(repr((r.id, r.kind, r.part, r.response, r.reference, r.rpm, r.role,
                       Path(r.file).name, r.index)).encode())
        h.update(np.ascontiguousarray(r.x).tobytes())
        h.update(np.ascontiguousarray(r.data).tobytes())
    return h.hexdigest()


def input_digests(cfg, mset) -> dict:
    """{"config": :func:`config_digest`, "data": :func:`data_digest`}."""
    return {"config": config_digest(cfg), "data": data_digest(mset)}


def check_inputs(path: Path, fitted: dict, cfg, mset) -> None:
    """An :class:`~motorjax.errors.InputError` naming ``path`` (a fit.json) unless its
    ``inputs`` are the digests of ``cfg`` and ``mset``."""
    found = fitted.get("inputs")
    if not isinstance(found, dict):
        raise InputError(f"{path}: no 'inputs' field, so not known to be a fit of "
                         f"{cfg.source} on {mset.name}; rerun python -m motorjax.fit, whose "
                         "fit.json records them")
    own = input_digests(cfg, mset)
    for key, what in (("config", f"config {cfg.source}"), ("data", f"measurement set {mset.name}")):
        if found.get(key) != own[key]:
            raise InputError(f"{path}: fitted to another {key} than the {what} given here "
                             f"(inputs.{key} {str(found.get(key))[:12]}…, this one's "
                             f"{own[key][:12]}…); fit this config and data, or diagnose the "
                             "ones that fit was made from")
