"""The diagnosis job's resumable state: typed while the job runs, JSON only in the
output folder's ``.diagnose_state.json`` (:func:`motorjax.cli.write_state`)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

from motorjax.cli import read_state, write_state

STATE = ".diagnose_state.json"
KIND, VERSION = "diagnosis", 1


@dataclass
class DiagnosisState:
    """What one step of the diagnosis (:mod:`motorjax.diagnose.job`) has finished, each
    part saved as it ends: the base fit (``FitResult.to_json()``), the running stage
    re-minimised at the base point (``attribute.rebased``'s record, None for a class
    without a running stage), and per candidate effect its screen
    (``Screen.to_json()``), profile (``Profile.to_json()``) and refit (its parameters,
    gap, values, start and the stages it kept, or its error); the seconds of each part."""

    base: dict | None = None
    rebased: dict | None = None
    screens: dict[str, dict] = field(default_factory=dict)
    profiles: dict[str, dict] = field(default_factory=dict)
    refits: dict[str, dict] = field(default_factory=dict)
    seconds: dict[str, float] = field(default_factory=dict)

    def write(self, folder: Path) -> None:
        write_state(Path(folder) / STATE, KIND, VERSION, dataclasses.asdict(self))

    @classmethod
    def read(cls, folder: Path) -> "DiagnosisState":
        return cls(**read_state(Path(folder) / STATE, KIND, VERSION))
