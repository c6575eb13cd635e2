"""Which running features pull a fitted parameter off its truth?

    python bench/feature_pull.py --case K [--parameter radial_8x_n]

For fit-recovery case K (its case file in bench/results/fit_recovery/ and its rig data
in bench/out/fit_recovery/rig_K, which `python bench/fit_recovery.py` writes), the
running stage's residual of configs/atlas_fit.toml at the truth's running values (the
EM amplitudes and the unbalance; the structure at the fitted values). Per feature f:
the standardised residual r_f, its derivative ∂r_f/∂u with respect to the parameter's
internal variable u, and c_f = r_f ∂r_f/∂u. The gradient of the cost ½‖r‖² is Σ_f c_f:
a negative c_f is a feature that wants the parameter larger, a positive one smaller.
Sorted by c_f, with the residual at the fitted values beside it.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RUNNING = ("tangential_6x_n", "tangential_12x_n", "tangential_18x_n", "radial_8x_n",
           "radial_16x_n", "unbalance_kg_m")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--case", type=int, required=True)
    parser.add_argument("--parameter", default="radial_8x_n", choices=RUNNING)
    args = parser.parse_args(argv)

    import jax
    import numpy as np

    jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp

    from motorjax.fit.job import (SPACING_SIGMA_HZ, damping_from_json, jvals,
                                  running_stage_residual, running_targets)
    from motorjax.fit.model import FitModel
    from motorjax.io import read_set
    from motorjax.load import load_config
    from motorjax.parameters import internal_values

    case = json.loads((ROOT / f"bench/results/fit_recovery/case_{args.case:02d}.json").read_text())
    data = read_set(ROOT / f"bench/out/fit_recovery/rig_{args.case:02d}")
    fitted = case["default"]["values"]
    fm = FitModel.from_config(load_config(ROOT / "configs/atlas_fit.toml")).with_damping(
        damping_from_json(case["default"]["damping"]))
    targets = running_targets(fm, data, values=jvals(fitted))
    labels = [k for t in targets for k in t.residual_labels()]
    sigma = [SPACING_SIGMA_HZ if k.startswith("sideband spacing") else t.sigma_db(k)
             for t in targets for k in t.residual_labels()]
    residual = running_stage_residual(fm, targets, list(RUNNING), jvals(fitted))
    i = RUNNING.index(args.parameter)
    truth = {**fitted, **{n: case["truth"][n] for n in RUNNING}}
    r_fit = np.asarray(residual(jnp.asarray(internal_values(RUNNING, fitted))))
    u = jnp.asarray(internal_values(RUNNING, truth))
    r = np.asarray(residual(u))
    column = np.asarray(jax.jacfwd(residual)(u))[:, i]
    print(f"case {args.case}, {args.parameter}: truth {case['truth'][args.parameter]:.4g}, "
          f"fitted {fitted[args.parameter]:.4g}; cost at the truth's running values "
          f"{0.5 * r @ r:.2f}, at the fitted {0.5 * r_fit @ r_fit:.2f}")
    print(f"{'feature':28s} {'σ':>6s} {'r (truth)':>9s} {'∂r/∂u':>8s} {'c = r ∂r/∂u':>11s} "
          f"{'r (fitted)':>10s}")
    for k in np.argsort(r * column):
        print(f"{labels[k]:28s} {sigma[k]:6.2f} {r[k]:9.2f} {column[k]:8.3f} "
              f"{r[k] * column[k]:11.2f} {r_fit[k]:10.2f}")
    print(f"Σ c = {float(r @ column):.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
