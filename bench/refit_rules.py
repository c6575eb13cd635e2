"""Refit rules replayed on finished benchmark cases: which candidates each rule would
refit, the verdict it would give, and what it would cost, with no new refit.

Run:  python bench/refit_rules.py DIR [DIR …]     (case files of bench/diagnosis.py)

The refit rule in force, R3 (``rule="top"`` of :mod:`motorjax.diagnose.job`), refits
the three best screens whatever their score. It costs 0.63–0.78 of the brute force
(bench/RESULTS.md), against a 1/3 target. The rule replayed against it orders the
candidates by the evidence the gate judges them by (:func:`motorjax.diagnose.job.evidence`:
the larger of the screen score and the profile's decrease, the profile's alone for a
chord-screened candidate). It refits the best of them, plus every other whose evidence
is at least ``ratio`` times the best's. Three bounds are replayed beside them: no refit
at all (the cost of the base point, screens and profiles alone), the best candidate
by evidence alone, and the oracle: the withheld effect alone, nothing in a null case.
The oracle is what a perfect screen would cost, the least any method that screens and
then refits the effect it names can cost.

One sequential rule is replayed too (``rule="sequential"`` of :mod:`motorjax.diagnose.job`,
its bound :func:`motorjax.diagnose.attribute.explains_heldout`; the replay stops, as not
replayable, at a candidate the run did not refit): refit the candidates one at a time in the order of
their evidence, and stop after the first refit that explains the held-out records as well
as the fit records, G_held-out ≤ ``c`` · G_fit after that refit (the gaps as ratios to the
noise level, :class:`motorjax.diagnose.attribute.Gap`), or after three refits (R3's
budget). An effect that is really there explains data the fit never saw about as well
as the data it was fitted on; a wrong one that soaks up part of the fit records' gap
leaves the held-out gap larger. ``c`` is the consistency bound (:data:`CONSISTENCY`).
The bound holds trivially where a refit leaves the fit records' gap large (a wrong
candidate in a case whose withheld effect is structural: G_held-out/G_fit 0.22 in
validation set 4's typical joint), so a variant goes past a refit only if the verdict
would name it and it fails the bound: the one way these sets show a screen misleading
the refits, a compensating effect that explains the fit records and not the held-out.

A rule's verdict is :func:`motorjax.diagnose.attribute.verdict` on the ranking rows
that rule would refit: the brute force's rows where the case has one (every candidate
refitted from the same starts), else the screened run's. It is replayable only where
those rows were refitted; elsewhere it is reported as not replayable. The stored ΔQBIC took
its overdispersion ĉ as the minimum over the base fit's and all the run's refits' gaps, and
fewer refits can only raise that minimum. So a replayed ΔQBIC is exact where the
chosen refits include the one that set ĉ, and otherwise lies at most that far from
zero.

Cost is :func:`diagnosis.method_cost`'s, the benchmark's own account, both ways it
reports: with the base fit and the base point that both methods start from (the whole
job), and the attribution alone, the base point counted to the screen (its stage
Jacobians serve the screen; the brute force needs the base gap alone, a few seconds).
A candidate not refitted in that run is costed at the mean of its refits, as in
bench/RESULTS.md; a run with no refit has no cost ratio. Until 2026-12-22 this replay
counted the base point to both methods and the base fit to neither, a mixture of the
two that put the sequential rule 0.01–0.02 lower than the attribution alone.

Printed per rule and directory: the withheld effect's presence in the chosen set, the
replayed top-1 over the withheld cases, null verdicts other than "none", the mean
number of refits, and the two cost ratios (median, largest, and summed: the screened
method's seconds over all cases over the brute force's).
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path

from diagnosis import method_cost, refitted

from motorjax.diagnose.attribute import EVIDENCE, Gap, explains_heldout, heldout_agrees, \
    verdict
from motorjax.diagnose.job import TOP, evidence

RATIOS = (0.1, 0.2, 0.3, 0.5)
CONSISTENCY = (1.1, 1.2, 1.4)     # c of the sequential rule (module docstring)


def candidate_evidence(run: dict) -> dict:
    """effect → the gate's evidence, rebuilt from a run's ranking rows (their screen
    score, chord fields and profile decrease)."""
    profiles = {r["effect"]: {"decrease": r["profile_decrease"]} for r in run["rows"]
                if r.get("profile_decrease") is not None}
    return {r["effect"]: evidence({**r, "step": r["screen_step"]}, profiles)
            for r in run["rows"]}


def chosen_by_ratio(run: dict, ratio: float) -> list[str]:
    """The best candidate by evidence and every other with at least ``ratio`` × its."""
    ev = candidate_evidence(run)
    best = max(ev.values())
    return sorted((e for e in ev if ev[e] >= ratio * best), key=lambda e: -ev[e])


def sequential(run: dict, c: float, named_only: bool = False) -> list[str]:
    """The sequential rule's refits (module docstring): by evidence, until one leaves
    G_held-out ≤ c · G_fit, at most TOP; ``named_only``: until one that the
    verdict would not name (ΔQBIC ≥ EVIDENCE, or held-out records that disagree), or one
    it would name that passes that bound. A candidate the run did not refit ends the
    sequence with it included, so that :func:`replay` reports the case as not
    replayable rather than guess its refit."""
    ev = candidate_evidence(run)
    rows = {r["effect"]: r for r in run["rows"]}
    chosen = []
    for effect in sorted(ev, key=lambda e: -ev[e])[:TOP]:
        chosen.append(effect)
        row = rows[effect]
        if row["delta_qbic"] is None or row["heldout_after"] is None or \
                explains_heldout(row["gap_after"], row["heldout_after"], c) or \
                named_only and not (row["delta_qbic"] < EVIDENCE and heldout_agrees(row)):
            break
    return chosen


def replay(run: dict, chosen: list[str]) -> str | None:
    """The verdict on ``chosen``'s rows alone; None if one of them was not refitted."""
    rows = [r for r in run["rows"] if r["effect"] in chosen]
    if any(r["delta_qbic"] is None for r in rows):
        return None
    return verdict(Gap.from_json(run["gap"]), sorted(rows, key=lambda r: r["delta_qbic"]))


def costs(run: dict, chosen: list[str], with_base_fit: bool) -> tuple[float, float] | None:
    """(seconds of the screened method with ``chosen`` refitted, of the brute force),
    by :func:`diagnosis.method_cost`'s account: with the base fit and base point both
    start from, or the attribution alone (the base point counted to the screen: its
    stage Jacobians serve the screen only). A candidate the run did not refit costs the
    mean of its refits; a run with no refit has no cost."""
    t = run["seconds_by_step"]
    refits = {k.split(":", 1)[1]: v for k, v in t.items() if k.startswith("refit:")}
    if not refits:
        return None
    mean = statistics.mean(refits.values())
    every = [r["effect"] for r in run["rows"]]
    priced = dict(run, seconds_by_step={**{f"refit:{e}": mean for e in every}, **t})
    return (method_cost(priced, True, with_base_fit, chosen),
            method_cost(priced, False, with_base_fit, every))


def oracle(record: dict) -> list[str]:
    """The withheld effect alone, none in a null case: a perfect screen's refit set."""
    return [record["effect"]] if record["effect"] else []


def summarise(records: list[dict], choose) -> dict:
    """A rule's counts over ``records`` (``choose``: case record → chosen candidates)."""
    withheld = [r for r in records if r["effect"]]
    nulls = [r for r in records if not r["effect"]]
    runs = {r["id"]: (r.get("brute_force", r["screened"]), choose(r))
            for r in records}
    verdicts = {i: replay(run, chosen) for i, (run, chosen) in runs.items()}
    cost = {}
    for key, with_base in (("cost_ratio", True), ("attribution_cost_ratio", False)):
        timed = [c for c in (costs(r["screened"], runs[r["id"]][1], with_base)
                             for r in records) if c]
        ratios = [a / b for a, b in timed]
        cost.update({
            f"{key}_median": statistics.median(ratios) if ratios else None,
            f"{key}_total": sum(a for a, _ in timed) / sum(b for _, b in timed)
            if timed else None,
            f"{key}_max": max(ratios) if ratios else None})
    return {
        "withheld_not_chosen": [r["id"] for r in withheld if r["effect"] not in runs[r["id"]][1]],
        "not_replayable": [i for i, v in verdicts.items() if v is None],
        "top1": sum(verdicts[r["id"]] == r["effect"] for r in withheld),
        "withheld": len(withheld),
        "nulls_named": [r["id"] for r in nulls if verdicts[r["id"]] not in ("none", None)],
        "nulls": len(nulls),
        "mean_refits": statistics.mean(len(c) for _, c in runs.values()),
        "mean_candidates": statistics.mean(len(run["rows"]) for run, _ in runs.values()),
        **cost}


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("dirs", nargs="+", type=Path)
    args = parser.parse_args()
    rules = [("as run", lambda rec: refitted(rec["screened"])),
             ("no refit (the cost floor)", lambda rec: []),
             ("the oracle (a perfect screen)", oracle),
             ("the best by evidence alone", lambda rec: chosen_by_ratio(rec["screened"], 1.0))
             ] + [(f"evidence >= {q} x best",
                   lambda rec, q=q: chosen_by_ratio(rec["screened"], q)) for q in RATIOS
             ] + [(f"sequential, c = {c}", lambda rec, c=c: sequential(rec["screened"], c))
                  for c in CONSISTENCY
             ] + [(f"sequential past named refits only, c = {c}",
                   lambda rec, c=c: sequential(rec["screened"], c, named_only=True))
                  for c in CONSISTENCY]
    for folder in args.dirs:
        paths = sorted(folder.glob("case_*.json"))
        if not paths:
            parser.error(f"{folder}: no case_*.json files (bench/diagnosis.py writes them)")
        records = [json.loads(p.read_text()) for p in paths]
        for name, choose in rules:
            print(f"{folder.name}, {name}: {json.dumps(summarise(records, choose))}")


if __name__ == "__main__":
    main()
