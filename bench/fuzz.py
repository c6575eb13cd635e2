"""Fuzzing the two readers of user input: measurement sets and config files.

    python bench/fuzz.py reader [--cases 1000] [--first-seed 0] [--set data/atlas_rig]
    python bench/fuzz.py config [--cases 1000] [--first-seed 0] [--config configs/atlas_fit.toml]

``reader``: each case damages one file of the set (or its manifest) in one of the ways
of ``motorjax.faults.measurement_set.MUTATIONS`` and runs ``python -m motorjax.io
check`` on it. Right: the set reads exactly as before, or exit 2 with a one-line error
naming file, record or line, and field.

``config``: each case damages one key of the config chain
(``motorjax.faults.config.MUTATIONS``) and loads it. Right: a one-line ``ConfigError``
naming the key.

Prints the counts per mutation and every wrong case, writes
``bench/results/fuzz_{reader,config}.json``; exit status 1 if any case is wrong.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

from motorjax.cli import atomic_write_bytes

ROOT = Path(__file__).resolve().parents[1]
OUTCOMES = {"reader": ("same", "error", "vague", "changed", "crash"),
            "config": ("error", "vague", "accepted", "crash")}


def fuzz_reader(source: Path, seeds, log=print) -> list[dict]:
    """The reader cases ``seeds`` over the set ``source``; one dict per case."""
    from motorjax.faults.measurement_set import RIGHT, base_case, data_files, fingerprint, \
        judge, make_case
    from motorjax.io.manifest import read_set

    results = []
    with tempfile.TemporaryDirectory() as tmp:
        expected = {}
        for file in data_files(source):
            base = Path(tmp) / f"base-{file}"
            base_case(source, base, file)
            expected[file] = fingerprint(read_set(base))
        for seed in seeds:
            folder = Path(tmp) / f"case-{seed}"
            case = make_case(source, folder, seed)
            data_file = next(f for f in expected if (folder / f).exists())
            outcome, message = judge(folder, case, expected[data_file])
            results.append(_row(case, outcome, message, str(folder), outcome in RIGHT, log))
    return results


def fuzz_config(source: Path, seeds, log=print) -> list[dict]:
    """The config cases ``seeds`` over the chain of ``source``; one dict per case."""
    from motorjax.faults.config import judge, make_case
    from motorjax.load import load_config

    cfg = load_config(source)
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        for seed in seeds:
            folder = Path(tmp) / "cases" / f"case-{seed}"
            case = make_case(source, folder, seed, cfg)
            outcome, message = judge(folder, source.name, case)
            results.append(_row(case, outcome, message, str(folder), outcome == "error", log))
    return results


def _row(case, outcome: str, message: str, folder: str, right: bool, log) -> dict:
    row = {"seed": case.seed, "mutation": case.mutation, "file": case.file,
           "detail": case.detail, "outcome": outcome, "message": message.replace(folder, "<case>")}
    if not right:
        log(f"WRONG seed {case.seed} {case.mutation} {case.file} {case.detail}: {outcome}: "
            f"{row['message']}")
    return row


def table(results: list[dict], outcomes) -> str:
    """Markdown counts: one row per mutation, one column per outcome."""
    mutations = list(dict.fromkeys(sorted(r["mutation"] for r in results)))
    rows = ["| mutation | cases | " + " | ".join(outcomes) + " |",
            "|---|---|" + "---|" * len(outcomes)]
    for m in [*mutations, None]:
        c = Counter(r["outcome"] for r in results if m is None or r["mutation"] == m)
        rows.append(f"| {m or '**all**'} | {sum(c.values())} | "
                    + " | ".join(str(c[o]) for o in outcomes) + " |")
    return "\n".join(rows)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("target", choices=("reader", "config"))
    p.add_argument("--cases", type=int, default=1000)
    p.add_argument("--first-seed", type=int, default=0)
    p.add_argument("--set", default=str(ROOT / "data" / "atlas_rig"))
    p.add_argument("--config", default=str(ROOT / "configs" / "atlas_fit.toml"))
    p.add_argument("--out", help="result JSON (default bench/results/fuzz_TARGET.json)")
    args = p.parse_args(argv)
    seeds = range(args.first_seed, args.first_seed + args.cases)
    t0 = time.perf_counter()
    results = (fuzz_reader(Path(args.set), seeds) if args.target == "reader"
               else fuzz_config(Path(args.config), seeds))
    seconds = time.perf_counter() - t0
    print(table(results, OUTCOMES[args.target]))
    print(f"{len(results)} cases in {seconds:.1f} s")
    out = Path(args.out or ROOT / "bench" / "results" / f"fuzz_{args.target}.json")
    atomic_write_bytes(out, json.dumps(
        {"command": "python bench/fuzz.py " + " ".join(argv or sys.argv[1:]),
         "seconds": round(seconds, 1), "cases": results}, indent=1).encode())
    wrong = [r for r in results if r["outcome"] not in ("same", "error")]
    return 1 if wrong else 0


if __name__ == "__main__":
    sys.exit(main())
