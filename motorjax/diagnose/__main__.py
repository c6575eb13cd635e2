"""``python -m motorjax.diagnose CONFIG --data DIR [--out DIR] [--candidates a,b] [--refits RULE] [--fit DIR | --resume]``
or ``python -m motorjax.diagnose CONFIG --thesis [--out DIR]``.

Diagnoses the sim-to-real gap of CONFIG's model class on a measurement set: fits the
model class (the updating job; ``--fit DIR`` takes that job's fit.json instead, after
checking that it was made from this config and data, :mod:`motorjax.fit.inputs`), localises the residual gap, screens every effect of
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
    parser.add_argument("--fit", metavar="DIR",
                        help="the updating job's output folder (python -m motorjax.fit on the "
                             "same config and data, checked by its fit.json's inputs): its "
                             "fit is the base fit, which the diagnosis then does not repeat")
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
    base = _base_fit(Path(args.fit), cfg, data) if args.fit else None
    if base is not None:
        from motorjax.diagnose.state import STATE
        if args.resume:
            raise UsageError("--fit with --resume: a resumed diagnosis has its base fit "
                             "already; give one of them")
        earlier = sorted(Path(args.out).rglob(STATE)) if Path(args.out).is_dir() else []
        if earlier:
            raise UsageError(f"--fit: {earlier[0]} holds an earlier diagnosis' state; --resume "
                             "that diagnosis, or give --fit a fresh --out")
    log = elapsed_logger()
    with output_folder(args.out, OUTPUTS) as out:
        if base is not None:
            from motorjax.diagnose.state import DiagnosisState
            DiagnosisState(base=base).write(out)
            log(f"base fit: {Path(args.fit) / 'fit.json'} (its inputs are this config's and data)")
        d = diagnose(cfg, data, candidates=only, rule=args.refits, out_dir=out,
                     resume=args.resume or base is not None, progress=log, steps=steps)
        atomic_write_bytes(out / "residual_map.png", report.residual_map_png(
            d["residual_map"], f"Gap of {Path(cfg.source).name} on {data.name} after its fit"))
        atomic_write_bytes(out / "ranking.png", report.ranking_png(d))
        atomic_write_bytes(out / "report.md", report.markdown(d).encode())
        atomic_write_bytes(out / "diagnosis.json", json.dumps(d, indent=1).encode())
    log(f"verdict: {d['verdict']}; wrote {out / 'diagnosis.json'} and {out / 'report.md'}")
    return 0


def _base_fit(folder: Path, cfg, data) -> dict:
    """The updating job's result in ``folder`` (its fit.json without its ``inputs``),
    after :func:`motorjax.fit.inputs.check_inputs`."""
    from motorjax.errors import InputError
    from motorjax.fit.inputs import check_inputs

    path = folder / "fit.json"
    try:
        fitted = json.loads(path.read_text())
    except FileNotFoundError:
        raise InputError(f"{path}: not found; --fit takes the folder python -m motorjax.fit "
                         "wrote") from None
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: not a fit.json ({exc})") from None
    check_inputs(path, fitted, cfg, data)
    return {k: v for k, v in fitted.items() if k != "inputs"}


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
