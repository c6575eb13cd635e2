"""Judge the benchmark's finished cases again under the current verdict rule.

Run:  python bench/rejudge.py DIR [DIR …]        (case files of bench/diagnosis.py)

The verdict (:func:`motorjax.diagnose.attribute.verdict`) is a function of the base
fit's gap and the ranking rows alone, and both are in every case file, so a change of
the verdict rule needs no refit: each method's verdict (``screened``, ``brute_force``)
is recomputed from them. A verdict that changes is rewritten, atomically, with the one
it had as run kept beside it (``verdict_as_run``, once: running this again keeps the
first) and the rule named (``verdict_rule``); the summary then reads the new one
(``python bench/diagnosis.py --summary-only``, with ``--validation N`` for a
validation set). Printed: every change, as CASE METHOD: AS-RUN -> NOW.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from motorjax.cli import atomic_write_bytes
from motorjax.diagnose.attribute import Gap, verdict

RULE = "R2 (motorjax.diagnose.attribute.heldout_agrees), re-judged from the case's rows"


def rejudge(record: dict) -> list[tuple[str, str, str]]:
    """(method, as run, now) for each method whose verdict the current rule changes;
    ``record`` is updated in place."""
    changes = []
    for method in ("screened", "brute_force"):
        run = record.get(method)
        if not run:
            continue
        now = verdict(Gap.from_json(run["gap"]), run["rows"])
        as_run = run.get("verdict_as_run", run["verdict"])
        if now != run["verdict"]:
            changes.append((method, run["verdict"], now))
            run.update(verdict=now, verdict_as_run=as_run, verdict_rule=RULE)
    return changes


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("dirs", nargs="+", type=Path)
    args = parser.parse_args()
    for folder in args.dirs:
        paths = sorted(folder.glob("case_*.json"))
        if not paths:
            parser.error(f"{folder}: no case_*.json files (bench/diagnosis.py writes them)")
        for path in paths:
            record = json.loads(path.read_text())
            changes = rejudge(record)
            for method, before, now in changes:
                print(f"{record['id']} {method}: {before} -> {now}")
            if changes:
                atomic_write_bytes(path, json.dumps(record, indent=1).encode())


if __name__ == "__main__":
    main()
