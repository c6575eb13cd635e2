"""Measurement sets: a folder with ``manifest.toml`` and UFF files (the format of
docs/guides/measurement-sets.md).

``manifest.toml``::

    name = "atlas_rig"
    synthetic = true                     # false for real test data
    description = "..."
    nodes_file = "nodes.uff"             # datasets 15 (and 18): node numbers, coordinates
    length_unit = "mm"                   # only where nodes_file has no dataset 164: its unit
    exponential_window_s = 0.217         # optional: time constant τ of the hammer tests'
                                         # exponential window w = exp(-t/τ); omit if none

    [nodes]                              # node name → UFF node number
    "KT hammer" = 3

    [[records]]
    id = "KT/frf/KT hammer:z/KT hammer:z"   # unique
    file = "frf.uff"                     # UFF file in the folder
    index = 0                            # position among that file's datasets 58
    kind = "frf"                         # frf | coherence | spectrum | runup | time
    part = "KT"                          # a hammer-tested part of the motor's config
                                         #   (the Atlas: KT | KTA | stator | assembly) | motor
    response = "KT hammer:z"             # node:direction, direction x | y | z
    reference = "KT hammer:z"            # FRF/coherence: the force; else omitted
    rpm = 10000.0                        # running data (spectrum, runup, time)
    role = "fit"                         # fit | heldout
    unit = "m/s^2/N"                     # only where the file's unit labels say NONE
    convert_g = true                     # only to read acceleration in g (× 9.80665)

A Brüel & Kjær or Simcenter Testlab export enters the same way: put its UFF files in
a folder and write the manifest that says what each record is. Directions in the
manifest are global: a record whose node has a displacement system (datasets 15 and
18 of the nodes file) is read in the global frame, with the sign a local axis along
−X gives it (:mod:`motorjax.io.frames`). Every record is
checked against the manifest when the set is read, and the first bad one raises a
:class:`MeasurementError` naming the file, record and field. Nothing is fixed
silently: no NaN-to-zero, no resampling, no unit guessing.
"""

from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from motorjax.errors import InputError
from motorjax.io import uff
from motorjax.io.frames import systems

FRF, COHERENCE, SPECTRUM, RUNUP, TIME = "frf", "coherence", "spectrum", "runup", "time"
KINDS = (FRF, COHERENCE, SPECTRUM, RUNUP, TIME)
FUNCTION_OF_KIND = {FRF: "frf", COHERENCE: "coherence", SPECTRUM: "spectrum",
                    RUNUP: "spectrum", TIME: "time"}
HAMMER_PARTS = ("KT", "KTA", "stator", "assembly")
"""The Atlas' parts hammer-tested free-free, in the thesis' order (Tables 4.2–4.5);
another motor's are its config's (:func:`motorjax.flexbody.housing.hammer_parts`)."""
MOTOR = "motor"
FIT, HELDOUT = "fit", "heldout"
ROLES = (FIT, HELDOUT)
RUNNING = (SPECTRUM, RUNUP, TIME)
WITH_REFERENCE = (FRF, COHERENCE)
COHERENCE_ROUNDING = 1e-6
"""How far an estimated coherence may stray outside [0, 1] by rounding in the file
(UFF ASCII keeps 12 digits); anything further is an error, never clipped."""


class MeasurementError(InputError):
    """A measurement set that does not meet the contract; the message says where."""


@dataclass(frozen=True)
class Record:
    """One measured function in SI: x [Hz, or s for time], data [m/s²/N, m/s², or 1]."""

    id: str
    kind: str
    part: str
    response: tuple[str, str]
    reference: tuple[str, str] | None
    rpm: float | None
    role: str
    x: np.ndarray
    data: np.ndarray
    file: str = ""
    index: int = 0

    @property
    def unit(self) -> str:
        return {"frf": "m/s^2/N", "coherence": "1", "time": "m/s^2"}.get(self.kind, "m/s^2")


@dataclass(frozen=True)
class MeasurementSet:
    """Records, node names → (UFF number, position [m]) and the set's description."""

    name: str
    records: tuple[Record, ...]
    nodes: dict
    synthetic: bool = True
    description: str = ""
    exponential_window_s: float | None = None   # τ of the FRFs' exponential window (None: none)

    def select(self, *, kind=None, part=None, role=None, response=None) -> list[Record]:
        """Records matching every given field (None: any)."""
        out = []
        for r in self.records:
            if ((kind is None or r.kind == kind) and (part is None or r.part == part)
                    and (role is None or r.role == role)
                    and (response is None or r.response == tuple(response))):
                out.append(r)
        return out

    def get(self, record_id: str) -> Record:
        for r in self.records:
            if r.id == record_id:
                return r
        raise MeasurementError(f"measurement set {self.name!r}: no record {record_id!r}")


def _node_dir(text, nodes: dict, where: str) -> tuple[str, str]:
    if not isinstance(text, str) or ":" not in text:
        raise MeasurementError(f"{where}: expected 'NODE:DIR', got {text!r}")
    name, _, direction = text.rpartition(":")
    if name not in nodes:
        raise MeasurementError(f"{where}: unknown node {name!r}; the manifest's [nodes] "
                               f"has {sorted(nodes)}")
    if direction not in uff.DIRECTIONS:
        raise MeasurementError(f"{where}: unknown direction {direction!r}; expected x, y or z")
    return name, direction


def _choice(entry: dict, key: str, choices, where: str):
    value = entry.get(key)
    if value not in choices:
        raise MeasurementError(f"{where}: field {key} = {value!r}; expected one of {list(choices)}")
    return value


def _global_direction(rec: dict, prefix: str, frames, node: int, at: str) -> tuple[str, float]:
    """(global axis, sign) of a record's response or reference direction, through its
    node's displacement system in the nodes file (:mod:`motorjax.io.frames`)."""
    from motorjax.io.frames import FrameError, global_direction

    code = int(rec.get(f"{prefix}_dir", 0))
    if abs(code) not in uff.DIRECTIONS.values():
        raise MeasurementError(f"{at}: field {prefix}_dir = {rec.get(f'{prefix}_dir')}; "
                               "expected a translation ±1, ±2 or ±3")
    disp_cs, cs = frames
    try:
        axis, sign = global_direction(cs, disp_cs.get(node, 0), abs(code),
                                      f"{at}: field {prefix}_dir (node {node})")
    except FrameError as exc:
        raise MeasurementError(str(exc)) from None
    return axis, sign * (1.0 if code > 0 else -1.0)     # UFF: −3 is the −Z direction


def _record_from(entry: dict, k: int, folder: Path, numbers: dict, cache: dict,
                 frames) -> Record:
    where = f"{folder / 'manifest.toml'}: records[{k}]"
    for key in ("id", "file", "index", "kind", "part", "response", "role"):
        if key not in entry:
            raise MeasurementError(f"{where}: missing field {key}")
    kind = _choice(entry, "kind", KINDS, where)
    part = entry["part"]
    if not isinstance(part, str) or not part.strip():
        raise MeasurementError(f"{where}: field part = {part!r}; expected the name of one of "
                               f"the motor config's hammer-tested parts (the Atlas: "
                               f"{list(HAMMER_PARTS)}) or {MOTOR!r}")
    role = _choice(entry, "role", ROLES, where)
    where = f"{where} ({entry['id']})"
    response = _node_dir(entry["response"], numbers, f"{where}: field response")
    reference = None
    if kind in WITH_REFERENCE:
        if "reference" not in entry:
            raise MeasurementError(f"{where}: missing field reference (the force node:dir)")
        reference = _node_dir(entry["reference"], numbers, f"{where}: field reference")
    rpm = entry.get("rpm")
    if kind in RUNNING and not (isinstance(rpm, (int, float)) and np.isfinite(rpm) and rpm > 0):
        raise MeasurementError(f"{where}: field rpm = {rpm!r}; running data needs a speed > 0")
    path = folder / entry["file"]
    if not path.exists():
        raise MeasurementError(f"{where}: field file: {path} does not exist")
    if path not in cache:
        try:
            cache[path] = uff.read_uff(path)
        except uff.UFFError as exc:
            raise MeasurementError(str(exc)) from None
    datasets = cache[path]
    d58 = [d for d in datasets if d.get("type") == 58]
    idx = entry["index"]
    if not isinstance(idx, int) or not 0 <= idx < len(d58):
        raise MeasurementError(f"{where}: field index = {idx!r}; {path.name} has "
                               f"{len(d58)} datasets 58")
    rec = d58[idx]
    at = f"{path}: dataset 58 #{idx} ({entry['id']})"
    code = int(rec.get("func_type", -1))
    func = uff.FUNCTION_TYPES.get(code)
    if func != FUNCTION_OF_KIND[kind]:
        raise MeasurementError(f"{at}: field func_type = {rec.get('func_type')} "
                               f"({uff.FUNCTION_NAMES.get(code, 'unknown')}); the manifest "
                               f"says {kind}")
    sign = 1.0
    dofs = [("rsp", response)] + ([("ref", reference)] if reference is not None else [])
    for prefix, (node, direction) in dofs:
        if int(rec.get(f"{prefix}_node", -1)) != numbers[node]:
            raise MeasurementError(f"{at}: field {prefix}_node = {rec.get(f'{prefix}_node')}; "
                                   f"the manifest implies {numbers[node]}")
        axis, s = _global_direction(rec, prefix, frames, numbers[node], at)
        if axis != direction:
            raise MeasurementError(f"{at}: field {prefix}_dir = {rec.get(f'{prefix}_dir')} "
                                   f"(global {'-' if s < 0 else '+'}{axis.upper()}); the "
                                   f"manifest says {node}:{direction}")
        sign *= s
    try:
        x = uff.abscissa(rec, at)
        unit = entry.get("unit")
        if unit is not None and not isinstance(unit, str):
            raise MeasurementError(f"{where}: field unit = {unit!r}; expected a unit text "
                                   "such as \"m/s^2/N\"")
        convert_g = entry.get("convert_g", False)
        if not isinstance(convert_g, bool):
            raise MeasurementError(f"{where}: field convert_g = {convert_g!r}; expected true "
                                   "or false")
        data = uff.ordinate_si(rec, kind, uff.unit_factors(datasets, str(path)), at, unit,
                               any(d.get("type") == 164 for d in datasets), convert_g)
    except uff.UFFError as exc:
        raise MeasurementError(str(exc)) from None
    if sign < 0 and kind != COHERENCE and (kind in (FRF, TIME) or np.iscomplexobj(data)):
        data = -data            # a local axis along −X: the record's sign in the global frame
    if data.shape != x.shape:
        raise MeasurementError(f"{at}: {data.size} ordinate values for {x.size} abscissa values")
    if not np.all(np.isfinite(data)):
        bad = int(np.flatnonzero(~np.isfinite(data))[0])
        raise MeasurementError(f"{at}: field data has NaN/inf (first at abscissa {x[bad]:g})")
    if kind == FRF and not np.iscomplexobj(data):
        raise MeasurementError(f"{at}: field ord_data_type: an FRF must be complex")
    if kind == COHERENCE and (np.iscomplexobj(data) or np.min(data) < -COHERENCE_ROUNDING
                              or np.max(data) > 1.0 + COHERENCE_ROUNDING):
        raise MeasurementError(f"{at}: field data: a coherence must be real and within "
                               f"[0, 1], got values in [{np.min(np.real(data)):g}, "
                               f"{np.max(np.real(data)):g}]")
    return Record(entry["id"], kind, part, response, reference,
                  None if rpm is None else float(rpm), role, x, data, entry["file"], idx)


def read_set(folder) -> MeasurementSet:
    """Read and validate a measurement set (see the module docstring)."""
    folder = Path(folder)
    path = folder / "manifest.toml"
    if not path.exists():
        raise MeasurementError(f"{folder}: not a measurement set (no manifest.toml)")
    try:
        manifest = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise MeasurementError(f"{path}: {toml_error(exc, path)}") from None
    for key in ("name", "nodes", "nodes_file", "records"):
        if key not in manifest:
            raise MeasurementError(f"{path}: missing key {key}")
    numbers = dict(manifest["nodes"])
    node_file = folder / manifest["nodes_file"]
    if not node_file.is_file():
        raise MeasurementError(f"{path}: field nodes_file: {node_file} does not exist")
    length_unit = manifest.get("length_unit")
    try:
        node_sets = uff.read_uff(node_file)
        cs = systems(node_sets, str(node_file))
        coords = uff.coordinates_si(node_sets, str(node_file), length_unit, cs)
        frames = (uff.displacement_systems(node_sets), cs)
    except InputError as exc:
        raise MeasurementError(str(exc)) from None
    nodes = {}
    for name, num in numbers.items():
        if num not in coords:
            raise MeasurementError(f"{path}: node {name!r} = {num} is not in {node_file.name}")
        nodes[name] = (num, coords[num])
    cache: dict = {}
    records, seen, keys = [], set(), {}
    for k, entry in enumerate(manifest["records"]):
        rec = _record_from(entry, k, folder, numbers, cache, frames)
        if rec.id in seen:
            raise MeasurementError(f"{path}: records[{k}]: duplicate id {rec.id!r}")
        key = (rec.kind, rec.part, rec.response, rec.reference, rec.rpm)
        if key in keys:
            raise MeasurementError(f"{path}: records[{k}] ({rec.id}) duplicates record "
                                   f"{keys[key]!r} (same kind, part, nodes and rpm)")
        seen.add(rec.id)
        keys[key] = rec.id
        records.append(rec)
    _check_coherence_grids(records, path)
    tau = manifest.get("exponential_window_s")
    if tau is not None and (isinstance(tau, bool) or not isinstance(tau, (int, float))
                            or not tau > 0):
        raise MeasurementError(f"{path}: exponential_window_s must be the window's time "
                               f"constant in s (> 0), got {tau!r}")
    return MeasurementSet(manifest["name"], tuple(records), nodes,
                          bool(manifest.get("synthetic", False)), manifest.get("description", ""),
                          None if tau is None else float(tau))


def toml_error(exc: tomllib.TOMLDecodeError, path: Path) -> str:
    """tomllib's message, with the line number where it says only "at end of document"
    (a truncated file)."""
    text = str(exc)
    if "at end of document" in text:
        lines = path.read_text(errors="replace").count("\n") + 1
        text = text.replace("at end of document", f"at end of document, line {lines}")
    return text


def _check_coherence_grids(records, path) -> None:
    frfs = {(r.part, r.response, r.reference): r for r in records if r.kind == "frf"}
    for r in records:
        f = frfs.get((r.part, r.response, r.reference)) if r.kind == "coherence" else None
        if f is not None and (f.x.shape != r.x.shape or not np.allclose(f.x, r.x)):
            raise MeasurementError(f"{path}: record {r.id!r}: frequency grid differs from "
                                   f"its FRF {f.id!r}")


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    text = str(v).replace("\\", "\\\\").replace('"', '\\"')
    # TOML basic strings hold no raw control characters: escape them (\n, \uXXXX)
    text = "".join(c if ord(c) >= 0x20 and c != "\x7f" else ("\\n" if c == "\n" else
                   f"\\u{ord(c):04x}") for c in text)
    return '"' + text + '"'


def write_set(folder, mset: MeasurementSet, *, file_of=lambda r: f"{r.kind}.uff") -> None:
    """Write ``mset`` as UFF files + ``manifest.toml`` (SI, dataset 164 in every file).

    file_of(record) names the UFF file of each record. Files are written next to their
    final names and moved into place, the manifest last, so that an interrupted write
    never leaves a set that reads as complete.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    numbers = {name: num for name, (num, _) in mset.nodes.items()}
    groups: dict[str, list[Record]] = {}
    for r in mset.records:
        groups.setdefault(file_of(r), []).append(r)
    (folder / "manifest.toml").unlink(missing_ok=True)
    entries = []

    def write(name, datasets):
        tmp = folder / f".{name}.tmp"
        tmp.unlink(missing_ok=True)
        uff.write_uff(tmp, datasets)
        tmp.replace(folder / name)

    write("nodes.uff", [uff.dataset_164_si(),
                        uff.dataset_15(list(numbers.values()),
                                       [mset.nodes[n][1] for n in numbers])])
    for name, recs in groups.items():
        sets = [uff.dataset_164_si()]
        for i, r in enumerate(recs):
            ref = r.reference or r.response
            sets.append(uff.dataset_58(r.id, FUNCTION_OF_KIND[r.kind], r.x, r.data,
                rsp_node=numbers[r.response[0]], rsp_dir=uff.DIRECTIONS[r.response[1]],
                ref_node=numbers[ref[0]], ref_dir=uff.DIRECTIONS[ref[1]]))
            entries.append(dataclasses.replace(r, file=name, index=i))
        write(name, sets)
    lines = [f"name = {_toml_value(mset.name)}", f"synthetic = {_toml_value(mset.synthetic)}",
             f"description = {_toml_value(mset.description)}", 'nodes_file = "nodes.uff"']
    if mset.exponential_window_s is not None:
        lines.append(f"exponential_window_s = {_toml_value(mset.exponential_window_s)}")
    lines += ["", "[nodes]"]
    lines += [f"{_toml_value(n)} = {num}" for n, num in numbers.items()]
    for r in entries:
        lines += ["", "[[records]]"]
        fields = {"id": r.id, "file": r.file, "index": r.index, "kind": r.kind, "part": r.part,
                  "response": ":".join(r.response)}
        if r.reference is not None:
            fields["reference"] = ":".join(r.reference)
        if r.rpm is not None:
            fields["rpm"] = float(r.rpm)
        fields["role"] = r.role
        lines += [f"{k} = {_toml_value(v)}" for k, v in fields.items()]
    tmp = folder / ".manifest.toml.tmp"
    tmp.write_text("\n".join(lines) + "\n")
    tmp.replace(folder / "manifest.toml")
