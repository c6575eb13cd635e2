"""Seeded damage to a measurement set, and the judgement of how the reader took it.

The reliability benchmark (``bench/fuzz_reader.py``) and the test suite draw cases
from here. A case takes one UFF file of a set, with the manifest cut down to that
file's records (so a case reads in milliseconds), and damages the file or the
manifest in one of the ways real exports and hand-written manifests go wrong
(:data:`MUTATIONS`). :func:`judge` then runs ``python -m motorjax.io check`` on it.
Exactly two outcomes are right:

* ``"same"``: the set reads exactly as the undamaged one (the damage hit a text field
  or a blank that carries no value);
* ``"error"``: exit status 2 with one line on stderr that names the damaged file (or
  the manifest), the record (``records[k]``, ``dataset 58 #k``) or line, and the field.

Every other result is a failure: ``"vague"`` (exit 2, but the message does not say
where), ``"changed"`` (it read, with other values: silently wrong) or ``"crash"``
(any other exception).

Changing one valid number into another valid number is not drawn: the result is a
different but well-formed measurement, and UFF has no checksum that any reader could
check it against. So in binary 58b data no byte is changed (any byte change is another
number); bytes are deleted there instead (``delete_binary_byte``), and the other
mutations act on the ASCII lines around the data. Removing a manifest record is not
drawn either: a manifest may name a subset of a file's records.
"""

from __future__ import annotations

import contextlib
import io
import random
import re
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np

NUMBER = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([EeDd][-+]?\d+)?")
REPLACEMENTS = "abcxyzEeDd.,;:+-/*#_ 0123456789\t"
UNIT_LABELS = ("g", "mm/s^2", "m/s", "in/s^2", "m/s^2/N", "N", "", "m s^-2", "G")
DENOMINATOR_LABELS = ("lbf", "kN", "", "m/s^2", "n")
MILLIMETRE = "1.0000000000000000D+03"
FACTORS = (MILLIMETRE, "1.0000000000000001D+00", "3.9370078740157481D+01",
           "2.2480894387096000D-01", "0.0000000000000000D+00", "-1.000000000000000D+00")
FUNCTION_TYPES = (0, 1, 2, 3, 4, 6, 9, 12)
LOCATION = re.compile(r"records\[\d+\]|dataset \d+ #\d+|\bline \d+|"
                      r"nodes_file|\[nodes\]|node '|missing key")
RIGHT = ("same", "error")


@dataclass(frozen=True)
class Case:
    """One damaged copy: which file, which mutation, what was done (for the report)."""

    seed: int
    mutation: str
    file: str
    detail: str


def _layout_blocks(text: str):
    """The blocks of an undamaged file (:class:`motorjax.io.uff_layout.Block`)."""
    from motorjax.io.uff_layout import check_layout

    return check_layout("", text).blocks


def blocks(text: str) -> list[tuple[int, int, str]]:
    """(first line, last line, dataset type) of each ``-1``-delimited block, by line of
    ``text.split("\n")``, binary 58b blocks stepped over by their byte count."""
    return [(text.count("\n", 0, b.start), text.count("\n", 0, max(b.start, b.end - 1)),
             str(b.kind)) for b in _layout_blocks(text)]


def binary_lines(text: str) -> set[int]:
    """Lines of ``text.split("\n")`` holding binary data (58b), where no numeric token
    is drawn: a changed byte there is another valid number (module docstring)."""
    out: set[int] = set()
    for b in _layout_blocks(text):
        if b.data is not None:
            out.update(range(text.count("\n", 0, b.data[0]), text.count("\n", 0, b.end) + 1))
    return out


def _numbers(lines: list[str], rng: random.Random, skip: set[int] = frozenset()):
    """(line, start, stop) of a numeric token, drawn uniformly over lines that have one
    (not the lines in ``skip``)."""
    for _ in range(1000):
        i = rng.randrange(len(lines))
        tokens = [m.span() for m in NUMBER.finditer(lines[i])] if i not in skip else []
        if tokens:
            return (i, *rng.choice(tokens))
    raise ValueError("no numeric field found")


def _parses_as_other_number(old: str, new: str) -> bool:
    """Whether the field ``new`` is a well-formed number different from ``old``."""
    def value(t):
        t = t.strip().replace("D", "E").replace("d", "e")
        return float(t) if NUMBER.fullmatch(t) else None
    v_new = value(new)
    return v_new is not None and v_new != value(old)


def flip(text: str, rng: random.Random):
    """Replace one character of a numeric field (never by one making another number)."""
    lines, skip = text.split("\n"), binary_lines(text)
    for _ in range(1000):
        i, a, b = _numbers(lines, rng, skip)
        k = rng.randrange(max(0, a - 1), b)      # the field and the blank before it
        c = rng.choice(REPLACEMENTS)
        line = lines[i]
        new = line[:k] + c + line[k + 1:]
        lo, hi = max(0, a - 1), b
        if c != line[k] and not _parses_as_other_number(line[lo:hi], new[lo:hi]):
            lines[i] = new
            return "\n".join(lines), f"line {i + 1} col {k + 1}: {line[k]!r} -> {c!r}"
    raise ValueError("no flip found")


def delete(text: str, rng: random.Random):
    """Delete one character of a numeric field."""
    lines = text.split("\n")
    i, a, b = _numbers(lines, rng, binary_lines(text))
    k = rng.randrange(a, b)
    line = lines[i]
    lines[i] = line[:k] + line[k + 1:]
    return "\n".join(lines), f"line {i + 1} col {k + 1}: deleted {line[k]!r}"


def delete_byte(text: str, rng: random.Random):
    """Delete one byte of a binary 58b block's data (None: the file has none)."""
    spans = [b.data for b in _layout_blocks(text) if b.data and b.data[1] > b.data[0]]
    if not spans:
        return None
    a, b = rng.choice(spans)
    k = rng.randrange(a, b)
    return text[:k] + text[k + 1:], f"binary data byte {k - a} of {b - a} deleted"


def truncate(text: str, rng: random.Random):
    """Cut the file at a random offset."""
    k = rng.randrange(len(text))
    return text[:k], f"cut at character {k} of {len(text)}"


def _block_line(text: str, rng: random.Random, kind: str, offset: int):
    lines = text.split("\n")
    found = [b for b in blocks(text) if b[2] == kind]
    if not found:
        return None
    first, _, _ = rng.choice(found)
    return lines, first + offset


def unit_label(text: str, rng: random.Random):
    """Change a dataset 58's ordinate or denominator unit label, or a dataset 164 factor."""
    choice = rng.randrange(3)
    if choice < 2:
        hit = _block_line(text, rng, "58", 10 + choice)   # records 9 / 10: ordinate, denom.
        if hit:
            lines, i = hit
            labels = UNIT_LABELS if choice == 0 else DENOMINATOR_LABELS
            old = lines[i][46:66]
            new = rng.choice([lab for lab in labels if lab != old.strip()])
            lines[i] = lines[i][:46] + f"{new:<20s}" + lines[i][66:]
            return "\n".join(lines), f"line {i + 1}: label {old.strip()!r} -> {new!r}"
    hit = _block_line(text, rng, "164", 3)               # record 2: length, force, temp
    if hit is None:
        return None
    lines, i = hit
    k = rng.randrange(2)
    old = lines[i][25 * k:25 * k + 25]
    valid = () if blocks(text)[-1][2] == "58" else (MILLIMETRE,)   # 15: no label to disagree
    new = rng.choice([f for f in FACTORS if f != old.strip() and not (k == 0 and f in valid)])
    lines[i] = lines[i][:25 * k] + f"{new:>25s}" + lines[i][25 * k + 25:]
    return "\n".join(lines), f"line {i + 1}: dataset 164 {('length', 'force')[k]} factor -> {new}"


def function_type(text: str, rng: random.Random):
    """Give a dataset 58 another function type (record 6, columns 1–5)."""
    hit = _block_line(text, rng, "58", 7)
    if hit is None:
        return None
    lines, i = hit
    old = int(lines[i][:5])
    new = rng.choice([t for t in FUNCTION_TYPES if t != old])
    lines[i] = f"{new:5d}" + lines[i][5:]
    return "\n".join(lines), f"line {i + 1}: function type {old} -> {new}"


def _block_edit(text: str, rng: random.Random, repeat: bool):
    """Repeat one dataset 58 right after itself, or remove it."""
    found = [b for b in blocks(text) if b[2] == "58"]
    if not found:
        return None
    first, last, _ = rng.choice(found)
    lines = text.split("\n")
    lines[last + 1 if repeat else first:last + 1] = lines[first:last + 1] if repeat else []
    return "\n".join(lines), f"dataset 58 at line {first + 1} {'repeated' if repeat else 'removed'}"


def duplicate_block(text: str, rng: random.Random):
    return _block_edit(text, rng, repeat=True)


def drop_block(text: str, rng: random.Random):
    return _block_edit(text, rng, repeat=False)


UFF_MUTATIONS = {"truncate": truncate, "flip": flip, "delete": delete,
                 "delete_binary_byte": delete_byte, "unit": unit_label,
                 "function_type": function_type, "duplicate_dataset": duplicate_block,
                 "missing_dataset": drop_block}


def _manifest_file(text: str, rng: random.Random):
    values = list(re.finditer(r'^file = "([^"]*)"$', text, re.M))
    m = rng.choice(values)
    return text[:m.start(1)] + "missing.uff" + text[m.end(1):], f"{m.group(1)} -> missing.uff"


def _manifest_node(text: str, rng: random.Random):
    values = list(re.finditer(r'^(response|reference) = "([^":]*):', text, re.M))
    m = rng.choice(values)
    return text[:m.start(2)] + "nowhere" + text[m.end(2):], f"{m.group(1)} node -> 'nowhere'"


def _manifest_node_number(text: str, rng: random.Random):
    values = list(re.finditer(r'^("[^"]*") = (\d+)$', text, re.M))
    m = rng.choice(values)
    return text[:m.start(2)] + "999" + text[m.end(2):], f"node {m.group(1)} -> 999"


def _manifest_nodes_file(text: str, rng: random.Random):
    m = re.search(r'^nodes_file = "([^"]*)"$', text, re.M)
    return text[:m.start(1)] + "nodes_missing.uff" + text[m.end(1):], "nodes_file missing"


def _manifest_duplicate_record(text: str, rng: random.Random):
    head, *records = text.split("\n[[records]]\n")
    k = rng.randrange(len(records))
    copy = records[k].rstrip("\n") + "\n"
    if rng.random() < 0.5:
        copy = re.sub(r'^id = "', 'id = "copy of ', copy, count=1, flags=re.M)
    records.insert(k + 1, copy)
    return "\n[[records]]\n".join([head, *records]), f"records[{k}] repeated"


def _manifest_truncate(text: str, rng: random.Random):
    k = rng.randrange(len(text))
    return text[:k], f"manifest cut at character {k}"


MANIFEST_MUTATIONS = {"manifest_missing_file": _manifest_file,
                      "manifest_unknown_node": _manifest_node,
                      "manifest_node_number": _manifest_node_number,
                      "manifest_missing_nodes_file": _manifest_nodes_file,
                      "manifest_duplicate_record": _manifest_duplicate_record,
                      "manifest_truncate": _manifest_truncate}
MUTATIONS = (*UFF_MUTATIONS, *MANIFEST_MUTATIONS)
BINARY_ONLY = ("delete_binary_byte",)     # drawn only on sets with binary 58b files


def manifest_for(text: str, file: str) -> str:
    """The manifest with only the records stored in ``file``."""
    head, *records = text.split("\n[[records]]\n")
    kept = [r for r in records if re.search(rf'^file = "{re.escape(file)}"$', r, re.M)]
    return "\n[[records]]\n".join([head, *kept])


def data_files(source: Path) -> list[str]:
    """The UFF files that the manifest's records name, in order."""
    text = (source / "manifest.toml").read_text()
    return list(dict.fromkeys(re.findall(r'^file = "([^"]*)"$', text, re.M)))


def base_case(source: Path, folder: Path, file: str) -> None:
    """``folder``: ``file``, the nodes file and the manifest cut down to ``file``."""
    folder.mkdir(parents=True, exist_ok=True)
    text = (source / "manifest.toml").read_text()
    for name in {file, _nodes_file(source)}:
        shutil.copyfile(source / name, folder / name)
    (folder / "manifest.toml").write_text(manifest_for(text, file))


def make_case(source: Path, folder: Path, seed: int) -> Case:
    """Draw case ``seed``: a file, a mutation, and the damaged copy in ``folder``."""
    rng = random.Random(seed)
    file = rng.choice(data_files(source))
    base_case(source, folder, file)
    while True:
        mutation = rng.choice(MUTATIONS)
        if mutation in UFF_MUTATIONS:
            target = folder / (file if rng.random() < 0.85 else _nodes_file(folder))
            # bytes as characters, line ends as they are (read_text would turn a CR
            # in binary data into LF)
            result = UFF_MUTATIONS[mutation](target.read_bytes().decode("latin-1"), rng)
        else:
            target = folder / "manifest.toml"
            result = MANIFEST_MUTATIONS[mutation](target.read_text(), rng)
        if result is not None:
            break
    text, detail = result
    target.write_bytes(text.encode("utf-8" if target.name == "manifest.toml" else "latin-1"))
    return Case(seed, mutation, target.name, detail)


def _nodes_file(folder: Path) -> str:
    text = (folder / "manifest.toml").read_text()
    return re.search(r'^nodes_file = "([^"]*)"$', text, re.M).group(1)


def fingerprint(mset) -> tuple:
    """Everything a read set holds, for an exact comparison."""
    return (mset.name, mset.synthetic, mset.description, mset.exponential_window_s,
            tuple(sorted((k, v[0], v[1]) for k, v in mset.nodes.items())),
            tuple((r.id, r.kind, r.part, r.response, r.reference, r.rpm, r.role,
                   r.x.tobytes(), np.asarray(r.data).tobytes(), r.file, r.index)
                  for r in mset.records))


def judge(folder: Path, case: Case, expected: tuple) -> tuple[str, str]:
    """(outcome, message) of ``python -m motorjax.io check folder`` (module docstring)."""
    from motorjax.cli import run
    from motorjax.io.__main__ import main
    from motorjax.io.manifest import read_set

    err = io.StringIO()
    try:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
            status = run(main, ["check", str(folder)])
    except Exception as exc:       # noqa: BLE001 - the point is to catch what escapes
        return "crash", f"{type(exc).__name__}: {exc}"
    message = err.getvalue().strip()
    if status == 0:
        same = fingerprint(read_set(folder)) == expected
        return ("same" if same else "changed"), message
    if status != 2 or "\n" in message or not message.startswith("error: "):
        return "vague", message
    named = case.file in message or "manifest.toml" in message
    return ("error" if named and LOCATION.search(message) else "vague"), message
