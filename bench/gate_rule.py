"""A candidate refit gate judged on saved benchmark cases, with no new refit.

Run:  python bench/gate_rule.py CASE,CASE,…      (their screened states in
      bench/out/diagnosis, from python bench/diagnosis.py [--validation])

The rule judged, R1: a candidate screened on a chord for any field (the defect depth,
the waviness amplitude, the misalignment forces: ``Screen.chord``) passes the refit
gate by its profile's decrease alone, not by its score, which the chord overstates;
the best screen's refit (p < SCREEN_LEVEL / candidates) stays
(:func:`motorjax.diagnose.job.worth_refitting` is the rule in force). Each case's
diagnosis is rerun from a copy of its state, once under each rule: the base fit, the
screens, the profiles and every refit the rule in force chose are in the state, and R1
only drops refits, so nothing is refitted; a refit R1 asked for that the state lacks
would be run and is reported. Printed per case: each rule's verdict, refits and their
seconds (from the state).
"""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
from pathlib import Path

import motorjax as mj
import motorjax.diagnose.job as job
from motorjax.io import read_set

from diagnosis import case_by_id, case_configs

IN_FORCE = job.worth_refitting


def worth_refitting_r1(screens: list, n: int, profiles: dict | None = None) -> list:
    """:func:`motorjax.diagnose.job.worth_refitting` with R1 (module docstring)."""
    best = [s for s in screens[:1] if s["p_value"] < job.SCREEN_LEVEL / len(screens)]

    def evidence(s):
        if s.get("chord"):
            found = (profiles or {}).get(s["effect"])
            return found["decrease"] if found else 0.0
        return job.evidence(s, profiles)
    ranked = sorted(screens, key=lambda s: -evidence(s))
    gated = [s for s in ranked if evidence(s) >= job.needed_decrease(len(s["parameters"]), n)]
    return best + [s for s in gated if s not in best]


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("cases", help="comma-separated case ids of bench/diagnosis.py")
    parser.add_argument("--scratch", default="bench/out/diagnosis")
    args = parser.parse_args()
    by_id = case_by_id()
    truth_cfg = mj.load_config("configs/atlas_truth.toml")
    fit_cfg = mj.load_config("configs/atlas_fit.toml")
    for case_id in args.cases.split(","):
        if case_id not in by_id:
            parser.error(f"unknown case {case_id!r}; expected some of {list(by_id)}")
        _, model = case_configs(by_id[case_id], truth_cfg, fit_cfg)
        data = read_set(Path(args.scratch) / f"rig_{case_id}")
        saved = Path(args.scratch) / f"state_{case_id}_screened" / job.STATE
        out = {}
        for name, rule in (("in force", IN_FORCE), ("R1", worth_refitting_r1)):
            work = Path(tempfile.mkdtemp())      # the saved state stays as it is
            shutil.copyfile(saved, work / job.STATE)
            new = []
            job.worth_refitting = rule
            try:
                d = job.diagnose(model, data, top=job.TOP, steps=1, out_dir=work,
                                 resume=True, progress=lambda m: new.append(m)
                                 if m.startswith("refitting") else None)
            finally:
                job.worth_refitting = IN_FORCE
            refitted = [r["effect"] for r in d["ranking"] if r["delta_qbic"] is not None]
            out[name] = {"verdict": d["verdict"], "refitted": refitted, "new_refits": new,
                         "refit_seconds": sum(d["seconds_by_step"][f"refit:{e}"]
                                              for e in refitted)}
        print(case_id, json.dumps(out), flush=True)


if __name__ == "__main__":
    main()
