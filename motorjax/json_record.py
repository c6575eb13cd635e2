"""JSON for the result dataclasses written into fit.json, diagnosis.json and the jobs'
state files: a field's name is its JSON key, a tuple is written as a list and read
back as a tuple (by the field's type), and nothing is renamed on the way.

Example:
    >>> from dataclasses import dataclass
    >>> @dataclass(frozen=True)
    ... class Line(JSONRecord):
    ...     order: float
    ...     level_db: tuple
    >>> Line(6.0, (1.0, 2.0)).to_json()
    {'order': 6.0, 'level_db': [1.0, 2.0]}
    >>> Line.from_json({'order': 6.0, 'level_db': [1.0, 2.0]})
    Line(order=6.0, level_db=(1.0, 2.0))
"""

from __future__ import annotations

import dataclasses
from typing import get_origin, get_type_hints


def plain(x):
    """``x`` with every tuple a list, through dicts and lists: what ``json`` writes."""
    if isinstance(x, dict):
        return {k: plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [plain(v) for v in x]
    return x


class JSONRecord:
    """A dataclass mix-in: :meth:`to_json` and :meth:`from_json` by field name."""

    def to_json(self) -> dict:
        return plain(dataclasses.asdict(self))

    @classmethod
    def from_json(cls, d: dict):
        """The record of ``d`` (a :meth:`to_json`): every field's key must be there."""
        hints = get_type_hints(cls)
        return cls(**{f.name: tuple(d[f.name]) if get_origin(hints[f.name]) is tuple or
                      hints[f.name] is tuple else d[f.name] for f in dataclasses.fields(cls)})
