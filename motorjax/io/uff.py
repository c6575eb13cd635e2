"""UFF (universal file) datasets 58, 15 and 164 through pyuff, with unit handling.

pyuff reads and writes the records but applies no units. Here a dataset 58 becomes
SI values: dataset 164's factors (universal file units per SI unit, as the UFF
definition states: SI value = file value / factor) are applied using the record's
length and force exponents, and the axis labels must name the same unit system.
Acceleration in g, or a label disagreeing with dataset 164, is an error: motorjax
does not guess units.

Function types (UFF 58 record 6): 1 time response, 4 frequency response function,
6 coherence, 12 spectrum. Specific data types: 12 acceleration, 13 excitation force,
18 frequency, 17 time.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from motorjax.errors import InputError
from motorjax.io.uff_layout import LayoutError, check_layout

FUNCTION_TYPES = {1: "time", 4: "frf", 6: "coherence", 12: "spectrum"}
DIRECTIONS = {"x": 1, "y": 2, "z": 3}
LENGTH_UNITS = {"m": 1.0, "mm": 1000.0}           # UFF 164 length factor per unit
ACCELERATION_LABELS = {f"{u}/{s}": u for u in LENGTH_UNITS for s in ("s^2", "s2", "s²")}
FORCE_LABELS = {"N": 1.0}


class UFFError(InputError):
    """A UFF file or record that does not meet what the measurement set expects."""


def read_uff(path) -> list[dict]:
    """All datasets of a universal file (pyuff dicts), after its fixed-width layout is
    checked (:mod:`motorjax.io.uff_layout`); errors name the file."""
    import pyuff

    try:
        text = Path(path).read_bytes().decode("latin-1")     # one character per byte
    except OSError as exc:
        raise UFFError(f"{path}: cannot be read ({exc.strerror})") from None
    try:
        check_layout(path, text)
    except LayoutError as exc:
        raise UFFError(str(exc)) from None
    try:
        sets = pyuff.UFF(str(path)).read_sets()
    except Exception as exc:   # pyuff raises bare exceptions on truncated/garbled files
        raise UFFError(f"{path}: not a readable universal file "
                       f"({type(exc).__name__}: {exc})") from None
    sets = [sets] if isinstance(sets, dict) else list(sets)
    _check_no_repeats(path, [d for d in sets if d.get("type") == 58])
    return sets


REPEAT_FIELDS = ("func_type", "rsp_node", "rsp_dir", "ref_node", "ref_dir", "id1", "id2", "id3",
                 "id4", "id5")


def _check_no_repeats(path, d58: list[dict]) -> None:
    """A dataset 58 repeated in a file (same header fields and data) is an error: it
    would shift every later record's index."""
    seen: dict = {}
    for k, d in enumerate(d58):
        key = (tuple(str(d.get(f)) for f in REPEAT_FIELDS),
               np.asarray(d.get("x")).tobytes(), np.asarray(d.get("data")).tobytes())
        if key in seen:
            raise UFFError(f"{path}: dataset 58 #{k} repeats dataset 58 #{seen[key]} (the same "
                           "header fields and data): a duplicated record")
        seen[key] = k


def unit_factors(datasets: list[dict], where: str) -> tuple[float, float]:
    """(length, force) factors of the file's dataset 164 (SI when absent): the length
    factor must be m or mm (:data:`LENGTH_UNITS`), the force factor finite and > 0."""
    units = [d for d in datasets if d.get("type") == 164]
    if not units:
        return 1.0, 1.0
    length, force = float(units[0]["length"]), float(units[0]["force"])
    _length_unit(length, where)
    if not (np.isfinite(force) and force > 0.0):
        raise UFFError(f"{where}: dataset 164 #0 field force = {force}; expected a factor > 0")
    return length, force


def coordinates_si(datasets: list[dict], where: str) -> dict[int, tuple[float, float, float]]:
    """Node number → (x, y, z) [m] of the file's datasets 15, divided by its dataset 164
    length factor (SI value = file value / factor)."""
    length, _ = unit_factors(datasets, where)
    coords = {}
    for d in datasets:
        if d.get("type") == 15:
            for n, x, y, z in zip(d["node_nums"], d["x"], d["y"], d["z"]):
                coords[int(n)] = (float(x) / length, float(y) / length, float(z) / length)
    return coords


def _length_unit(factor: float, where: str) -> str:
    for name, f in LENGTH_UNITS.items():
        if np.isclose(factor, f, rtol=1e-9):
            return name
    raise UFFError(f"{where}: dataset 164 #0 field length = {factor}; expected the factor of "
                   f"m or mm, one of {LENGTH_UNITS}")


def ordinate_si(record: dict, kind: str, factors: tuple[float, float], where: str):
    """The record's ordinate in SI: m/s²/N (FRF), m/s² (spectrum, time), 1 (coherence)."""
    data = np.asarray(record["data"])
    if kind == "coherence":
        return data.real.astype(float)
    length, force = factors
    unit = _length_unit(length, where)
    label = str(record.get("ordinate_axis_units_lab", "")).strip()
    if label not in ACCELERATION_LABELS:
        raise UFFError(f"{where}: field ordinate_axis_units_lab = {label!r}; expected an "
                       f"acceleration in {unit}/s^2 (g is not converted automatically)")
    if ACCELERATION_LABELS[label] != unit:
        raise UFFError(f"{where}: field ordinate_axis_units_lab = {label!r} disagrees with "
                       f"dataset 164 (length unit {unit})")
    scale = 1.0 / length
    if kind == "frf":
        den = str(record.get("orddenom_axis_units_lab", "")).strip()
        if den not in FORCE_LABELS or not np.isclose(force, 1.0):
            raise UFFError(f"{where}: field orddenom_axis_units_lab = {den!r} with dataset 164 "
                           f"force factor {force}; expected N")
        scale *= force
    return data * scale


def abscissa(record: dict, where: str) -> np.ndarray:
    """The abscissa [Hz or s]: evenly spaced and increasing, else an error."""
    x = np.asarray(record["x"], dtype=float)
    if int(record.get("abscissa_spacing", 1)) != 1:
        raise UFFError(f"{where}: field abscissa_spacing = {record['abscissa_spacing']}; "
                       "expected 1 (even); motorjax does not resample")
    step = np.diff(x)
    if x.size < 2 or np.any(step <= 0.0) or np.ptp(step) > 1e-6 * np.abs(step).max():
        raise UFFError(f"{where}: abscissa is not increasing and evenly spaced")
    return x


def dataset_58(record_id: str, kind: str, x: np.ndarray, data: np.ndarray, *,
               rsp_node: int, rsp_dir: int, ref_node: int, ref_dir: int) -> dict:
    """A pyuff dataset 58 dict in SI (m/s², N, Hz or s) for one record."""
    import pyuff

    func_type = {v: k for k, v in FUNCTION_TYPES.items()}[kind]
    time = kind == "time"
    return pyuff.prepare_58(
        binary=0, id1=record_id[:80], func_type=func_type, rsp_node=rsp_node,
        rsp_dir=rsp_dir, ref_node=ref_node, ref_dir=ref_dir, data=data, x=x,
        abscissa_spacing=1, abscissa_spec_data_type=17 if time else 18,
        abscissa_axis_units_lab="s" if time else "Hz",
        ordinate_spec_data_type=0 if kind == "coherence" else 12,
        ordinate_axis_units_lab="-" if kind == "coherence" else "m/s^2",
        orddenom_spec_data_type=13 if kind == "frf" else 0,
        orddenom_axis_units_lab="N" if kind == "frf" else "NONE")


PYUFF_WRITABLE = (0, 1, 2, 3, 4, 6, 9)   # function types pyuff 2.x writes


def write_uff(path, datasets: list[dict]) -> None:
    """Write datasets (pyuff dicts) to ``path``.

    pyuff refuses to write function type 12 (spectrum), which it reads. Such records
    are written as type 0 and the function-type field (record 6, columns 1–5) is then
    set to 12; everything else is pyuff's own output.
    """
    import pyuff

    wanted = []
    f = pyuff.UFF(str(path))
    for d in datasets:
        d = dict(d)
        if d.get("type") == 58:
            wanted.append(int(d["func_type"]))
            if d["func_type"] not in PYUFF_WRITABLE:
                d["func_type"] = 0
        f.write_sets(d, "add")
    lines = Path(path).read_text().split("\n")
    k = 0
    for i in range(len(lines) - 1):
        if lines[i].strip() == "-1" and lines[i + 1].strip() == "58":
            row = i + 7                       # header, then id1–id5, then record 6
            lines[row] = f"{wanted[k]:5d}" + lines[row][5:]
            k += 1
    Path(path).write_text("\n".join(lines))


def dataset_164_si() -> dict:
    import pyuff

    return pyuff.prepare_164(units_code=1, units_description="SI", temp_mode=1, length=1.0,
                             force=1.0, temp=1.0, temp_offset=273.15)


def dataset_15(numbers, coordinates) -> dict:
    import pyuff

    xyz = np.asarray(coordinates, dtype=float)
    n = len(numbers)
    return pyuff.prepare_15(node_nums=list(numbers), def_cs=[0] * n, disp_cs=[0] * n,
                            color=[1] * n, x=xyz[:, 0], y=xyz[:, 1], z=xyz[:, 2])
