"""The fixed-width layout of ASCII universal files, checked column by column.

pyuff reads UFF ASCII by column positions and ``float()``, which also accepts a field
that a deleted character has shifted (``float`` strips the next field's blank or the
line end), and it pairs ``-1`` delimiters, dropping a block that a truncation left
open. A file damaged that way reads as other numbers. Before pyuff reads a file, this
module checks what the UFF definition fixes for the datasets motorjax reads:

* every block opened by a ``    -1`` line is closed by one;
* every numeric field of datasets 15, 58 and 164 is a number that fills its columns,
  right-justified with nothing after it (Fortran ``I``, ``E`` and ``D`` edit
  descriptors);
* a dataset 58 has exactly the data lines its record 7 announces, each holding whole
  fields.

Formats (UFF dataset definitions, SDRC I-DEAS Universal File Datasets):

* 15, per node: ``4I10,1P3E13.5``;
* 164: record 1 ``I10,20A1,I10``, record 2 ``3D25.17``, record 3 ``D25.17``;
* 58: record 6 ``2(I5,I10),2(1X,10A1,I10,I4)``, record 7 ``3I10,3E13.5``, records 8–11
  ``I10,3I5,2(1X,20A1)``; data ``6E13.5`` (single precision), ``4E20.12`` (double, even
  abscissa), ``2(E13.5,E20.12)`` (double real, uneven) or ``1E13.5,2E20.12`` (double
  complex, uneven).

Text fields (ids, labels) are free. The data of binary 58b blocks are pyuff's to read.
"""

from __future__ import annotations

import re

from motorjax.errors import InputError

INTEGER = re.compile(r" *[-+]?\d+")
REAL = re.compile(r" *[-+]?((\d+\.\d*|\.\d+)([EeDd][-+]?\d+)?|(?i:nan|inf|infinity))")
"""A real field; NaN and Inf pass here and are reported by the reader with the record."""
DELIMITER = "    -1"

RECORD_6 = (("func_type", 0, 5), ("func_id", 5, 15), ("ver_num", 15, 20),
            ("load_case", 20, 30), ("rsp_node", 41, 51), ("rsp_dir", 51, 55),
            ("ref_node", 66, 76), ("ref_dir", 76, 80))
RECORD_7 = (("ord_data_type", 0, 10), ("num_pts", 10, 20), ("abscissa_spacing", 20, 30))
RECORD_7_REAL = (("abscissa_min", 30, 43), ("abscissa_inc", 43, 56), ("z_axis_value", 56, 69))
AXES = ("abscissa", "ordinate", "orddenom", "z_axis")      # records 8–11
AXIS_FIELDS = (("spec_data_type", 0, 10), ("len_unit_exp", 10, 15), ("force_unit_exp", 15, 20),
               ("temp_unit_exp", 20, 25))


class LayoutError(InputError):
    """A field that does not fill its columns as the UFF definition fixes them."""


def _field(line: str, name: str, start: int, stop: int, pattern, where: str) -> str:
    text = line[start:stop]
    if len(text) < stop - start or not pattern.fullmatch(text):
        kind = "an integer" if pattern is INTEGER else "a number"
        raise LayoutError(f"{where} field {name}: {text!r} in columns {start + 1}–{stop} is "
                          f"not {kind} filling its columns")
    return text


def _data_widths(ord_data_type: int, spacing: int) -> tuple[int, ...]:
    """Field widths of one full data line, and whether each line starts a new point."""
    if ord_data_type in (2, 5):
        return (13,) * 6
    if spacing == 1:
        return (20,) * 4
    return (13, 20, 13, 20) if ord_data_type == 4 else (13, 20, 20)


def _check_58(lines: list[str], first: int, where: str) -> None:
    """Records 6–11 and the data lines of one ASCII dataset 58 (``lines``: the block
    from its type line on; ``first``: that line's number in the file)."""
    if len(lines) < 12:
        raise LayoutError(f"{where}: {len(lines)} lines; a dataset 58 has 11 header lines")
    for name, a, b in RECORD_6:
        _field(lines[6], name, a, b, INTEGER, f"{where} (line {first + 6}) record 6")
    head = {name: int(_field(lines[7], name, a, b, INTEGER, f"{where} (line {first + 7}) "
                             "record 7")) for name, a, b in RECORD_7}
    for name, a, b in RECORD_7_REAL:
        _field(lines[7], name, a, b, REAL, f"{where} (line {first + 7}) record 7")
    for k, axis in enumerate(AXES):
        for name, a, b in AXIS_FIELDS:
            _field(lines[8 + k], f"{axis}_{name}", a, b, INTEGER,
                   f"{where} (line {first + 8 + k}) record {8 + k}")
    if lines[0].rstrip().endswith(("b", "B")):
        return
    dtype, n, spacing = head["ord_data_type"], head["num_pts"], head["abscissa_spacing"]
    if dtype not in (2, 4, 5, 6) or spacing not in (0, 1) or n < 0:
        raise LayoutError(f"{where} (line {first + 7}) record 7: ord_data_type {dtype}, "
                          f"abscissa_spacing {spacing}, num_pts {n}; expected 2, 4, 5 or 6, "
                          "0 or 1, and a count ≥ 0")
    per_point = (2 if dtype in (5, 6) else 1) + (1 if spacing == 0 else 0)
    widths = _data_widths(dtype, spacing)
    remaining, data = n * per_point, lines[12:]
    for i, line in enumerate(data):
        if remaining == 0:
            raise LayoutError(f"{where} (line {first + 12 + i}): data beyond the {n} points "
                              "record 7 announces (field num_pts)")
        count = min(len(widths), remaining)
        start = 0
        for w in widths[:count]:
            _field(line, "data", start, start + w, REAL, f"{where} (line {first + 12 + i})")
            start += w
        if line[start:].strip():
            raise LayoutError(f"{where} (line {first + 12 + i}) field data: "
                              f"{line[start:]!r} after the line's {count} values")
        remaining -= count
    if remaining:
        raise LayoutError(f"{where} field num_pts: {n} points announced, the data lines end "
                          f"{remaining} values short")


def _check_164(lines: list[str], first: int, where: str) -> None:
    if len(lines) < 4:
        raise LayoutError(f"{where}: {len(lines)} lines; a dataset 164 has 4")
    _field(lines[1], "units_code", 0, 10, INTEGER, f"{where} (line {first + 1}) record 1")
    _field(lines[1], "temp_mode", 30, 40, INTEGER, f"{where} (line {first + 1}) record 1")
    for k, name in enumerate(("length", "force", "temp")):
        _field(lines[2], name, 25 * k, 25 * k + 25, REAL, f"{where} (line {first + 2}) record 2")
    _field(lines[3], "temp_offset", 0, 25, REAL, f"{where} (line {first + 3}) record 3")


def _check_15(lines: list[str], first: int, where: str) -> None:
    ints = ("node_nums", "def_cs", "disp_cs", "color")
    for i, line in enumerate(lines[1:], start=1):
        at = f"{where} (line {first + i})"
        for k, name in enumerate(ints):
            _field(line, name, 10 * k, 10 * k + 10, INTEGER, at)
        for k, name in enumerate("xyz"):
            _field(line, name, 40 + 13 * k, 53 + 13 * k, REAL, at)


CHECKS = {15: _check_15, 58: _check_58, 164: _check_164}


def check_layout(path, text: str) -> None:
    """Raise :class:`LayoutError` naming ``path``, the dataset, line, record and field of
    the first block or numeric field that breaks the fixed-width layout."""
    lines = re.split("\r\n|\r|\n", text)
    counts: dict[int, int] = {}
    i = 0
    while i < len(lines):
        if not lines[i].strip():
            i += 1
            continue
        if lines[i].rstrip() != DELIMITER:
            raise LayoutError(f"{path} (line {i + 1}): {lines[i][:20]!r} outside a block; "
                              f"expected {DELIMITER.strip()!r} opening a dataset")
        start = i + 1
        try:
            end = next(j for j in range(start, len(lines)) if lines[j].rstrip() == DELIMITER)
        except StopIteration:
            raise LayoutError(f"{path} (line {i + 1}): the block opened here is not closed by "
                              f"{DELIMITER.strip()!r}; the file is truncated") from None
        block = lines[start:end]
        type_text = block[0].strip() if block else ""
        binary = type_text[-1:].lower() == "b"
        if not INTEGER.fullmatch(type_text[:-1] if binary else type_text):
            raise LayoutError(f"{path} (line {start + 1}): dataset type {type_text!r} is not a "
                              "number")
        kind = int(type_text[:-1] if binary else type_text)
        if binary:
            return                # binary data may hold delimiter-like bytes: pyuff's to read
        number = counts.get(kind, 0)
        counts[kind] = number + 1
        if kind in CHECKS:
            name = f" ({block[1].strip()})" if kind == 58 and len(block) > 1 else ""
            CHECKS[kind](block, start + 1, f"{path}: dataset {kind} #{number}{name}")
        i = end + 1
