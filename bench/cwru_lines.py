"""A defect's raw spectrum lines, measured against the model: where its energy goes.

    python bench/cwru_lines.py FILE.mat --out DIR --effect outer_race_defect
        [--depth 2e-6] [--line BPFO] [--fs HZ] [--normal data/cwru/97.mat]
        [--config configs/cwru/real.toml]

The healthy model of ``bench/cwru.py`` (``OUT/healthy``, fitted to ``--normal`` if not
there yet) is run with ``--effect`` switched on at ``--depth`` [m] (its candidate
fields from the config). For each harmonic k·f of the monitored bearing's ``--line``
(BPFO or BPFI at the record's speed) up to the model's band, the table gives the line
level 10 log10(Σ A² over ±2.5 Hz) [dB re 1 (m/s²)²] of the normal record, of FILE and
of the model, each spectrum by the model's estimator
(:func:`motorjax.fit.running_records.spectrum_of`); then the measured records' band
levels up to the Nyquist frequency. A fault whose measured lines peak where the
model's do not shows the path (housing resonances) the model lacks, not a wrong size.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cwru import against_healthy, healthy_model, import_record  # noqa: E402

BANDS_HZ = ((10, 900), (900, 2000), (2000, 3200), (3200, 6000), (6000, 10000),
            (10000, 14000), (14000, 18000), (18000, 24000))


def line_db(freq_hz, amplitude, centre_hz: float) -> float:
    """10 log10(Σ A² over centre ± 2.5 Hz) [dB re 1 (m/s²)²]: the fit's line power
    (:func:`motorjax.fit.features.line_power`)."""
    from motorjax.fit.features import line_power

    return float(10 * np.log10(float(line_power(freq_hz, amplitude, centre_hz)) + 1e-30))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("file", help="a CWRU MAT file")
    parser.add_argument("--out", required=True, help="bench/cwru.py's output folder")
    parser.add_argument("--effect", required=True, help="the defect effect to switch on")
    parser.add_argument("--depth", type=float, default=2e-6, help="its depth [m]")
    parser.add_argument("--line", choices=("BPFO", "BPFI"), default="BPFO")
    parser.add_argument("--fs", type=float, default=48000.0, help="sampling rate [Hz]")
    parser.add_argument("--normal", default=str(ROOT / "data/cwru/97.mat"))
    parser.add_argument("--config", default=str(ROOT / "configs/cwru/real.toml"))
    args = parser.parse_args(argv)

    import jax

    jax.config.update("jax_enable_x64", True)
    from motorjax.effects import with_effect
    from motorjax.fit.features import defect_lines_hz
    from motorjax.fit.job import model_features, running_targets
    from motorjax.fit.model import FitModel
    from motorjax.fit.running_records import spectrum_of
    from motorjax.load import load_config

    out = Path(args.out)
    cfg = load_config(args.config)
    fitted, bg = healthy_model(cfg, args.normal, args.fs, out)
    cfg = against_healthy(cfg, fitted, bg)
    sets = {name: import_record(path, cfg, args.fs, out / "sets" / Path(path).stem)
            for name, path in (("normal", args.normal), ("record", args.file))}
    rec = {k: s.records[0] for k, s in sets.items()}
    nyquist = args.fs / 2
    spec = {k: spectrum_of(r, cfg.simulation.record_s, nyquist) for k, r in rec.items()}
    fm = FitModel.from_config(with_effect(cfg, args.effect, depth_m=args.depth))
    values = {**fm.initial_values(), **{n: p["value"] for n, p in fitted["parameters"].items()}}
    _, _, (f_model, a_model) = model_features(fm, values, running_targets(fm, sets["record"])[0])
    f_model, a_model = np.asarray(f_model), np.asarray(a_model)

    bearing = fm.motor.bearings[fm.cfg.monitored_index]
    base = defect_lines_hz(bearing, rec["record"].rpm / 60.0, 1)[f"{args.line} 1"]
    print(f"{args.line} = {base:.2f} Hz at {rec['record'].rpm:.0f} RPM; {args.effect} at "
          f"{args.depth:g} m. Line levels [dB re 1 (m/s^2)^2]:")
    print(f"{'k':>3} {'Hz':>6} {'normal':>7} {Path(args.file).stem:>7} {'model':>7}")
    for k in range(1, int(f_model[-1] // base) + 1):
        c = k * base
        print(f"{k:3d} {c:6.0f} " + " ".join(
            f"{line_db(np.asarray(s.x), np.asarray(s.data), c):7.1f}" for s in spec.values())
              + f" {line_db(f_model, a_model, c):7.1f}")
    print("band levels of the measured records [dB re 1 (m/s^2)^2]:")
    for lo, hi in BANDS_HZ:
        if lo < nyquist:
            print(f"{lo:>6}-{hi:<6} " + " ".join(
                f"{10 * np.log10(np.sum(np.asarray(s.data)[(s.x >= lo) & (s.x < hi)] ** 2)):7.1f}"
                for s in spec.values()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
