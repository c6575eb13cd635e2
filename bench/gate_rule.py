"""Two refit gates judged on saved benchmark cases, with no new refit.

Run:  python bench/gate_rule.py CASE,CASE,…      (their screened states in
      bench/out/diagnosis, from python bench/diagnosis.py [--validation])

The rule in force, R1 (:func:`motorjax.diagnose.job.evidence`): a candidate screened on
a chord for any field (the defect depth, the waviness amplitude, the misalignment
forces: ``Screen.chord``) passes the refit gate by its profile's decrease alone, not by
its score, which the chord overstates; the best screen's refit (p < SCREEN_LEVEL /
candidates) stays. The rule before it: every candidate by the larger of its score and
its profile's decrease (:func:`motorjax.diagnose.job.larger_estimate`). Each case's
diagnosis is rerun from a copy of its state, once under each rule: the base fit, the
screens, the profiles and the refits are in the state (a case run before R1 has every
refit R1 asks for, as R1 only lowers a chord-screened candidate's evidence, unless that
moves a fourth candidate into the top three), so nothing is refitted; a refit a rule
asked for that the state lacks would be run and is reported. Printed per case:
each rule's verdict, refits and their seconds (from the state).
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

IN_FORCE = job.evidence


def evidence_before_r1(screened: dict, profiles: dict | None) -> float:
    """The gate's evidence before R1: the larger of the score and the profile's decrease."""
    return job.larger_estimate(screened, profiles)[0]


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
        for name, rule in (("before R1", evidence_before_r1), ("R1, in force", IN_FORCE)):
            work = Path(tempfile.mkdtemp())      # the saved state stays as it is
            shutil.copyfile(saved, work / job.STATE)
            new = []
            job.evidence = rule
            try:
                d = job.diagnose(model, data, rule="top", steps=1, out_dir=work,
                                 resume=True, progress=lambda m: new.append(m)
                                 if m.startswith("refitting") else None)
            finally:
                job.evidence = IN_FORCE
            refitted = [r["effect"] for r in d["ranking"] if r["delta_qbic"] is not None]
            out[name] = {"verdict": d["verdict"], "refitted": refitted, "new_refits": new,
                         "refit_seconds": sum(d["seconds_by_step"][f"refit:{e}"]
                                              for e in refitted)}
        print(case_id, json.dumps(out), flush=True)


if __name__ == "__main__":
    main()
