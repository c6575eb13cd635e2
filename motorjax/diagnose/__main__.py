"""``python -m motorjax.diagnose CONFIG --data DIR [--out DIR] [--candidates a,b] [--refits RULE] [--resume]``
or ``python -m motorjax.diagnose CONFIG --thesis [--out DIR]``.

Diagnoses the sim-to-real gap of CONFIG's model class on a measurement set: fits the
model class (the updating job), localises the residual gap, screens every effect of
the library the model class lacks (score test), refits the best three (``--refits``:
another rule), ranks them by
ΔQBIC with the gap on held-out records before and after, and gives the verdict: an
effect name, ``none`` (the gap is at the noise level) or ``unexplained``
(:mod:`motorjax.diagnose.job`). Progress on stdout; the state is saved after the base
fit, every screen and every refit (``--resume`` continues). Writes, atomically and only
when the diagnosis completes: ``OUT/diagnosis.json`` (``localization``, ``ranking``,
``verdict``, …), ``OUT/report.md``, ``OUT/residual_map.png`` and ``OUT/ranking.png``.

``--thesis`` diagnoses the gap on the thesis' own measured numbers instead (Tables
4.2–4.5 and the sidebands of Fig. 5.4; :mod:`motorjax.diagnose.thesis`) and writes
``OUT/diagnosis.json``, ``OUT/report.md``, ``OUT/assembly_modes.png``,
``OUT/sidebands.png`` and ``OUT/ranking.png``.
Exit status: 0 done, 2 bad input.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from motorjax.cli import (UsageError, atomic_write_bytes, data_dir_of, elapsed_logger,
                          job_parser, output_folder, run)
from motorjax.diagnose.job import RULE, RULES       # the package imports the job anyway

OUTPUTS = ("diagnosis.json", "report.md", "residual_map.png", "ranking.png")
THESIS_OUTPUTS = ("diagnosis.json", "report.md", "assembly_modes.png", "ranking.png",
                  "sidebands.png")


def main(argv: list[str] | None = None) -> int:
    parser = job_parser("python -m motorjax.diagnose", __doc__,
                        "motor config TOML: its model class and [fit] table", "out/diagnose")
    parser.add_argument("--candidates", help="comma-separated effects to consider (default: "
                                             "every effect the model class lacks)")
    parser.add_argument("--steps", type=int, default=None,
                        help="effects the forward selection adds at most (default 3; 1: the "
                             "first verdict alone)")
    parser.add_argument("--refits", choices=RULES, default=RULE,
                        help=f"which screened candidates are refitted (default {RULE}: the "
                             "three best and any the gate passes; sequential: one at a time "
                             "by evidence, until one explains the held-out records as well "
                             "as the fit records; every: all, the brute force)")
    parser.add_argument("--thesis", action="store_true",
                        help="diagnose the gap on the thesis' measured numbers (Tables "
                             "4.2–4.5, the sidebands of Fig. 5.4) instead of a measurement set")
    args = parser.parse_args(argv)
    from motorjax.load import load_config
    from motorjax.io import read_set

    cfg = load_config(args.config)
    if args.thesis:
        return _thesis(cfg, args)
    data = read_set(data_dir_of(args, cfg))
    only = [c.strip() for c in args.candidates.split(",") if c.strip()] if args.candidates \
        else None
    from motorjax.diagnose.job import STEPS, candidates_of, diagnose
    from motorjax.diagnose import report

    candidates_of(cfg, only)                   # a bad --candidates fails before any output
    steps = STEPS if args.steps is None else args.steps
    if steps < 1:
        raise UsageError(f"--steps {steps}: expected a whole number ≥ 1")
    log = elapsed_logger()
    with output_folder(args.out, OUTPUTS) as out:
        d = diagnose(cfg, data, candidates=only, rule=args.refits, out_dir=out,
                     resume=args.resume, progress=log, steps=steps)
        atomic_write_bytes(out / "residual_map.png", report.residual_map_png(
            d["residual_map"], f"Gap of {Path(cfg.source).name} on {data.name} after its fit"))
        atomic_write_bytes(out / "ranking.png", report.ranking_png(d))
        atomic_write_bytes(out / "report.md", report.markdown(d).encode())
        atomic_write_bytes(out / "diagnosis.json", json.dumps(d, indent=1).encode())
    log(f"verdict: {d['verdict']}; wrote {out / 'diagnosis.json'} and {out / 'report.md'}")
    return 0


def _thesis(cfg, args) -> int:
    from motorjax.diagnose import report, thesis_report
    from motorjax.diagnose.thesis import diagnose_thesis, thesis_candidates

    if args.data or args.resume:
        raise UsageError("--thesis takes no --data or --resume: its data are the thesis' "
                         "tables (docs/theory/diagnosis.md)")
    only = [c.strip() for c in args.candidates.split(",") if c.strip()] \
        if args.candidates else None
    thesis_candidates(cfg, only)             # a bad --candidates fails before any output
    log = elapsed_logger()
    with output_folder(args.out, THESIS_OUTPUTS) as out:
        d = diagnose_thesis(cfg, candidates=only, progress=log)
        atomic_write_bytes(out / "assembly_modes.png", thesis_report.modes_png(d))
        atomic_write_bytes(out / "ranking.png", report.ranking_png(d))
        atomic_write_bytes(out / "sidebands.png", thesis_report.sidebands_png(d))
        atomic_write_bytes(out / "report.md", thesis_report.markdown(d).encode())
        atomic_write_bytes(out / "diagnosis.json", json.dumps(d, indent=1).encode())
    log(f"verdict: {d['verdict']}; wrote {out / 'diagnosis.json'} and {out / 'report.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(run(main))
