"""The fixed-width layout of universal files, checked column by column.

pyuff reads UFF ASCII by column positions and ``float()``, which also accepts a field
that a deleted character has shifted (``float`` strips the next field's blank or the
line end), and it pairs ``-1`` delimiters, dropping a block that a truncation left
open. A file damaged that way reads as other numbers. Before pyuff reads a file, this
module checks what the UFF definition fixes for the datasets motorjax reads:

* every block opened by a ``    -1`` line is closed by one;
* every numeric field of datasets 15, 18, 58 and 164 is a number within its columns
  (Fortran ``I``, ``E`` and ``D`` edit descriptors): integers right-justified, reals
  right-justified or each followed by one blank (the ``%12.5e `` writers), the same on
  every real field of a line, so that a deleted character, which shifts only the
  fields after it, never passes;
* a record's last field may be missing altogether (Test.Lab writes dataset 164's
  record 1 without its temperature mode): nothing follows it that it could shift;
* an ASCII dataset 58 has exactly the data lines its record 7 announces, each holding
  whole fields;
* a binary dataset 58b holds exactly the bytes its ID line announces, the number its
  record 7 implies, and the closing ``    -1`` follows them (on the same line, as
  pyuff, UFFFiles.jl and older writers put it, or on the next, as Test.Lab does). The
  data are decoded here (:class:`BinaryBlock`), from exactly those bytes: pyuff
  splits a file at every ``-1``-like byte run, which binary data may hold, and reads
  an uneven abscissa at the ordinate's precision.

Formats (UFF dataset definitions, SDRC I-DEAS Universal File Datasets):

* 15, per node: ``4I10,1P3E13.5``;
* 18, per system: ``5I10``, ``20A2``, ``1P6E13.5``, ``1P3E13.5``;
* 164: record 1 ``I10,20A1,I10``, record 2 ``3D25.17``, record 3 ``D25.17``;
* 58: record 6 ``2(I5,I10),2(1X,10A1,I10,I4)``, record 7 ``3I10,3E13.5``, records 8–11
  ``I10,3I5,2(1X,20A1)``; data ``6E13.5`` (single precision), ``4E20.12`` (double, even
  abscissa), ``2(E13.5,E20.12)`` (double real, uneven) or ``1E13.5,2E20.12`` (double
  complex, uneven);
* 58b ID line ``I6,1A1,I6,I6,I12,I12,I6,I6,I12,I12``: byte order (1 little, 2 big
  endian), floating-point format (2 IEEE 754), ASCII lines (11), data bytes; the data
  per point: x (4 bytes, uneven abscissa only), then the real and imaginary parts at
  the ordinate's precision (4 or 8 bytes).

Text fields (ids, labels) are free; the unit labels of records 9 and 10 are returned
as the file's bytes decoded (:func:`check_layout`), since pyuff decodes them as UTF-8
and turns a latin-1 ``²`` into U+FFFD.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from motorjax.errors import InputError

INTEGER = re.compile(r" *[-+]?\d+")
REAL = re.compile(r" *[-+]?((\d+\.\d*|\.\d+)([EeDd][-+]?\d+)?|(?i:nan|inf|infinity))")
"""A real field; NaN and Inf pass here and are reported by the reader with the record."""
DELIMITER = "    -1"
NEWLINE = re.compile(r"\r\n|\r|\n")

RECORD_6 = (("func_type", 0, 5), ("func_id", 5, 15), ("ver_num", 15, 20),
            ("load_case", 20, 30), ("rsp_node", 41, 51), ("rsp_dir", 51, 55),
            ("ref_node", 66, 76), ("ref_dir", 76, 80))
RECORD_7 = (("ord_data_type", 0, 10), ("num_pts", 10, 20), ("abscissa_spacing", 20, 30))
RECORD_7_REAL = (("abscissa_min", 30, 43), ("abscissa_inc", 43, 56), ("z_axis_value", 56, 69))
AXES = ("abscissa", "ordinate", "orddenom", "z_axis")      # records 8–11
AXIS_FIELDS = (("spec_data_type", 0, 10), ("len_unit_exp", 10, 15), ("force_unit_exp", 15, 20),
               ("temp_unit_exp", 20, 25))
UNIT_LABEL = (46, 66)                                       # records 8–11: the units label
ID_58B = (("type", 0, 6), ("byte_ordering", 7, 13), ("fp_format", 13, 19),
          ("n_ascii_lines", 19, 31), ("n_bytes", 31, 43))
BYTE_ORDER = {1: "<", 2: ">"}
IEEE_754 = 2
VALUE_BYTES = {2: 4, 4: 8, 5: 4, 6: 8}                     # ord_data_type → bytes per number
X_BYTES = 4               # an uneven abscissa is single precision, as in 2(E13.5,E20.12)
COMPLEX = (5, 6)


class LayoutError(InputError):
    """A field that does not fill its columns as the UFF definition fixes them."""


@dataclass(frozen=True)
class BinaryBlock:
    """The data of one dataset 58b as its bytes hold them: the ordinate (complex for
    ord_data_type 5 and 6) and, for an uneven abscissa, x."""

    data: np.ndarray
    x: np.ndarray | None


@dataclass(frozen=True)
class Block:
    """Where one dataset sits in the text: its type, the offsets of its opening
    delimiter and of the end of its closing one, and of its binary data (58b only)."""

    kind: int
    start: int
    end: int
    data: tuple[int, int] | None = None


@dataclass(frozen=True)
class Layout:
    """What the check read beside pyuff: per dataset 58 (in file order) its records
    9 and 10 unit labels as the bytes say, the decoded data of binary ones, and where
    every block sits."""

    labels: tuple[tuple[str, str], ...]
    binary: dict                           # dataset 58 index → BinaryBlock
    blocks: tuple[Block, ...] = ()


def _error(line: str, name: str, start: int, stop: int, pattern, where: str) -> LayoutError:
    text = line[start:stop]
    if pattern is REAL and INTEGER.fullmatch(text):
        return LayoutError(f"{where} field {name}: {text!r} in columns {start + 1}–{stop} is an "
                           "integer where the E format needs a decimal point: a Fortran read "
                           "scales it by the format's digits (E13.5: 1 reads 1e-05), Python's "
                           "float does not; which one the writer meant is unknown")
    kind = "an integer" if pattern is INTEGER else "a number"
    return LayoutError(f"{where} field {name}: {text!r} in columns {start + 1}–{stop} is not "
                       f"{kind} filling its columns")


def _pad(text: str, width: int) -> int | None:
    """A real field's trailing blanks, None where it is no number or short."""
    body = text.rstrip(" ")
    return len(text) - len(body) if len(text) == width and REAL.fullmatch(body) else None


def _field(line: str, name: str, start: int, stop: int, pattern, where: str,
           optional: bool = False) -> str:
    text = line[start:stop]
    if optional and not text.strip() and not line[stop:].strip():
        return ""
    ok = (_pad(text, stop - start) in (0, 1)) if pattern is REAL else \
        (len(text) == stop - start and pattern.fullmatch(text) is not None)
    if not ok:
        raise _error(line, name, start, stop, pattern, where)
    return text


def _reals(line: str, fields, where: str) -> None:
    """The real fields (name, start, stop) of one line: each a number in its columns,
    all right-justified or all followed by one blank (module docstring). A deleted
    character leaves the fields before it right-justified and those after it ending in
    a blank: the first of those is named."""
    pads = [_pad(line[a:b], b - a) for _, a, b in fields]
    if len(set(pads)) == 1 and pads[0] in (0, 1):
        return
    if 0 in pads:
        k = next(i for i, p in enumerate(pads) if p != 0)
    else:
        k = next(i for i, p in enumerate(pads) if p is None or p > 1)
    name, a, b = fields[k]
    if pads[k] == 1:
        raise LayoutError(f"{where} field {name}: {line[a:b]!r} in columns {a + 1}–{b} ends "
                          "in a blank where the line's fields before it do not: a shifted "
                          "field")
    raise _error(line, name, a, b, REAL, where)


def _decoded(text: str) -> str:
    """A text field as its writer meant it: UTF-8 where its bytes are UTF-8, else
    latin-1 (the file is read one character per byte)."""
    try:
        return text.encode("latin-1").decode("utf-8")
    except UnicodeDecodeError:
        return text


def _data_widths(ord_data_type: int, spacing: int) -> tuple[int, ...]:
    """Field widths of one full ASCII data line."""
    if ord_data_type in (2, 5):
        return (13,) * 6
    if spacing == 1:
        return (20,) * 4
    return (13, 20, 13, 20) if ord_data_type == 4 else (13, 20, 20)


def _check_58_header(lines: list[str], first: int, where: str) -> dict:
    """Records 6–11 of a dataset 58 (``lines``: the block from its type line on, at
    least 12 lines); returns record 7's integers and records 9–10's unit labels."""
    if len(lines) < 12:
        raise LayoutError(f"{where}: {len(lines)} lines; a dataset 58 has 11 header lines")
    for name, a, b in RECORD_6:
        _field(lines[6], name, a, b, INTEGER, f"{where} (line {first + 6}) record 6")
    head = {name: int(_field(lines[7], name, a, b, INTEGER, f"{where} (line {first + 7}) "
                             "record 7")) for name, a, b in RECORD_7}
    _reals(lines[7], RECORD_7_REAL, f"{where} (line {first + 7}) record 7")
    for k, axis in enumerate(AXES):
        for name, a, b in AXIS_FIELDS:
            _field(lines[8 + k], f"{axis}_{name}", a, b, INTEGER,
                   f"{where} (line {first + 8 + k}) record {8 + k}")
    head["labels"] = tuple(_decoded(lines[k][slice(*UNIT_LABEL)]).strip() for k in (9, 10))
    dtype, n, spacing = head["ord_data_type"], head["num_pts"], head["abscissa_spacing"]
    if dtype not in VALUE_BYTES or spacing not in (0, 1) or n < 0:
        raise LayoutError(f"{where} (line {first + 7}) record 7: ord_data_type {dtype}, "
                          f"abscissa_spacing {spacing}, num_pts {n}; expected 2, 4, 5 or 6, "
                          "0 or 1, and a count ≥ 0")
    return head


def _check_58_data(data: list[str], head: dict, first: int, where: str) -> None:
    dtype, n, spacing = head["ord_data_type"], head["num_pts"], head["abscissa_spacing"]
    per_point = (2 if dtype in COMPLEX else 1) + (1 if spacing == 0 else 0)
    widths = _data_widths(dtype, spacing)
    remaining = n * per_point
    for i, line in enumerate(data):
        if remaining == 0:
            raise LayoutError(f"{where} (line {first + i}): data beyond the {n} points "
                              "record 7 announces (field num_pts)")
        count = min(len(widths), remaining)
        starts = np.concatenate([[0], np.cumsum(widths[:count])])
        _reals(line, [("data", int(a), int(b)) for a, b in zip(starts[:-1], starts[1:])],
               f"{where} (line {first + i})")
        if line[int(starts[-1]):].strip():
            raise LayoutError(f"{where} (line {first + i}) field data: "
                              f"{line[int(starts[-1]):]!r} after the line's {count} values")
        remaining -= count
    if remaining:
        raise LayoutError(f"{where} field num_pts: {n} points announced, the data lines end "
                          f"{remaining} values short")


def _check_164(lines: list[str], first: int, where: str) -> None:
    if len(lines) < 4:
        raise LayoutError(f"{where}: {len(lines)} lines; a dataset 164 has 4")
    _field(lines[1], "units_code", 0, 10, INTEGER, f"{where} (line {first + 1}) record 1")
    _field(lines[1], "temp_mode", 30, 40, INTEGER, f"{where} (line {first + 1}) record 1",
           optional=True)
    _reals(lines[2], [(name, 25 * k, 25 * k + 25) for k, name in
                      enumerate(("length", "force", "temp"))],
           f"{where} (line {first + 2}) record 2")
    _field(lines[3], "temp_offset", 0, 25, REAL, f"{where} (line {first + 3}) record 3")


def _check_15(lines: list[str], first: int, where: str) -> None:
    ints = ("node_nums", "def_cs", "disp_cs", "color")
    for i, line in enumerate(lines[1:], start=1):
        at = f"{where} (line {first + i})"
        for k, name in enumerate(ints):
            _field(line, name, 10 * k, 10 * k + 10, INTEGER, at)
        _reals(line, [(name, 40 + 13 * k, 53 + 13 * k) for k, name in enumerate("xyz")], at)


def _check_18(lines: list[str], first: int, where: str) -> None:
    body = lines[1:]
    if len(body) % 4:
        raise LayoutError(f"{where}: {len(body)} lines after the type line; a dataset 18 "
                          "has 4 per coordinate system")
    ints = ("cs_num", "cs_type", "ref_cs_num", "color", "method_def")
    for s in range(0, len(body), 4):
        at = f"{where} (line {first + 1 + s})"
        for k, name in enumerate(ints):
            _field(body[s], name, 10 * k, 10 * k + 10, INTEGER, at)
        _reals(body[s + 2], [(f"{p}{c}", 13 * (3 * j + m), 13 * (3 * j + m + 1))
                             for j, p in enumerate(("origin_", "x_point_")) for m, c in
                             enumerate("xyz")], f"{where} (line {first + 3 + s})")
        _reals(body[s + 3], [(f"xz_point_{c}", 13 * m, 13 * m + 13) for m, c in
                             enumerate("xyz")], f"{where} (line {first + 4 + s})")


CHECKS = {15: _check_15, 18: _check_18, 164: _check_164}


class _Cursor:
    """Lines of the text (latin-1: one character per byte) read from a position, with
    the line number kept, so that binary data can be stepped over by its byte count."""

    def __init__(self, text: str):
        self.text, self.pos, self.line = text, 0, 1

    def done(self) -> bool:
        return self.pos >= len(self.text)

    def read_line(self) -> str:
        m = NEWLINE.search(self.text, self.pos)
        end, nxt = (m.start(), m.end()) if m else (len(self.text), len(self.text))
        out = self.text[self.pos:end]
        self.pos, self.line = nxt, self.line + (1 if m else 0)
        return out

    def skip(self, n: int) -> str:
        out = self.text[self.pos:self.pos + n]
        self.line += len(NEWLINE.findall(out))
        self.pos += n
        return out


def _binary_58(cur: _Cursor, id_line: str, first: int, where: str
               ) -> tuple[dict, BinaryBlock, tuple[int, int]]:
    """A dataset 58b from its ID line on: the header, exactly its bytes, the delimiter."""
    at = f"{where} (line {first}) 58b ID line"
    ids = {name: int(_field(id_line, name, a, b, INTEGER, at))
           for name, a, b in ID_58B if name != "type"}
    if ids["byte_ordering"] not in BYTE_ORDER or ids["fp_format"] != IEEE_754 or \
            ids["n_ascii_lines"] != 11 or ids["n_bytes"] < 0:
        raise LayoutError(f"{at}: byte_ordering {ids['byte_ordering']}, fp_format "
                          f"{ids['fp_format']}, n_ascii_lines {ids['n_ascii_lines']}, n_bytes "
                          f"{ids['n_bytes']}; expected 1 or 2, 2 (IEEE 754), 11 and a count ≥ 0")
    lines = [id_line] + [cur.read_line() for _ in range(11)]
    head = _check_58_header(lines, first, where)
    dtype, n, spacing = head["ord_data_type"], head["num_pts"], head["abscissa_spacing"]
    order = BYTE_ORDER[ids["byte_ordering"]]
    point = np.dtype(([("x", f"{order}f{X_BYTES}")] if spacing == 0 else []) +
                     [(c, f"{order}f{VALUE_BYTES[dtype]}")
                      for c in (("re", "im") if dtype in COMPLEX else ("re",))])
    if ids["n_bytes"] != n * point.itemsize:
        raise LayoutError(f"{at} field n_bytes: {ids['n_bytes']} bytes; record 7's {n} points "
                          f"of ord_data_type {dtype}, abscissa_spacing {spacing} take "
                          f"{n * point.itemsize}")
    start_line, data_start = cur.line, cur.pos
    raw = cur.skip(ids["n_bytes"])
    if len(raw) < ids["n_bytes"]:
        raise LayoutError(f"{where} (line {start_line}): the file ends {ids['n_bytes'] - len(raw)}"
                          f" bytes into the {ids['n_bytes']} data bytes the ID line announces; "
                          "the file is truncated")
    rest = cur.read_line()
    if not rest:                              # the data end a line; the delimiter is next
        rest = cur.read_line()
    if rest.rstrip() != DELIMITER:
        raise LayoutError(f"{where} (line {cur.line - 1}): {rest[:20]!r} after the "
                          f"{ids['n_bytes']} data bytes; expected the closing "
                          f"{DELIMITER.strip()!r} (field n_bytes or num_pts is wrong)")
    values = np.frombuffer(raw.encode("latin-1"), dtype=point)
    data = values["re"].astype(float)
    if dtype in COMPLEX:
        data = data + 1j * values["im"].astype(float)
    return head, BinaryBlock(data, values["x"].astype(float) if spacing == 0 else None), \
        (data_start, data_start + ids["n_bytes"])


def check_layout(path, text: str) -> Layout:
    """Raise :class:`LayoutError` naming ``path``, the dataset, line, record and field of
    the first block or numeric field that breaks the fixed-width layout; else return
    the labels and binary data read (:class:`Layout`)."""
    cur = _Cursor(text)
    counts: dict[int, int] = {}
    labels, binary, blocks = [], {}, []
    while not cur.done():
        opened, offset = cur.line, cur.pos
        line = cur.read_line()
        if not line.strip():
            continue
        if line.rstrip() != DELIMITER:
            raise LayoutError(f"{path} (line {opened}): {line[:20]!r} outside a block; "
                              f"expected {DELIMITER.strip()!r} opening a dataset")
        first = cur.line
        if cur.done():
            raise LayoutError(f"{path} (line {opened}): the block opened here is not closed by "
                              f"{DELIMITER.strip()!r}; the file is truncated")
        type_line = cur.read_line()
        type_text = type_line[:6].strip() if type_line[6:7] in ("b", "B") else type_line.strip()
        is_binary = type_line[6:7] in ("b", "B")
        if not INTEGER.fullmatch(type_text):
            raise LayoutError(f"{path} (line {first}): dataset type {type_line.strip()[:20]!r} "
                              "is not a number")
        kind = int(type_text)
        number = counts.get(kind, 0)
        counts[kind] = number + 1
        where = f"{path}: dataset {kind} #{number}"
        if is_binary:
            if kind != 58:
                raise LayoutError(f"{where} (line {first}): a binary dataset {kind}b; motorjax "
                                  "reads binary data of dataset 58 only")
            head, binary[number], span = _binary_58(cur, type_line, first, where)
            labels.append(head["labels"])
            blocks.append(Block(kind, offset, cur.pos, span))
            continue
        block = [type_line]
        while True:
            if cur.done():
                raise LayoutError(f"{path} (line {opened}): the block opened here is not "
                                  f"closed by {DELIMITER.strip()!r}; the file is truncated")
            line = cur.read_line()
            if line.rstrip() == DELIMITER:
                break
            block.append(line)
        if kind == 58:
            name = f" ({block[1].strip()})" if len(block) > 1 else ""
            head = _check_58_header(block, first, where + name)
            _check_58_data(block[12:], head, first + 12, where + name)
            labels.append(head["labels"])
        elif kind in CHECKS:
            CHECKS[kind](block, first, where)
        blocks.append(Block(kind, offset, cur.pos))
    return Layout(tuple(labels), binary, tuple(blocks))
