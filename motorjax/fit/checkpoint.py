"""The updating job's resumable state: typed while the job runs, JSON only in the
output folder's ``.checkpoint.json`` (:func:`motorjax.cli.write_state`)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

from motorjax.cli import read_state, write_state
from motorjax.least_squares import LMState

CHECKPOINT = ".checkpoint.json"
KIND, VERSION = "fit", 1


@dataclass
class FitCheckpoint:
    """Where an updating job stands: the plan's stage it fits (``stage``, an index), the
    start of that stage it is at (``start``), the local fit in progress (``lm``, None
    between starts) and the stage's finished starts (``finals``); the values reached so
    far, the finished stages' fit.json records and the measured modes' damping."""

    values: dict                       # parameter name → value, SI
    damping: dict                      # structure → ModeDamping.to_json()
    stage: int = 0
    start: int = 0
    lm: LMState | None = None
    finals: list[LMState] = field(default_factory=list)
    stages: list[dict] = field(default_factory=list)

    def next_start(self) -> None:
        """The running start finished (its state appended to ``finals``)."""
        self.start, self.lm = self.start + 1, None

    def next_stage(self, finished: int, record: dict, values: dict) -> None:
        """The plan's stage ``finished`` ended with its fit.json ``record`` and new
        ``values``; the job goes on with the plan's next stage."""
        self.stages.append(record)
        self.values.update(values)
        self.stage, self.start, self.lm, self.finals = finished + 1, 0, None, []

    def to_json(self) -> dict:
        return {"values": self.values, "damping": self.damping, "stage": self.stage,
                "start": self.start, "lm": None if self.lm is None else self.lm.to_json(),
                "finals": [f.to_json() for f in self.finals], "stages": self.stages}

    @classmethod
    def from_json(cls, d: dict) -> "FitCheckpoint":
        return cls(d["values"], d["damping"], d["stage"], d["start"],
                   None if d["lm"] is None else LMState.from_json(d["lm"]),
                   [LMState.from_json(f) for f in d["finals"]], d["stages"])

    def write(self, folder: Path, **replace) -> None:
        """Save to ``folder``/.checkpoint.json, atomically; ``replace``: fields saved with
        other values than this state's (the LM iteration in progress)."""
        write_state(Path(folder) / CHECKPOINT, KIND, VERSION,
                    dataclasses.replace(self, **replace).to_json())

    @classmethod
    def read(cls, folder: Path) -> "FitCheckpoint":
        return cls.from_json(read_state(Path(folder) / CHECKPOINT, KIND, VERSION))
