"""UFF (universal file) datasets 58, 15, 18 and 164 through pyuff, with unit handling.

pyuff reads and writes the records but applies no units. Here a dataset 58 becomes
SI values: dataset 164's factors (universal file units per SI unit, as the UFF
definition states: SI value = file value / factor) are applied using the record's
length and force exponents, and the axis labels must name the same unit system.
Acceleration in g, or a label disagreeing with dataset 164, is an error: motorjax
does not guess units. Node coordinates need a length unit: a dataset 164, or the
manifest's ``length_unit`` where the file has none.

Unit labels (records 9 and 10) are read from the file's bytes (:mod:`.uff_layout`):
``m/s^2``, ``m/s2`` and ``m/s²`` (UTF-8 or latin-1), ``mm/…`` likewise, ``N``; an
FRF's whole unit may stand in the ordinate label over a ``NONE`` denominator
(``(m/s^2)/N``, ``m/s²/N``, ``(1/N)*(m/s²)``). ``g`` (and ``g/N``) only where the
manifest's record says ``convert_g = true``. Any other label is an error naming it.

Function types (UFF 58 record 6) read: 1 time response, 4 frequency response function,
6 coherence, 12 spectrum; the others are named in errors (:data:`FUNCTION_NAMES`).
Specific data types: 12 acceleration, 13 excitation force, 18 frequency, 17 time.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from motorjax.errors import InputError
from motorjax.io.uff_layout import LayoutError, check_layout

FUNCTION_TYPES = {1: "time", 4: "frf", 6: "coherence", 12: "spectrum"}
FUNCTION_NAMES = {0: "general or unknown", 1: "time response", 2: "auto spectrum",
                  3: "cross spectrum", 4: "frequency response function", 5: "transmissibility",
                  6: "coherence", 7: "auto correlation", 8: "cross correlation",
                  9: "power spectral density", 10: "energy spectral density",
                  11: "probability density function", 12: "spectrum",
                  13: "cumulative frequency distribution", 18: "mode indicator function",
                  26: "multiple coherence", 27: "order function"}
"""UFF dataset 58 record 6 function types by name (I-DEAS Universal File Datasets)."""
DIRECTIONS = {"x": 1, "y": 2, "z": 3}
LENGTH_UNITS = {"m": 1.0, "mm": 1000.0}           # UFF 164 length factor per unit
_ACC = r"(?P<length>m|mm)/s\^2|(?P<g>g)"
ACCELERATION = re.compile(rf"\(?(?:{_ACC})\)?")
FRF_UNITS = (re.compile(rf"\(?(?:{_ACC})\)?/\(?N\)?"),
             re.compile(rf"\(1/N\)\*\((?:{_ACC})\)"),
             re.compile(rf"\((?:{_ACC})\)\*\(1/N\)"))
STANDARD_GRAVITY = 9.80665    # m/s² per g (ISO 80000-3), for convert_g only
FORCE_LABELS = ("N",)
NO_UNIT = ("", "NONE")


def unit_spelling(label: str) -> str:
    """A unit label with its spelling made one: no blanks, ``²`` and ``s2`` as ``^2``."""
    text = label.replace(" ", "").replace("²", "^2")
    return re.sub(r"/s2(?![\d^])", "/s^2", text)


class UFFError(InputError):
    """A UFF file or record that does not meet what the measurement set expects."""


def read_uff(path) -> list[dict]:
    """All datasets of a universal file (pyuff dicts), after its fixed-width layout is
    checked (:mod:`motorjax.io.uff_layout`); errors name the file. A dataset 58's unit
    labels are the file's own (decoded from its bytes), a binary one's data (and
    uneven x) the values its bytes hold."""
    import pyuff

    try:
        text = Path(path).read_bytes().decode("latin-1")     # one character per byte
    except OSError as exc:
        raise UFFError(f"{path}: cannot be read ({exc.strerror})") from None
    try:
        layout = check_layout(path, text)
    except LayoutError as exc:
        raise UFFError(str(exc)) from None
    try:
        sets = pyuff.UFF(str(path)).read_sets()
    except Exception as exc:   # pyuff raises bare exceptions on truncated/garbled files
        raise UFFError(f"{path}: not a readable universal file "
                       f"({type(exc).__name__}: {exc})") from None
    sets = [sets] if isinstance(sets, dict) else list(sets)
    d58 = [d for d in sets if d.get("type") == 58]
    if len(d58) != len(layout.labels):
        missed = [b for b in layout.blocks if b.kind == 58][len(d58):]
        line = text.count("\n", 0, missed[0].start) + 1 if missed else "?"
        raise UFFError(f"{path}: dataset 58 #{len(d58)} (line {line}) onward: pyuff reads "
                       f"{len(d58)} datasets 58 where the file's blocks hold "
                       f"{len(layout.labels)}")
    for k, (d, (ordinate, denominator)) in enumerate(zip(d58, layout.labels)):
        d["ordinate_axis_units_lab"], d["orddenom_axis_units_lab"] = ordinate, denominator
        block = layout.binary.get(k)
        if block is not None:                 # the block's own bytes (uff_layout docstring)
            d["data"] = block.data
            if block.x is not None:
                d["x"] = block.x
    _check_no_repeats(path, d58)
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


def coordinates_si(datasets: list[dict], where: str, length_unit: str | None = None,
                   cs: dict | None = None) -> dict[int, tuple[float, float, float]]:
    """Node number → global (x, y, z) [m] of the file's datasets 15: each node taken
    from its definition system (dataset 18, :mod:`motorjax.io.frames`; ``cs``: the
    file's systems when already read) and divided by the length factor. The factor is
    dataset 164's, or ``length_unit``'s ("m" or "mm", the manifest's) where the file has
    no dataset 164; with neither, an error: the coordinates' unit is not guessed."""
    from motorjax.io.frames import systems, to_global

    has_164 = any(d.get("type") == 164 for d in datasets)
    if length_unit is not None and length_unit not in LENGTH_UNITS:
        raise UFFError(f"{where}: length_unit = {length_unit!r}; expected one of "
                       f"{list(LENGTH_UNITS)}")
    if has_164:
        length, _ = unit_factors(datasets, where)
        if length_unit is not None and _length_unit(length, where) != length_unit:
            raise UFFError(f"{where}: dataset 164 says {_length_unit(length, where)}, the "
                           f"manifest's length_unit {length_unit!r}")
    elif length_unit is None:
        if any(d.get("type") == 15 for d in datasets):
            raise UFFError(f"{where}: dataset 15 #0: node coordinates without a dataset 164; "
                           "give their unit as length_unit = \"m\" or \"mm\" in the manifest")
        length = 1.0
    else:
        length = LENGTH_UNITS[length_unit]
    cs = systems(datasets, where) if cs is None else cs
    coords = {}
    for d in datasets:
        if d.get("type") != 15:
            continue
        def_cs = d.get("def_cs", np.zeros(len(d["node_nums"]), int))
        for n, c, x, y, z in zip(d["node_nums"], def_cs, d["x"], d["y"], d["z"]):
            p = to_global(cs, int(c), (float(x), float(y), float(z)),
                          f"{where}: dataset 15 node {int(n)}") / length
            coords[int(n)] = tuple(float(v) for v in p)
    return coords


def displacement_systems(datasets: list[dict]) -> dict[int, int]:
    """Node number → its dataset 15 ``disp_cs`` (0: global)."""
    nodes = {}
    for d in datasets:
        if d.get("type") == 15:
            for n, c in zip(d["node_nums"], d.get("disp_cs", [0] * len(d["node_nums"]))):
                nodes[int(n)] = int(c)
    return nodes


def _length_unit(factor: float, where: str) -> str:
    for name, f in LENGTH_UNITS.items():
        if np.isclose(factor, f, rtol=1e-9):
            return name
    raise UFFError(f"{where}: dataset 164 #0 field length = {factor}; expected the factor of "
                   f"m or mm, one of {LENGTH_UNITS}")


def _label_length(label: str, patterns, field: str, expected: str, where: str) -> str:
    spelled = unit_spelling(label)
    for pattern in patterns:
        m = pattern.fullmatch(spelled)
        if m:
            return m.group("length") or "g"
    raise UFFError(f"{where}: field {field} = {label!r}; expected {expected}")


def _found_unit(label: str, den: str, kind: str, unit: str, field: str, where: str) -> str:
    """The acceleration unit an ordinate label (over ``den``) spells: "m", "mm" (per
    s²) or "g"."""
    if kind == "frf" and den in NO_UNIT:
        return _label_length(label, FRF_UNITS, field, f"an inertance in {unit}/s^2/N (or "
                             "its acceleration over a denominator N)", where)
    found = _label_length(label, (ACCELERATION,), field, f"an acceleration in {unit}/s^2",
                          where)
    if kind == "frf" and den not in FORCE_LABELS:
        raise UFFError(f"{where}: field orddenom_axis_units_lab = {den!r}; expected N "
                       "(or NONE with the whole FRF unit in the ordinate label)")
    return found


def ordinate_si(record: dict, kind: str, factors: tuple[float, float], where: str,
                declared: str | None = None, has_164: bool = True, convert_g: bool = False):
    """The record's ordinate in SI: m/s²/N (FRF), m/s² (spectrum, time), 1 (coherence);
    the labels as the module docstring lists them. Where the file's labels say NONE,
    ``declared`` (the manifest record's ``unit``) states the unit; where both exist they
    must agree. Without a dataset 164 (``has_164`` False) the declared or labelled
    length unit sets the scale. Acceleration in g is converted (× 9.80665) only with
    ``convert_g`` (the manifest record's ``convert_g = true``); else it is an error."""
    data = np.asarray(record["data"])
    if kind == "coherence":
        return data.real.astype(float)
    length, force = factors
    unit = _length_unit(length, where) if has_164 else "m"
    label = str(record.get("ordinate_axis_units_lab", "")).strip()
    den = str(record.get("orddenom_axis_units_lab", "")).strip()
    if label in NO_UNIT:
        if kind == "frf" and den not in NO_UNIT:
            raise UFFError(f"{where}: field orddenom_axis_units_lab = {den!r} under an "
                           f"ordinate label {label!r}; expected both labels or neither")
        if declared is None:
            raise UFFError(f"{where}: field ordinate_axis_units_lab = {label!r}: the file "
                           "gives no unit; state it in the manifest's record as unit = "
                           f"\"{'m/s^2/N' if kind == 'frf' else 'm/s^2'}\"")
        found = _found_unit(declared, "NONE", kind, unit, "unit (manifest)", where)
    else:
        found = _found_unit(label, den, kind, unit, "ordinate_axis_units_lab", where)
        if declared is not None and \
                _found_unit(declared, "NONE", kind, unit, "unit (manifest)", where) != found:
            raise UFFError(f"{where}: the manifest's unit {declared!r} disagrees with field "
                           f"ordinate_axis_units_lab = {label!r}")
    if found == "g":
        if not convert_g:
            raise UFFError(f"{where}: field ordinate_axis_units_lab = {label or declared!r}: "
                           "acceleration in g, which is not converted unless the manifest's "
                           "record says convert_g = true (9.80665 m/s² per g)")
        length, unit = 1.0 / STANDARD_GRAVITY, "g"
    elif not has_164:
        length, unit = LENGTH_UNITS[found], found
    if found != unit:
        raise UFFError(f"{where}: field ordinate_axis_units_lab = {label or declared!r} "
                       f"disagrees with dataset 164 (length unit {unit})")
    scale = 1.0 / length
    if kind == "frf":
        if not np.isclose(force, 1.0):
            raise UFFError(f"{where}: dataset 164 force factor {force}; expected N (1)")
        scale *= force
    return data * scale


SPACING_RTOL = 1e-6       # ASCII keeps 6–13 digits: steps equal to that are one step


def abscissa(record: dict, where: str) -> np.ndarray:
    """The abscissa [Hz or s]: evenly spaced and increasing, else an error. An uneven
    abscissa (spacing 0) whose values are evenly spaced is read as it stands."""
    x = np.asarray(record["x"], dtype=float)
    spacing = int(record.get("abscissa_spacing", 1))
    step = np.diff(x)
    even = x.size >= 2 and bool(np.all(step > 0.0)) and \
        np.ptp(step) <= SPACING_RTOL * np.abs(step).max()
    if not even:
        detail = ("field abscissa_spacing = 0 and the abscissa values are not evenly spaced; "
                  "motorjax does not resample") if spacing != 1 else \
            "abscissa is not increasing and evenly spaced"
        raise UFFError(f"{where}: {detail}")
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
