"""The EM order lines over phase draws, against their incoherent expectation.

    python bench/em_phases.py [--config configs/atlas_fit.toml] [--seeds 0 7 11]

At the config's values and amplitudes, the order lines of the EM orders at the shipped
set's fit and held-out speeds for each ``phase_seed`` (uniform phases per armature and
order, motorjax.excitation), and the line the running class of ``fit.em_phases =
"incoherent"`` predicts without any phases: 10 log10(P⁰ + A² Σ_k |H_k|²) ± σ over
uniform phases (motorjax.fit.em_incoherent). Levels in dB re 1 (m/s²)², the line's
power over ±2.5 Hz plus the measured floor, as the fit compares them. Then the other
order lines, the EM orders' intermodulation with the shaft's and with each other: the
model's own draw against the mean over the class's simulated draws, to which the
running class shifts them.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--config", default=str(ROOT / "configs/atlas_fit.toml"))
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 7, 11])
    args = parser.parse_args(argv)

    import jax

    jax.config.update("jax_enable_x64", True)
    from motorjax.fit.em_incoherent import SPREAD_DRAWS
    from motorjax.fit.job import model_features, running_targets, with_em_lines
    from motorjax.fit.model import FitModel
    from motorjax.io import ROLES, read_set
    from motorjax.load import load_config

    cfg = load_config(args.config)
    data = read_set(cfg.fit.data_dir)
    fm = FitModel.from_config(cfg)
    values = fm.initial_values()
    targets = sorted({t.rpm: t for role in ROLES for t in running_targets(
        fm, data, role=role, values=values)}.values(), key=lambda t: t.rpm)
    orders = [(o.name, int(o.shaft_order)) for o in cfg.excitation.orders]
    t0 = time.perf_counter()
    for t in [dataclasses.replace(t, em=None) for t in targets]:
        rows = {}
        for seed in args.seeds:
            c = dataclasses.replace(cfg, excitation=dataclasses.replace(cfg.excitation,
                                                                        phase_seed=seed))
            f = FitModel.from_config(c)
            feats = model_features(f, values, t)[0]
            rows[f"seed {seed}"] = [float(feats[f"order {k}X"]) for _, k in orders]
        incoherent = with_em_lines(fm, t, values)
        lines = incoherent.em
        feats = model_features(fm, values, incoherent)[0]
        print(f"{t.rpm:.0f} RPM ({t.record_id}), measured and modelled line levels [dB]:")
        print(f"{'order':>8} {'measured':>9} " + " ".join(f"{k:>8}" for k in rows)
              + f" {'expected ± σ':>14} {'spread':>7}")
        for i, (name, k) in enumerate(orders):
            key = f"order {k}X"
            vals = [rows[s][i] for s in rows]
            print(f"{key:>8} {t.features[key]:9.1f} " + " ".join(f"{v:8.1f}" for v in vals)
                  + f" {float(feats[key]):8.1f} ± {lines.sigma_db.get(key, 0.0):4.1f}"
                  + f" {max(vals) - min(vals):7.1f}")
        own = model_features(fm, values, dataclasses.replace(t, em=None))[0]
        print(f"{t.rpm:.0f} RPM, the other order lines: the model's own draw (seed "
              f"{cfg.excitation.phase_seed}), the mean over the class's "
              f"{SPREAD_DRAWS} draws, and the own draw's distance from it [dB, σ]:")
        print(f"{'order':>8} {'measured':>9} {'own':>8} {'mean ± σ':>14} {'own − mean':>10}")
        for key in sorted((k for k in lines.offset_db if k.startswith("order ")),
                          key=lambda k: int(k.split()[1][:-1])):
            d, sd = lines.offset_db[key], lines.sigma_db.get(key, 0.0)
            print(f"{key:>8} {t.features[key]:9.1f} {float(own[key]):8.1f} "
                  f"{float(own[key]) + d:8.1f} ± {sd:4.1f} "
                  + (f"{-d / sd:9.1f}σ" if sd > 0.05 else f"{'':>10}"))
    print(f"({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
