"""Where the screened diagnosis' fixed seconds go: the base point, the screen's secants
and a profile, each timed cold (the first call in a fresh process: tracing and
compilation included) and warm (called again), on a case of bench/diagnosis.py whose
state holds its base fit, screens and profiles.

Run:  taskset -c 1 python bench/diagnosis_parts.py CASE_ID [--validation N]
      (the case's rig data and state in bench/out/diagnosis, as bench/diagnosis.py
      leaves them)

The cost target of the diagnosis (1/3 of the brute force's) is missed by the fixed
parts, not by the refit rule (bench/RESULTS.md, "Corrected 2026-12-22"): the base
point, screens and profiles, 0.15 of the brute force's refits on the attribution
account. Printed per part, in seconds: each stage's Jacobian at the base fit
(:func:`motorjax.diagnose.screen.base_stages`), one residual of the running stage in
the model with every candidate, the secant residuals of the screen (one per field of
the running stage, :func:`motorjax.diagnose.screen.effect_columns`), each profile
(:func:`motorjax.diagnose.profile.profile`), and how far the candidate model's
residual at the null lies from the base fit's (the profile evaluates it again).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import jax.numpy as jnp
import numpy as np
from diagnosis import case_configs, cases

import motorjax as mj
from motorjax.diagnose.job import STATE, base_point
from motorjax.diagnose.profile import profile
from motorjax.diagnose.screen import SECANT_STEP, Screen, base_stages, candidate_residuals
from motorjax.fit.settings import FitSettings
from motorjax.io import read_set


def timed(f):
    """(f(), seconds)."""
    t0 = time.perf_counter()
    out = f()
    return out, time.perf_counter() - t0


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("case")
    parser.add_argument("--validation", type=int, default=4)
    parser.add_argument("--scratch", default="bench/out/diagnosis")
    args = parser.parse_args()
    by_id = {c["id"]: c for c in cases(False, args.validation)}
    if args.case not in by_id:
        parser.error(f"{args.case}: not a case of validation set {args.validation}")
    scratch = Path(args.scratch)
    state_path = scratch / f"state_{args.case}_screened" / STATE
    if not state_path.exists():
        parser.error(f"{state_path}: no state (run bench/diagnosis.py on the case first)")
    state = json.loads(state_path.read_text())
    _, model = case_configs(by_id[args.case], mj.load_config("configs/atlas_truth.toml"),
                            mj.load_config("configs/atlas_fit.toml"))
    data = read_set(scratch / f"rig_{args.case}")
    averages = (model.fit or FitSettings()).frf_averages
    fm, values = base_point(model, state["base"])
    for when in ("cold", "warm"):
        for st in state["base"]["stages"]:
            _, s = timed(lambda st=st: base_stages(fm, data, values, [st], averages))
            print(f"base point, {st['stage']} Jacobian ({len(st['free'])} parameters), "
                  f"{when}: {s:.1f} s", flush=True)
    base = base_stages(fm, data, values, state["base"]["stages"], averages)
    names, specs, theta0, acting = candidate_residuals(model, data, values, base,
                                                       list(state["screens"]), averages)
    for b, r_of, cols in acting:
        if b.name != "running":
            continue
        for when in ("cold", "warm"):
            r, s = timed(lambda: np.asarray(r_of(jnp.asarray(theta0))))
            print(f"running residual, all candidates at their null, {when}: {s:.1f} s; "
                  f"max |r - r_base| = {np.max(np.abs(r - b.r)):.1e}", flush=True)
        steps = [theta0.copy() for _ in cols]
        for step, i in zip(steps, cols):
            step[i] += SECANT_STEP * specs[i].hi
        _, s = timed(lambda: [np.asarray(r_of(jnp.asarray(x))) for x in steps])
        print(f"screen secants of the running stage: {len(cols)} fields, {s:.1f} s", flush=True)
    for effect in state["profiles"]:
        for when in ("cold", "warm"):
            p, s = timed(lambda effect=effect: profile(
                model, data, values, base, Screen.from_json(state["screens"][effect]),
                averages))
            print(f"profile {effect}, {when}: {s:.1f} s, {len(p.scales)} scales + the null",
                  flush=True)


if __name__ == "__main__":
    main()
