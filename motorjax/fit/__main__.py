"""``python -m motorjax.fit CONFIG [--data DIR] [--out DIR] [--resume]``: model updating.

Fits the free parameters of CONFIG's ``[fit]`` table (see :mod:`motorjax.fit.settings`)
to the measurement set (``--data``, default ``fit.data_dir``) in three stages
(components → assembly → running motor, :mod:`motorjax.fit.job`), with progress on
stdout and a checkpoint after every iteration (``--resume`` continues an interrupted
job to the same result). Writes, atomically and only when the job completes:
``OUT/fit.json`` (parameters {value, unit, initial, std}, metrics {before, after},
converged, iterations, seconds), ``OUT/report.md`` and the overlay plots. Exit status:
0 converged, 1 finished without converging (or at a bound; said in fit.json and on
stderr), 2 bad input.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from motorjax.cli import UsageError, atomic_write_bytes, run

OUTPUTS = ("fit.json", "report.md", "frf_overlay.png", "spectrum_overlay.png")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m motorjax.fit", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("config", help="motor config TOML with a [fit] table")
    parser.add_argument("--data", help="measurement set folder (default: fit.data_dir)")
    parser.add_argument("--out", default="out/fit", help="output folder (default out/fit)")
    parser.add_argument("--resume", action="store_true", help="continue from OUT's checkpoint")
    parser.add_argument("--thesis", action="store_true",
                        help="fit to the thesis' measured numbers (Tables 4.2–4.5, 1X level, "
                             "sideband spacing) instead of a measurement set; writes "
                             "OUT/thesis_fit.md and OUT/thesis_fit.json")
    args = parser.parse_args(argv)
    from motorjax.load import load_config
    from motorjax.fit.settings import FitSettings
    from motorjax.io import read_set

    cfg = load_config(args.config)
    if args.thesis:
        return _thesis(cfg, Path(args.out))
    settings = cfg.fit or FitSettings()
    data_dir = args.data or settings.data_dir
    if not data_dir:
        raise UsageError(f"{args.config}: no measurement set: give --data DIR or fit.data_dir")
    data = read_set(data_dir)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for name in OUTPUTS:                       # never leave a stale result looking current
        (out / name).unlink(missing_ok=True)
    t0 = time.perf_counter()
    log = lambda msg: print(f"[{time.perf_counter() - t0:6.1f} s] {msg}", flush=True)  # noqa: E731
    from motorjax.fit.job import fit
    result = fit(cfg, data, settings=settings, out_dir=out, resume=args.resume, progress=log)
    write_outputs(out, result, cfg, data, log)
    (out / ".checkpoint.json").unlink(missing_ok=True)
    for m in result.messages:
        print(f"warning: {m}", file=sys.stderr)
    log(f"wrote {out / 'fit.json'} and {out / 'report.md'}")
    return 0 if result.converged else 1


def _thesis(cfg, out: Path) -> int:
    from motorjax.fit.thesis import fit_thesis, markdown

    t0 = time.perf_counter()
    log = lambda msg: print(f"[{time.perf_counter() - t0:6.1f} s] {msg}", flush=True)  # noqa: E731
    result = fit_thesis(cfg, progress=log)
    atomic_write_bytes(out / "thesis_fit.md", markdown(result).encode())
    atomic_write_bytes(out / "thesis_fit.json", json.dumps(result, indent=1).encode())
    log(f"wrote {out / 'thesis_fit.md'}")
    return 0


def write_outputs(out: Path, result, cfg, data, log) -> None:
    import jax.numpy as jnp
    import numpy as np

    from motorjax.fit import report
    from motorjax.fit.job import RUNNING_RPM, RunningTarget, frf_pairs, model_features, \
        spectrum_record
    from motorjax.io import FIT, HAMMER_PARTS
    from motorjax.fit.model import FitModel

    fm = FitModel.from_config(cfg)
    before = {k: jnp.asarray(v["initial"]) for k, v in result.parameters.items()}
    after = {k: jnp.asarray(v["value"]) for k, v in result.parameters.items()}
    curves, coherence = [], {}
    for rec, coh in frf_pairs(data, HAMMER_PARTS, FIT):
        coherence[rec.id] = coh.data
        hs = [np.asarray(fm.hammer_frf(rec, v, data.exponential_window_s))
              for v in (before, after)]
        curves.append((rec.id, rec.x, rec.data, *hs))
    if curves:
        atomic_write_bytes(out / "frf_overlay.png", report.frf_overlay_png(curves))
    s1 = spectrum_record(data, RUNNING_RPM, FIT)
    if s1 is not None:
        target = RunningTarget.from_record(s1)
        spectra = [np.asarray(model_features(fm, v, target)[2][1]) for v in (before, after)]
        atomic_write_bytes(out / "spectrum_overlay.png",
                           report.spectrum_overlay_png(s1.x, s1.data, *spectra, s1.rpm))
    atomic_write_bytes(out / "report.md",
                       report.markdown(result, data.name, cfg.source, curves, coherence,
                                       data.exponential_window_s).encode())
    atomic_write_bytes(out / "fit.json", json.dumps(result.to_json(), indent=1).encode())


if __name__ == "__main__":
    sys.exit(run(main))
