"""Config schema machinery: field specs, validation, TOML reading. Imports nothing from
motorjax but the error base (:mod:`motorjax.errors`).

A config section is a frozen dataclass whose fields carry a :func:`spec` in their
metadata (admissible range or choices). :func:`build` turns a TOML table into such a
dataclass and rejects unknown keys, missing keys, wrong types and out-of-range values
with a :class:`ConfigError` that names the file, the dotted key and what was expected.
:func:`read_toml` reads a file and its ``base = "other.toml"`` chain.

Example:
    >>> from dataclasses import dataclass, field
    >>> @dataclass(frozen=True)
    ... class Ball:
    ...     radius_m: float = field(metadata=spec(0.0, None, lo_open=True))
    >>> build(Ball, {"radius_m": 3e-3}, "ball", "demo.toml")
    Ball(radius_m=0.003)
    >>> build(Ball, {"radius_m": -1.0}, "ball", "demo.toml")
    Traceback (most recent call last):
    ...
    motorjax.schema.ConfigError: demo.toml: key 'ball.radius_m': expected a value > 0.0, got -1.0
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import field
from pathlib import Path
from typing import Any, Callable, get_args, get_origin, get_type_hints

from motorjax.errors import InputError


class ConfigError(InputError):
    """A config file is malformed: the message names the file, key and expectation."""


def spec(lo=None, hi=None, *, lo_open=False, hi_open=False, choices=None, doc="") -> dict:
    """Field metadata: admissible range (closed unless ``*_open``) or choices."""
    return {"lo": lo, "hi": hi, "lo_open": lo_open, "hi_open": hi_open,
            "choices": choices, "doc": doc}


def positive(doc=""):
    """A dataclass field that must be > 0."""
    return field(metadata=spec(0.0, None, lo_open=True, doc=doc))


def check_value(value: Any, hint: Any, meta: dict, key: str, file: str) -> Any:
    """``value`` checked against its type hint and spec (ints stay ints, numbers → float)."""
    where = f"{file}: key '{key}'"
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where}: expected an integer, got {value!r}")
    elif hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where}: expected a number, got {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise ConfigError(f"{where}: expected a finite number, got {value!r}")
    elif hint is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where}: expected a string, got {value!r}")
    elif hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: expected true or false, got {value!r}")
    if meta.get("choices") is not None and value not in meta["choices"]:
        raise ConfigError(f"{where}: expected one of {list(meta['choices'])}, got {value!r}")
    lo, hi = meta.get("lo"), meta.get("hi")
    if lo is not None and (value < lo or (meta["lo_open"] and value == lo)):
        op = ">" if meta["lo_open"] else ">="
        raise ConfigError(f"{where}: expected a value {op} {lo}, got {value!r}")
    if hi is not None and (value > hi or (meta["hi_open"] and value == hi)):
        op = "<" if meta["hi_open"] else "<="
        raise ConfigError(f"{where}: expected a value {op} {hi}, got {value!r}")
    return value


def spec_fields(cls_or_obj) -> tuple[dataclasses.Field, ...]:
    """The dataclass fields that carry a :func:`spec` (the config keys)."""
    return tuple(f for f in dataclasses.fields(cls_or_obj) if "choices" in f.metadata)


def validate(obj: Any, prefix: str, file: str) -> None:
    """Check every spec'd field of a built dataclass (after ``dataclasses.replace``)."""
    hints = get_type_hints(type(obj))
    for f in spec_fields(obj):
        check_value(getattr(obj, f.name), hints[f.name], f.metadata, f"{prefix}.{f.name}", file)


Builder = Callable[[Any, str], Any]
"""A custom builder for one field: (TOML value, file) → field value."""


def build(cls: type, table: Any, prefix: str, file: str,
          builders: dict[str, Builder] | None = None) -> Any:
    """Dataclass ``cls`` from a TOML table (module docstring).

    Nested dataclass fields and tuples of dataclasses are built recursively; fields
    named in ``builders`` are built by that function instead; a field named
    ``source`` is not a key (it records the file).
    """
    builders = builders or {}
    if not isinstance(table, dict):
        raise ConfigError(f"{file}: key '{prefix}' must be a table")
    hints = get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls) if f.name != "source"}
    for key in table:
        if key not in names:
            raise ConfigError(
                f"{file}: unknown key '{prefix + '.' if prefix else ''}{key}'; "
                f"expected one of {sorted(names)}")
    kwargs = {}
    for f in dataclasses.fields(cls):
        if f.name == "source":
            continue
        key = f"{prefix}.{f.name}" if prefix else f.name
        hint = hints[f.name]
        if f.name not in table:
            if f.default is not dataclasses.MISSING:
                kwargs[f.name] = f.default
                continue
            if f.default_factory is not dataclasses.MISSING:
                kwargs[f.name] = f.default_factory()
                continue
            raise ConfigError(f"{file}: missing key '{key}'")
        value = table[f.name]
        if f.name in builders:
            kwargs[f.name] = builders[f.name](value, file)
        elif dataclasses.is_dataclass(hint):
            kwargs[f.name] = build(hint, value, key, file)
        elif get_origin(hint) is tuple:
            item_cls = get_args(hint)[0]
            if not isinstance(value, list):
                raise ConfigError(f"{file}: key '{key}' must be an array of tables")
            kwargs[f.name] = tuple(
                build(item_cls, v, f"{key}[{i}]", file) for i, v in enumerate(value))
        else:
            kwargs[f.name] = check_value(value, hint, f.metadata, key, file)
    return cls(**kwargs)


def _named(items) -> bool:
    return isinstance(items, list) and all(isinstance(t, dict) and "name" in t for t in items)


def _deep_merge(base: dict, over: dict) -> dict:
    """``over`` merged into ``base`` key by key: tables recursively; arrays of tables
    that all have a ``name`` item by item by name (an item of a new name is appended);
    any other value replaced."""
    out = dict(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _deep_merge(out[key], value)
        elif _named(value) and _named(out.get(key)) and out[key]:
            merged = {t["name"]: t for t in out[key]}
            for t in value:
                merged[t["name"]] = _deep_merge(merged.get(t["name"], {}), t)
            out[key] = list(merged.values())
        else:
            out[key] = value
    return out


def _resolve_paths(table: dict, folder: Path) -> None:
    """Keys ending in ``_dir`` or ``_file`` are paths relative to the file setting them
    (in tables and arrays of tables at any depth)."""
    for key, value in table.items():
        if isinstance(value, dict):
            _resolve_paths(value, folder)
        elif isinstance(value, list):
            for item in value:
                if isinstance(item, dict):
                    _resolve_paths(item, folder)
        elif isinstance(value, str) and key.endswith(("_dir", "_file")):
            table[key] = str((folder / value).resolve())


def read_toml(path: Path, seen: tuple[Path, ...] = ()) -> dict:
    """A config file's table with its ``base`` chain merged under it, key by key.

    ``base = "other.toml"`` (relative to the file) is read first and the file's tables
    are merged over it (:func:`_deep_merge`: a ``[[bearings]]`` table of the base's name
    changes that bearing's fields); ``*_dir`` and ``*_file`` values become absolute
    paths.
    """
    path = Path(path).resolve()
    if path in seen:
        raise ConfigError(f"{path}: 'base' chain loops back to this file")
    try:
        with open(path, "rb") as fh:
            table = tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"{path}: file not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML ({exc})") from None
    _resolve_paths(table, path.parent)
    base = table.pop("base", None)
    if base is None:
        return table
    if not isinstance(base, str):
        raise ConfigError(f"{path}: key 'base' must be a path string")
    if not (path.parent / base).is_file():
        raise ConfigError(f"{path}: key 'base' = {base!r}: {path.parent / base} does not exist")
    return _deep_merge(read_toml(path.parent / base, seen + (path,)), table)
