"""Refit one candidate of a diagnosis-benchmark case from given start values.

Run:  python bench/refit_from.py CASE EFFECT '{"field": value, ...}' [--iterations N]
      (the case's rig data and screened state in bench/out/diagnosis, from
      python bench/diagnosis.py --only CASE)

What it tells: whether a miss of bench/diagnosis.py is the refit's start or the fit
records' preference. The refit is the diagnosis' own (:func:`motorjax.diagnose.attribute.refit`)
from the case's base fit, the effect's fields started at the values given [SI] (the
withheld ones, say) instead of the screen's step, a running one from both of its starts
(the base fit's class values and the updating job's, the lower cost kept); printed:
the start kept, the fitted fields, the stage costs before and after, the held-out gap
before and after and its shrink.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import motorjax as mj
from motorjax.diagnose.attribute import gap_of, heldout_shrink, refit
from motorjax.diagnose.job import REFIT_ITERATIONS, STATE, base_point
from motorjax.diagnose.screen import Screen, base_stages, effect_stages, screened_names
from motorjax.io import read_set

from diagnosis import case_by_id, case_configs


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("case", help="a case id of bench/diagnosis.py")
    parser.add_argument("effect", help="the candidate to refit")
    parser.add_argument("start", help="JSON {field: value [SI]} of the effect's start")
    parser.add_argument("--iterations", type=int, default=REFIT_ITERATIONS)
    parser.add_argument("--scratch", default="bench/out/diagnosis")
    args = parser.parse_args()
    by_id = case_by_id()
    if args.case not in by_id:
        parser.error(f"unknown case {args.case!r}; expected one of {list(by_id)}")
    scratch = Path(args.scratch)
    state_path = scratch / f"state_{args.case}_screened" / STATE
    if not state_path.exists():
        parser.error(f"{state_path}: no screened state; run python bench/diagnosis.py "
                     f"--only {args.case} first (with --validation for a validation case)")
    _, cfg = case_configs(by_id[args.case], mj.load_config("configs/atlas_truth.toml"),
                          mj.load_config("configs/atlas_fit.toml"))
    data = read_set(scratch / f"rig_{args.case}")
    state = json.loads(state_path.read_text())
    fm, values = base_point(cfg, state["base"])
    averages = cfg.fit.frf_averages
    base = base_stages(fm, data, values, state["base"]["stages"], averages)
    before = gap_of(fm, data, values, base, averages)
    names = screened_names(args.effect)
    start = {f"{args.effect}.{k}": float(v) for k, v in json.loads(args.start).items()}
    missing = [n for n in names if n not in start]
    if missing:
        parser.error(f"start: no value for {missing}")
    # the refit reads the effect, its fields and stages from the screen, not its statistic
    screened = Screen(args.effect, names, float("nan"), float("nan"), start, (),
                      effect_stages(args.effect))
    vals, fm_c, kept = refit(cfg, data, values, base, screened, averages, args.iterations,
                       progress=print, start=start)
    after = gap_of(fm_c, data, vals, base, averages)
    print(json.dumps({"case": args.case, "effect": args.effect, "start": start,
                      "kept_start": kept, "fitted": {n: vals[n] for n in names},
                      "stage_costs_before": before.stage_costs,
                      "stage_costs_after": after.stage_costs,
                      "heldout_before": before.heldout_ratio,
                      "heldout_after": after.heldout_ratio,
                      "heldout_shrink": heldout_shrink(before, after)}, indent=1))


if __name__ == "__main__":
    main()
