"""Benchmark: the default updating job, and gradient LM against a derivative-free
baseline (scipy Nelder–Mead) on the same problem.

Run:  python bench/fit.py

1. The components stage of the default job (7 moduli + damping from the three part
   FRFs of data/atlas_rig): Levenberg–Marquardt with JAX Jacobians against Nelder–Mead
   on the same cost ½‖r‖², in the same process, from the same start. Reported: model
   evaluations (a Jacobian counted as one evaluation, and also as n_params) to reach
   the LM's final cost within 1 %, and wall time.
2. The whole job end to end is timed by running the CLI (``python -m motorjax.fit
   configs/atlas_fit.toml``, the README main job); its seconds are in fit.json.
"""

import time

import jax
import jax.numpy as jnp
import numpy as np
from scipy.optimize import minimize

import motorjax as mj
from motorjax.fit.job import frf_pairs, frf_stage_residual
from motorjax.fit.model import FitModel
from motorjax.least_squares import levenberg_marquardt
from motorjax.parameters import PARAMETERS
from motorjax.io import read_set


def main():
    cfg = mj.load_config(mj.default_config_path())
    data = read_set("data/atlas_rig")
    fm = FitModel.from_config(cfg)
    names = [n for n in cfg.fit.free if n.endswith("modulus_pa")] + ["damping_ratio"]
    values = fm.initial_values()
    values.update(cfg.fit.initial)
    fixed = {k: jnp.asarray(v) for k, v in values.items() if k not in names}
    residual = frf_stage_residual(fm, frf_pairs(data, ("KT", "KTA", "stator"), "fit"), names,
                                  fixed, cfg.fit.frf_averages)
    u0 = np.asarray([PARAMETERS[n].to_internal(values[n]) for n in names])
    t0 = time.perf_counter()
    st, _ = levenberg_marquardt(residual, u0, max_iterations=50)
    t_lm = time.perf_counter() - t0
    target = st.cost * 1.01
    res_j = jax.jit(residual)
    res_j(jnp.asarray(u0))
    count = {"n": 0, "hit": None}

    def cost(u):
        count["n"] += 1
        r = np.asarray(res_j(jnp.asarray(u)))
        c = 0.5 * float(r @ r)
        if count["hit"] is None and c <= target:
            count["hit"] = count["n"]
        return c

    t0 = time.perf_counter()
    nm = minimize(cost, u0, method="Nelder-Mead",
                  options={"maxfev": 4000, "xatol": 1e-10, "fatol": 1e-10 * st.cost})
    t_nm = time.perf_counter() - t0
    n = len(names)
    lm_evals = st.evaluations + st.jacobians
    print(f"components stage, {n} parameters, {res_j(jnp.asarray(u0)).size} residuals")
    print(f"  LM: final cost {st.cost:.6g} after {st.iteration} iterations, {st.evaluations} "
          f"residual + {st.jacobians} Jacobian evaluations ({st.evaluations + n * st.jacobians} "
          f"counting a Jacobian as {n}), {t_lm:.1f} s incl. compilation")
    print(f"  Nelder-Mead: final cost {nm.fun:.6g} after {nm.nfev} evaluations, {t_nm:.1f} s; "
          f"reached the LM cost +1 % after {count['hit']} evaluations")
    if count["hit"]:
        print(f"  ratio NM/LM evaluations to the same cost: {count['hit'] / lm_evals:.1f} "
              f"(Jacobian = 1), {count['hit'] / (st.evaluations + n * st.jacobians):.1f} "
              f"(Jacobian = {n})")
    else:
        print(f"  Nelder-Mead never reached the LM cost in {nm.nfev} evaluations: ratio > "
              f"{nm.nfev / lm_evals:.0f} (Jacobian = 1)")


if __name__ == "__main__":
    main()
