"""Time records from MATLAB files into a measurement set (``python -m motorjax.io
import-mat``).

A MAT file holds a channel as a numeric vector with no rate and no unit (the CWRU
Bearing Data Center's ``X097_DE_time``: acceleration in g at 12 or 48 kHz), so both are
the user's to state: ``fs_hz`` and ``unit``, never read from the file's name or number.
The record is written as a UFF dataset 58 time response in SI with its manifest entry
(:mod:`motorjax.io.manifest`); acceleration in g is converted (× 9.80665 m/s² per g,
:data:`motorjax.io.uff.STANDARD_GRAVITY`) because the unit was given as g, and in no
other case. Nothing else is changed: no resampling, no detrending, and a non-finite
sample is an error that names the file, the variable and the sample.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from motorjax.io import uff
from motorjax.io.manifest import MOTOR, ROLES, TIME, MeasurementError, MeasurementSet, \
    Record, read_set, write_set

UNITS = {"m/s^2": 1.0, "g": uff.STANDARD_GRAVITY}     # [m/s² per unit]


def mat_variables(path) -> dict:
    """{name: array} of a MAT file's variables (scipy.io.loadmat; MATLAB ≤ 7.2 files)."""
    from scipy.io import loadmat

    path = Path(path)
    if not path.is_file():
        raise MeasurementError(f"{path}: no such MAT file")
    try:
        out = loadmat(str(path))
    except (ValueError, TypeError, OSError, NotImplementedError) as exc:
        raise MeasurementError(f"{path}: not a MAT file scipy can read ({exc})") from None
    return {k: v for k, v in out.items() if not k.startswith("__")}


def mat_vector(path, name: str) -> np.ndarray:
    """The real, finite numeric vector ``name`` (n×1, 1×n or n) of a MAT file, float64."""
    found = mat_variables(path)
    if name not in found:
        raise MeasurementError(f"{path}: no variable {name!r}; the file has {sorted(found)}")
    v = np.asarray(found[name])
    if v.dtype.kind not in "iuf" or v.ndim > 2 or (v.ndim == 2 and min(v.shape) != 1):
        raise MeasurementError(f"{path}: variable {name!r} must be a real numeric vector, "
                               f"got {v.dtype} of shape {v.shape}")
    v = v.astype(np.float64).ravel()
    bad = np.flatnonzero(~np.isfinite(v))
    if bad.size:
        raise MeasurementError(f"{path}: variable {name!r} has {bad.size} non-finite "
                               f"samples, the first at index {bad[0]}")
    return v


def mat_scalar(path, name: str) -> float:
    """The one number of a MAT file's variable ``name`` (the CWRU files' ``X097RPM``)."""
    v = mat_vector(path, name)
    if v.size != 1:
        raise MeasurementError(f"{path}: variable {name!r} must hold one number, got {v.size}")
    return float(v[0])


def time_record(path, name: str, *, fs_hz: float, unit: str, rpm: float, response,
                role: str, record_id: str | None = None) -> Record:
    """A running time record [s, m/s²] of the MAT file's vector ``name`` sampled at
    ``fs_hz`` in ``unit`` (a key of :data:`UNITS`), measured at ``rpm`` at
    ``response`` = (node, direction)."""
    if unit not in UNITS:
        raise MeasurementError(f"{path}: unit {unit!r}: expected one of {sorted(UNITS)} "
                               "(the file does not say; state it)")
    if not fs_hz > 0 or not np.isfinite(fs_hz):
        raise MeasurementError(f"{path}: the sampling rate must be a positive number of Hz, "
                               f"got {fs_hz!r}")
    if not rpm > 0 or not np.isfinite(rpm):
        raise MeasurementError(f"{path}: the speed must be a positive number of RPM, "
                               f"got {rpm!r}")
    if role not in ROLES:
        raise MeasurementError(f"{path}: role {role!r}: expected one of {list(ROLES)}")
    data = mat_vector(path, name) * UNITS[unit]
    t = np.arange(data.size) / float(fs_hz)
    rid = record_id or f"time/{rpm:g}/{response[0]}/{Path(path).stem}/{name}"
    return Record(rid, TIME, MOTOR, tuple(response), None, float(rpm), role, t, data)


def add_records(folder, records: list[Record], nodes: dict, *, name: str,
                description: str) -> MeasurementSet:
    """``records`` added to the measurement set in ``folder`` (made if it has no
    manifest), its ``nodes`` {name: (UFF number, position [m])} merged in; the set is
    rewritten whole in SI, atomically (:func:`motorjax.io.manifest.write_set`). Refused:
    a set with records other than running time records (a vendor's FRF export, which
    the rewrite would convert), a record id already there, a node there with another
    number or position."""
    folder = Path(folder)
    old = read_set(folder) if (folder / "manifest.toml").exists() else \
        MeasurementSet(name, (), {}, synthetic=False, description=description)
    other = [r.id for r in old.records if (r.kind, r.part) != (TIME, MOTOR)]
    if other:
        raise MeasurementError(f"{folder}: the set holds records other than running time "
                               f"records ({other[0]!r} …), which rewriting it would convert: "
                               "import into a new folder")
    ids = {r.id for r in old.records}
    for r in records:
        if r.id in ids:
            raise MeasurementError(f"{folder}: the set already has a record {r.id!r}")
    merged = dict(old.nodes)
    for node, (num, pos) in nodes.items():
        if node in merged and (merged[node][0] != num or
                               not np.allclose(merged[node][1], pos, atol=1e-12)):
            raise MeasurementError(f"{folder}: node {node!r} is number {merged[node][0]} at "
                                   f"{list(merged[node][1])} m in the set, not {num} at "
                                   f"{list(pos)} m")
        merged.setdefault(node, (num, np.asarray(pos, dtype=float)))
    numbers = [num for num, _ in merged.values()]
    if len(set(numbers)) != len(numbers):
        raise MeasurementError(f"{folder}: node numbers {numbers} repeat")
    new = dataclasses.replace(old, records=old.records + tuple(records), nodes=merged)
    write_set(folder, new, file_of=lambda r: "time_motor.uff")
    return new
