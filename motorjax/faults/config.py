"""Seeded damage to a config chain, and the judgement of how the loader took it.

A case copies a config and its ``base`` chain into a folder and changes one key of
one file (:data:`MUTATIONS`): a misspelt key, a value of the wrong type, a value
outside the key's declared range (its :func:`motorjax.schema.spec`), or a ``base``
that points nowhere, is not a path, or loops. The one right outcome is a
:class:`~motorjax.schema.ConfigError` with a one-line message that names the key
(``"accepted"``: the damage went through; ``"vague"``: the message does not name the
key; ``"crash"``: any other exception).
"""

from __future__ import annotations

import dataclasses
import random
import re
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import get_type_hints

LINE = re.compile(r"^(?P<key>[A-Za-z_][\w]*) = (?P<value>(\"[^\"]*\"|\[[^\]]*\]|[^#\s]+))"
                  r"(?P<rest>\s*(#.*)?)$")
SECTION = re.compile(r"^\[(\[)?(?P<name>[\w.]+)\]")
MUTATIONS = ("unknown_key", "wrong_type", "out_of_range", "base_missing", "base_not_a_path",
             "base_loop")


@dataclass(frozen=True)
class Case:
    seed: int
    mutation: str
    file: str
    key: str            # the dotted key the error must name ("base" for the chain)
    detail: str


def chain(path: Path) -> list[Path]:
    """The config file and the files of its ``base`` chain, the file first."""
    out = [Path(path).resolve()]
    while m := re.search(r'^base = "([^"]*)"', out[-1].read_text(), re.M):
        out.append((out[-1].parent / m.group(1)).resolve())
    return out


def key_lines(text: str) -> list[tuple[int, str, str]]:
    """(line index, dotted key, value text) of every one-line ``key = value``, outside
    multi-line arrays; keys of ``[[array]]`` tables as ``array[i].key``."""
    out, section, depth, arrays = [], "", 0, {}
    for i, line in enumerate(text.split("\n")):
        if depth:
            depth += line.count("[") - line.count("]")
            continue
        m = SECTION.match(line)
        if m:
            section = m.group("name")
            if m.group(1):
                arrays[section] = arrays.get(section, -1) + 1
                section = f"{section}[{arrays[section]}]"
            continue
        m = LINE.match(line)
        if m:
            out.append((i, f"{section}.{m.group('key')}" if section else m.group("key"),
                        m.group("value")))
        elif re.match(r"^\w+ = \[", line):
            depth = line.count("[") - line.count("]")
    return out


def specs(cfg) -> dict[str, tuple[type, dict]]:
    """Dotted key → (type hint, spec) of every spec'd field of a built config."""
    from motorjax.schema import spec_fields

    out = {}

    def walk(obj, prefix):
        hints = get_type_hints(type(obj))
        for f in dataclasses.fields(obj):
            value = getattr(obj, f.name)
            key = f"{prefix}.{f.name}" if prefix else f.name
            if dataclasses.is_dataclass(value):
                walk(value, key)
            elif isinstance(value, tuple) and value and dataclasses.is_dataclass(value[0]):
                for k, item in enumerate(value):
                    walk(item, f"{key}[{k}]")
            elif f in spec_fields(obj):
                out[key] = (hints[f.name], f.metadata)
    walk(cfg, "")
    for name, effect in cfg.effects.items():
        walk(effect, f"effects.{name}")
    return out


def _wrong_type(value: str, rng: random.Random) -> str:
    if value.startswith('"'):
        return rng.choice(["1.5", "true", "[1.0, 2.0]"])
    if value in ("true", "false"):
        return rng.choice(['"yes"', "1", "0.5"])
    if value.startswith("["):
        return rng.choice(["3.0", '"a, b"', "true"])
    if re.fullmatch(r"[-+]?\d+", value):
        return rng.choice(['"8"', "8.5", "true", "[8]"])
    return rng.choice([f'"{value}"', "true", f"[{value}]"])


def _out_of_range(hint, meta: dict, rng: random.Random) -> str | None:
    if meta.get("choices") is not None:
        return '"no_such_choice"'
    lo, hi = meta.get("lo"), meta.get("hi")
    draws = []
    if lo is not None:
        draws.append(lo if meta["lo_open"] else lo - 1.0 - abs(lo))
    if hi is not None:
        draws.append(hi if meta["hi_open"] else hi + 1.0 + abs(hi))
    if hint is float:
        draws += ["nan", "inf"]
    if not draws:
        return None
    v = rng.choice(draws)
    return str(int(v)) if hint is int and not isinstance(v, str) else repr(v) \
        if not isinstance(v, str) else v


def make_case(source: Path, folder: Path, seed: int, cfg) -> Case:
    """Draw case ``seed`` over the chain of config ``source`` (``cfg``: it, loaded)."""
    rng = random.Random(seed)
    files = chain(source)
    folder.mkdir(parents=True, exist_ok=True)
    for f in files:
        shutil.copyfile(f, folder / f.name)
    for name in ("data", "configs"):          # relative *_dir / *_file paths stay valid
        target = source.resolve().parent.parent / name
        if target.exists() and not (folder.parent / name).exists():
            (folder.parent / name).symlink_to(target)
    known = specs(cfg)
    while True:
        mutation = rng.choice(MUTATIONS)
        path = folder / rng.choice(files).name
        text = path.read_text()
        lines = text.split("\n")
        if mutation.startswith("base"):
            value = {"base_missing": '"nowhere.toml"', "base_not_a_path": "3",
                     "base_loop": f'"{folder / files[0].name}"'}[mutation]
            if mutation == "base_loop":
                path = folder / files[-1].name
                lines = path.read_text().split("\n")
            lines = [ln for ln in lines if not ln.startswith("base = ")]
            lines.insert(0, f"base = {value}")
            path.write_text("\n".join(lines))
            return Case(seed, mutation, path.name, "base", f"base = {value}")
        candidates = key_lines(text)
        if mutation == "out_of_range":
            candidates = [c for c in candidates if c[1] in known]
        if not candidates:
            continue
        i, key, value = rng.choice(candidates)
        m = LINE.match(lines[i])
        if mutation == "unknown_key":
            new_key = m.group("key") + rng.choice(["_typo", "s", "_m_m"])
            lines[i] = f"{new_key} = {value}{m.group('rest')}"
            key = key.rsplit(".", 1)[0] + "." + new_key if "." in key else new_key
        else:
            new = _wrong_type(value, rng) if mutation == "wrong_type" else \
                _out_of_range(*known[key], rng)
            if new is None:
                continue
            lines[i] = f"{m.group('key')} = {new}{m.group('rest')}"
        path.write_text("\n".join(lines))
        return Case(seed, mutation, path.name, key, f"line {i + 1}: {lines[i].split('#')[0]}")


def judge(folder: Path, entry: str, case: Case) -> tuple[str, str]:
    """(outcome, message) of loading ``folder/entry`` (module docstring)."""
    from motorjax.load import load_config
    from motorjax.schema import ConfigError

    try:
        load_config(folder / entry)
    except ConfigError as exc:
        message = str(exc)
        leaf = re.sub(r"\[\d+\]", "", case.key.rsplit(".", 1)[-1])
        named = leaf in message and "\n" not in message
        return ("error" if named else "vague"), message
    except Exception as exc:       # noqa: BLE001 - the point is to catch what escapes
        return "crash", f"{type(exc).__name__}: {exc}"
    return "accepted", ""
