"""Interrupted jobs: SIGKILL at seeded moments, resume, compare with an unbroken run.

    python bench/kill_resume.py [fit|diagnose|both] [--kills 5] [--seed 0] [--cpu N]

Each job runs once unbroken, then ``--kills`` times killed with SIGKILL after a time
drawn uniformly (seeded) over the unbroken run's wall time and resumed with
``--resume``. After each kill the output folder must not look finished (its last
output absent, or every output present; a kill after the last write, while the process
only exits, is recorded as finished before it); each resumed result must equal the unbroken
one to 1e-10 relative (motorjax.faults.interrupt.differences). The jobs are small
(motorjax.faults.interrupt.example_jobs: a fit of about 30 s, a diagnosis of about
2 minutes on one core). Writes ``bench/results/kill_resume.json``.
"""

from __future__ import annotations

import argparse
import json
import random
import sys
import tempfile
from pathlib import Path

from motorjax.cli import atomic_write_bytes
from motorjax.faults.interrupt import Job, differences, example_jobs, kill_and_resume, run

ROOT = Path(__file__).resolve().parents[1]
RTOL = 1e-10


def trial(name: str, job: Job, work: Path, kills: int, seed: int, log=print) -> dict:
    """One unbroken run and ``kills`` killed-and-resumed ones of ``job``."""
    log(f"{name}: unbroken run")
    whole = run(job, work / f"{name}_unbroken", log=log)
    reference = json.loads((work / f"{name}_unbroken" / job.last).read_text())
    rng = random.Random(seed)
    rows = []
    for k in range(kills):
        after = rng.uniform(0.02, 0.98) * whole
        got = kill_and_resume(job, work / f"{name}_killed_{k}", after, log=log)
        diff = differences(reference, got.pop("result"), RTOL)
        rows.append({**got, "differences": diff})
        log(f"  kill {k}: {'same result' if not diff else f'{len(diff)} differences: {diff[:3]}'}")
    return {"unbroken_s": whole, "kills": rows}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("which", nargs="?", default="both", choices=("fit", "diagnose", "both"))
    p.add_argument("--kills", type=int, default=5)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--cpu", type=int, default=None, help="pin the jobs to this core")
    p.add_argument("--out", default=str(ROOT / "bench" / "results" / "kill_resume.json"))
    args = p.parse_args(argv)
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for name, job in example_jobs(work, ROOT / "data" / "atlas_rig",
                                      ROOT / "configs" / "atlas.toml", args.cpu).items():
            if args.which in (name, "both"):
                results[name] = trial(name, job, work, args.kills, args.seed)
    atomic_write_bytes(Path(args.out), json.dumps(
        {"command": "python bench/kill_resume.py " + " ".join(argv or sys.argv[1:]),
         "rtol": RTOL, "jobs": results}, indent=1).encode())
    wrong = [(n, k) for n, r in results.items() for k, row in enumerate(r["kills"])
             if row["differences"]]
    print(f"{sum(len(r['kills']) for r in results.values())} kills, {len(wrong)} resumed to "
          f"another result")
    return 1 if wrong else 0


if __name__ == "__main__":
    sys.exit(main())
