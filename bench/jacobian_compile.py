"""Benchmark: a one-off Jacobian of an FRF stage's residual, eager against compiled.

Run:  taskset -c 1 python bench/jacobian_compile.py

The updating job takes three one-off Jacobians per FRF stage besides its
Levenberg–Marquardt iterations: each part's, to see which grid parameters it is
sensitive to (motorjax.fit.search.multi_starts), and the stage's with the considered
parameters (the consider covariance, motorjax.fit.job). Eager ``jax.jacfwd`` runs op by
op; ``jax.jit(jax.jacfwd(...))`` traces and compiles once, then runs. Both are timed
here side by side, in one process, at the main job's start values, with the same
residuals the job builds; the results must agree.
"""

from __future__ import annotations

import time

import jax
import jax.numpy as jnp
import numpy as np

import motorjax as mj
from motorjax.fit.job import STAGES, frf_pairs, frf_stage_residual, jvals
from motorjax.fit.model import FitModel
from motorjax.io import FIT, read_set
from motorjax.parameters import internal_values


def timed(f, u):
    t0 = time.perf_counter()
    out = np.asarray(f(u))
    return out, time.perf_counter() - t0


def main():
    cfg = mj.load_config("configs/atlas_fit.toml")
    data = read_set("data/atlas_rig")
    fm = FitModel.from_config(cfg)
    values = fm.initial_values()
    values.update(cfg.fit.initial)
    components = STAGES[0]
    free = [n for n in cfg.fit.free if n in components.parameters]
    cases = [(part, free, (part,)) for part in components.parts]
    cases.append(("components + considered", free + list(cfg.fit.consider), components.parts))
    print(f"{'residual':26s} {'eager s':>8s} {'jit s':>8s} {'ratio':>6s}  max |diff|")
    for label, names, parts in cases:
        pairs = frf_pairs(data, parts, FIT)
        fixed = jvals({k: v for k, v in values.items() if k not in names})
        res = frf_stage_residual(fm, pairs, names, fixed, cfg.fit.frf_averages,
                                 data.exponential_window_s)
        u0 = jnp.asarray(internal_values(names, values))
        j_eager, t_eager = timed(jax.jacfwd(res), u0)
        j_jit, t_jit = timed(jax.jit(jax.jacfwd(res)), u0)
        diff = float(np.max(np.abs(j_eager - j_jit)) / max(np.max(np.abs(j_eager)), 1e-300))
        print(f"{label:26s} {t_eager:8.2f} {t_jit:8.2f} {t_eager / t_jit:6.1f}  {diff:.1e}")


if __name__ == "__main__":
    main()
