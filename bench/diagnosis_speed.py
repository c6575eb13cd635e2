"""How long does one diagnosis of the shipped data take, against an earlier version?

    python bench/diagnosis_speed.py --baseline COMMIT [--fit DIR] [--out DIR]

Runs ``python -m motorjax.diagnose configs/atlas_fit.toml --fit DIR`` on the shipped
measurement set twice, one after the other on this machine with nothing else running:
once in a git worktree of the ``--baseline`` commit (its motorjax) and once in the
working tree, both on the working tree's config and data. Both take the base
fit from ``--fit`` (the main job's output folder, ``python -m motorjax.fit
configs/atlas_fit.toml --out DIR``; made here first if absent), so that the time is the
diagnosis' own. Prints each run's ``seconds_by_step`` and wall time, the ratio, and
whether the two give the same verdict and ranking (effects, ΔQBIC to 0.01); writes
``OUT/diagnosis_speed.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONFIG = str(ROOT / "configs/atlas_fit.toml")   # both runs: the same config and data


def run_diagnosis(source: Path, fit_dir: Path, out: Path) -> dict:
    """(wall seconds, diagnosis.json) of the diagnosis with the motorjax in ``source``."""
    env = dict(os.environ, PYTHONPATH=str(source))
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "motorjax.diagnose", CONFIG, "--fit", str(fit_dir),
                    "--out", str(out)], cwd=source, env=env, check=True)   # -m: cwd first
    wall = time.perf_counter() - t0
    return {"wall_s": wall, "diagnosis": json.loads((out / "diagnosis.json").read_text())}


def ranking(d: dict) -> list:
    return [(r["effect"], None if r["delta_qbic"] is None else round(r["delta_qbic"], 2))
            for r in d["ranking"]]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--baseline", required=True, help="the earlier version's commit")
    parser.add_argument("--fit", default="bench/out/diagnosis_speed/fit",
                        help="the main job's output folder (made if absent)")
    parser.add_argument("--out", default="bench/out/diagnosis_speed")
    args = parser.parse_args()
    out = Path(args.out)
    fit_dir = Path(args.fit)
    if not (fit_dir / "fit.json").exists():
        subprocess.run([sys.executable, "-m", "motorjax.fit", CONFIG, "--out", str(fit_dir)],
                       cwd=ROOT, check=True)
    tree = out / "baseline_tree"
    if not tree.exists():
        subprocess.run(["git", "worktree", "add", "--detach", str(tree), args.baseline],
                       cwd=ROOT, check=True)
    commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=tree, capture_output=True,
                            text=True, check=True).stdout.strip()
    runs = {}
    for label, source in (("baseline", tree.resolve()), ("current", ROOT)):
        folder = out / label
        if folder.exists():
            subprocess.run(["rm", "-rf", str(folder)], check=True)
        runs[label] = run_diagnosis(source, fit_dir.resolve(), folder.resolve())
    old, new = (runs[k]["diagnosis"] for k in ("baseline", "current"))
    result = {"baseline_commit": commit, "cores": len(os.sched_getaffinity(0)),
              "wall_s": {k: r["wall_s"] for k, r in runs.items()},
              "ratio": runs["baseline"]["wall_s"] / runs["current"]["wall_s"],
              "seconds_by_step": {k: r["diagnosis"]["seconds_by_step"] for k, r in runs.items()},
              "verdicts": [old["verdict"], new["verdict"]],
              "same_ranking": ranking(old) == ranking(new),
              "rankings": [ranking(old), ranking(new)]}
    (out / "diagnosis_speed.json").write_text(json.dumps(result, indent=1))
    for label in runs:
        print(f"{label}: {result['wall_s'][label]:.0f} s wall")
        for step, s in result["seconds_by_step"][label].items():
            print(f"  {step}: {s:.0f} s")
    print(f"ratio {result['ratio']:.2f}; verdicts {result['verdicts']}; same ranking "
          f"{result['same_ranking']}")
    return 0 if result["verdicts"][0] == result["verdicts"][1] else 1


if __name__ == "__main__":
    sys.exit(main())
