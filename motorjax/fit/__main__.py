"""``python -m motorjax.fit CONFIG [--data DIR] [--out DIR] [--resume]``: model updating.

Fits the free parameters of CONFIG's ``[fit]`` table (see :mod:`motorjax.fit.settings`)
to the measurement set (``--data``, default ``fit.data_dir``) in three stages
(components → assembly → running motor, :mod:`motorjax.fit.job`), with progress on
stdout and a checkpoint after every iteration (``--resume`` continues an interrupted
job to the same result). Writes, atomically and only when the job completes:
``OUT/fit.json`` (parameters {value, unit, initial, std}, metrics {before, after},
converged, iterations, seconds, and the digests of its config and data,
:mod:`motorjax.fit.inputs`), ``OUT/report.md``, the overlay plots and, on time
records (``measurement.running_records = "time"``), ``OUT/background.json``: what the
fitted class lacks on those records, for ``measurement.background_file``
(:mod:`motorjax.fit.running_records`). Exit status:
0 converged, 1 finished without converging (or at a bound; said in fit.json and on
stderr), 2 bad input.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from motorjax.cli import (atomic_write_bytes, data_dir_of, elapsed_logger, job_parser,
                          output_folder, run)

OUTPUTS = ("fit.json", "report.md", "frf_overlay.png", "spectrum_overlay.png", "background.json")


def main(argv: list[str] | None = None) -> int:
    parser = job_parser("python -m motorjax.fit", __doc__,
                        "motor config TOML with a [fit] table", "out/fit")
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
    data = read_set(data_dir_of(args, cfg))
    log = elapsed_logger()
    from motorjax.fit.checkpoint import CHECKPOINT
    from motorjax.fit.job import fit
    with output_folder(args.out, OUTPUTS) as out:
        result = fit(cfg, data, settings=settings, out_dir=out, resume=args.resume,
                     progress=log)
        write_outputs(out, result, cfg, data, log)
    (out / CHECKPOINT).unlink(missing_ok=True)
    for m in result.messages:
        print(f"warning: {m}", file=sys.stderr)
    log(f"wrote {out / 'fit.json'} and {out / 'report.md'}")
    return 0 if result.converged else 1


def _thesis(cfg, out: Path) -> int:
    from motorjax.fit.thesis import fit_thesis, markdown

    log = elapsed_logger()
    result = fit_thesis(cfg, progress=log)
    atomic_write_bytes(out / "thesis_fit.md", markdown(result).encode())
    atomic_write_bytes(out / "thesis_fit.json", json.dumps(result, indent=1).encode())
    log(f"wrote {out / 'thesis_fit.md'}")
    return 0


def write_outputs(out: Path, result, cfg, data, log) -> None:
    import jax.numpy as jnp
    import numpy as np

    from motorjax.fit import report
    from motorjax.fit.job import RunningTarget, defect_lines, frf_pairs, model_features, \
        running_targets, with_em_lines
    from motorjax.fit.running_records import motor_records
    from motorjax.flexbody.housing import hammer_parts
    from motorjax.io import FIT
    from motorjax.fit.model import FitModel

    start = FitModel.from_config(cfg)                   # the model before the fit
    fitted = start.with_damping(result.mode_damping())  # its measured modes' ζ after it
    before = {k: jnp.asarray(v["initial"]) for k, v in result.parameters.items()}
    after = {k: jnp.asarray(v["value"]) for k, v in result.parameters.items()}
    curves, coherence = [], {}
    for rec, coh in frf_pairs(data, hammer_parts(cfg), FIT):
        coherence[rec.id] = coh.data
        hs = [np.asarray(fm.hammer_frf(rec, v, data.exponential_window_s))
              for fm, v in ((start, before), (fitted, after))]
        curves.append((rec.id, rec.x, rec.data, *hs))
    if curves:
        atomic_write_bytes(out / "frf_overlay.png", report.frf_overlay_png(curves))
    s1 = next((r for r, _ in motor_records(start, data, FIT) if r.rpm == cfg.measurement.rpm
               and r.response[0] == cfg.sensors[0].name), None)
    if s1 is not None:
        target = RunningTarget.from_record(s1, features=start.features)
        runs = []
        for fm, v in ((start, before), (fitted, after)):
            target = with_em_lines(fm, target, v)
            runs.append((target, model_features(fm, v, target)))
        em = [(k * s1.rpm / 60.0, float(feats[f"order {k}X"]), target.sigma_db(f"order {k}X"))
              for target, (feats, _, _) in runs[1:] if target.em is not None
              for k in {int(o.shaft_order) for o in cfg.excitation.orders}
              if f"order {k}X" in feats]
        atomic_write_bytes(out / "spectrum_overlay.png", report.spectrum_overlay_png(
            s1.x, s1.data, *[np.asarray(r[2][1]) for _, r in runs], s1.rpm, em))
    if cfg.measurement.running_records == "time":
        from motorjax.fit.running_records import background, write_background

        targets = running_targets(fitted, data, lambda r: defect_lines(r, fitted),
                                  values=after)
        feats = [model_features(fitted, after, t)[0] for t in targets]
        atomic_write_bytes(out / "background.json", write_background(
            background(targets, feats), [t.record_id for t in targets]))
    atomic_write_bytes(out / "report.md",
                       report.markdown(result, data.name, cfg.source, curves, coherence,
                                       data.exponential_window_s, start.features.frf_band_hz,
                                       cfg.measurement.rpm).encode())
    from motorjax.fit.inputs import input_digests
    atomic_write_bytes(out / "fit.json", json.dumps(
        {**result.to_json(), "inputs": input_digests(cfg, data)}, indent=1).encode())


if __name__ == "__main__":
    sys.exit(run(main))
