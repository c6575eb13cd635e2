"""The screened diagnosis against the brute force, each timed in a fresh process.

`bench/diagnosis.py` times both methods where they happen to run: the screened one in
the benchmark's long process, whose compiled residuals are shared by every case since
the first, the brute force in a short one whose first refits compile theirs. Compile
time is a large part of either (a running candidate's residual and Jacobian take about
30 s to compile, against 1–3 s per evaluation), so those ratios compare unlike things.
Here each method runs alone in a new Python process from the same base fit, the one a
user's `python -m motorjax.diagnose` would have:

- **screened**: the base point, the screens, the profiles and the chosen refits
  (``rule="top"``, R3);
- **brute force**: the base point and every candidate's refit (``rule="every"``; it also
  screens, to rank the unrefitted, but its cost counts its refits only,
  :func:`diagnosis.method_cost`).

The base fit is the case's from `bench/diagnosis.py`'s scratch (its state's ``base``,
which the two methods share; neither refits it). One result file per case,
``bench/results/diagnosis_cost/cost_CASE.json``, written after each method: a run
resumes where it stopped.

    python bench/diagnosis_cost.py --only contact_angle-large-1,null-105
    python bench/diagnosis_cost.py --summary-only
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

from diagnosis import case_configs, cases, method_cost

import motorjax as mj
from motorjax.cli import atomic_write_bytes
from motorjax.diagnose import diagnose
from motorjax.diagnose.job import STATE
from motorjax.io import read_set

METHODS = {"screened": "top", "brute_force": "every"}      # label: diagnose's ``rule``


def base_fit_state(scratch: Path, case_id: str) -> dict:
    """The state of a finished base fit of the case in ``scratch`` (its ``base`` and the
    seconds it took), from either of bench/diagnosis.py's state directories."""
    for label in ("screened", "brute_force"):
        path = scratch / f"state_{case_id}_{label}" / STATE
        if path.exists():
            state = json.loads(path.read_text())
            if state.get("base") is not None:
                return {"base": state["base"], "screens": {}, "refits": {}, "profiles": {},
                        "seconds": {"base": state["seconds"]["base"]}}
    raise SystemExit(f"{scratch}: no finished base fit of case {case_id} in "
                     f"state_{case_id}_screened/{STATE} or state_{case_id}_brute_force/"
                     f"{STATE}; run bench/diagnosis.py --only {case_id} first")


def run_method(case_id: str, label: str, out: Path, scratch: Path):
    """One method on one case in this process, from the case's base fit; its record is
    added to ``out/cost_CASE.json``."""
    case = next(c for c in cases(quick=False) if c["id"] == case_id)
    _, model = case_configs(case, mj.load_config("configs/atlas_truth.toml"),
                            mj.load_config("configs/atlas_fit.toml"))
    data = read_set(scratch / f"rig_{case_id}")
    state_dir = scratch / f"cost_{case_id}_{label}"
    state_dir.mkdir(parents=True, exist_ok=True)
    if not (state_dir / STATE).exists():
        atomic_write_bytes(state_dir / STATE,
                           json.dumps(base_fit_state(scratch, case_id)).encode())
    t0 = time.perf_counter()
    d = diagnose(model, data, rule=METHODS[label], steps=1, out_dir=state_dir, resume=True,
                 progress=lambda m: print(f"[{time.perf_counter() - t0:7.1f} s] "
                                          f"{case_id} {label}: {m}", flush=True))
    path = out / f"cost_{case_id}.json"
    record = json.loads(path.read_text()) if path.exists() else {"id": case_id}
    record[label] = {"verdict": d["verdict"], "ranking": [r["effect"] for r in d["ranking"]],
                     "rows": d["ranking"], "seconds_by_step": d["seconds_by_step"]}
    atomic_write_bytes(path, json.dumps(record, indent=1).encode())


def summary(out: Path) -> str:
    """A markdown table of every case timed: each method's cost, attribution alone
    (with the base fit), the ratio, and the verdicts; the totals' ratio last."""
    lines = ["| case | verdicts (screened, brute force) | screened s | brute force s | ratio |",
             "|---|---|---|---|---|"]
    sums = [0.0, 0.0, 0.0, 0.0]
    for path in sorted(out.glob("cost_*.json")):
        r = json.loads(path.read_text())
        if not all(m in r for m in METHODS):
            continue
        s, b = r["screened"], r["brute_force"]
        costs = [method_cost(s, True, False), method_cost(b, False, False),
                 method_cost(s, True, True), method_cost(b, False, True)]
        sums = [a + c for a, c in zip(sums, costs)]
        lines.append(f"| {r['id']} | {s['verdict']}, {b['verdict']} | {costs[0]:.0f} "
                     f"({costs[2]:.0f}) | {costs[1]:.0f} ({costs[3]:.0f}) | "
                     f"{costs[0] / costs[1]:.2f} ({costs[2] / costs[3]:.2f}) |")
    if sums[1]:
        lines.append(f"| all | | {sums[0]:.0f} ({sums[2]:.0f}) | {sums[1]:.0f} "
                     f"({sums[3]:.0f}) | **{sums[0] / sums[1]:.2f}** "
                     f"({sums[2] / sums[3]:.2f}) |")
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--only", help="comma-separated case ids, in this order")
    parser.add_argument("--out", default="bench/results/diagnosis_cost")
    parser.add_argument("--scratch", default="bench/out/diagnosis",
                        help="bench/diagnosis.py's scratch (rig data, base fits)")
    parser.add_argument("--method", choices=sorted(METHODS),
                        help="(internal) run this method of the one --only case here")
    parser.add_argument("--summary-only", action="store_true")
    args = parser.parse_args()
    out, scratch = Path(args.out), Path(args.scratch)
    out.mkdir(parents=True, exist_ok=True)
    if args.method:
        run_method(args.only, args.method, out, scratch)
        return
    for case_id in (args.only.split(",") if args.only and not args.summary_only else []):
        path = out / f"cost_{case_id}.json"
        for label in METHODS:
            if path.exists() and label in json.loads(path.read_text()):
                continue
            base_fit_state(scratch, case_id)             # fails early, before the process
            subprocess.run([sys.executable, __file__, "--only", case_id, "--method", label,
                            "--out", str(out), "--scratch", str(scratch)], check=True)
    print(summary(out))


if __name__ == "__main__":
    main()
