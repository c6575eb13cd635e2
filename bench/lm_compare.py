"""Benchmark: motorjax's Levenberg–Marquardt (``motorjax.least_squares``) against
optimistix's (``optx.LevenbergMarquardt`` through ``optx.least_squares``) on the same
problems, side by side in one process.

Run:  python bench/lm_compare.py [--calibration]

Problems (data/atlas_rig, configs/atlas_fit.toml):
1. the components stage (6 moduli + damping, 9303 FRF residuals) from the job's start
   values (15–30 % off);
2. the same from the best grid point of the start search (inside the basin);
3. the assembly stage (damping, loss factor, two joint compliances) from the job's start.
Reported: the final cost, the residual and Jacobian evaluations (optimistix: its steps
and the evaluations counted by a host callback in the residual), and the wall time with
compilation, and without (second run).

``--calibration``: the flexbody calibration (``motorjax.flexbody.calibration``) of KT,
KTA and the stator to the thesis' Tables 4.2–4.4 from the nominal moduli, once with
motorjax's LM and once with optimistix's in its place (rtol = atol = 1e-10, the
tolerances it ran with before), side by side: the calibrated moduli, the frequency
errors, the LM iterations and the time.
"""

from __future__ import annotations

import time

import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx

import motorjax as mj
from motorjax.fit.job import frf_pairs, frf_stage_residual
from motorjax.fit.model import FitModel
from motorjax.least_squares import levenberg_marquardt
from motorjax.fit.search import multi_starts
from motorjax.io import read_set
from motorjax.parameters import MODULI, PARAMETERS

TOL = 1e-6           # the job's relative cost decrease (fit.tolerance)


def problem(fm, data, cfg, parts, names):
    values = fm.initial_values()
    values.update(cfg.fit.initial)
    fixed = {k: jnp.asarray(v) for k, v in values.items() if k not in names}
    pairs = frf_pairs(data, parts, "fit")
    residual = frf_stage_residual(fm, pairs, names, fixed, cfg.fit.frf_averages,
                                  data.exponential_window_s)
    u0 = np.asarray([PARAMETERS[n].to_internal(values[n]) for n in names])
    return residual, u0, values, pairs, fixed


def run_ours(residual, u0):
    t0 = time.perf_counter()
    st, _ = levenberg_marquardt(residual, u0, max_iterations=100, tol=TOL)
    return st.cost, f"{st.evaluations} + {st.jacobians} J", st.iteration, time.perf_counter() - t0


def run_optx(residual, u0):
    count = {"n": 0}

    def tick(_):
        count["n"] += 1

    def fn(u, _):
        jax.debug.callback(tick, u[0])
        return residual(u)

    solver = optx.LevenbergMarquardt(rtol=TOL, atol=1e-8)
    t0 = time.perf_counter()
    sol = optx.least_squares(fn, solver, jnp.asarray(u0), max_steps=100, throw=False)
    r = np.asarray(residual(sol.value))
    dt = time.perf_counter() - t0
    return (0.5 * float(r @ r), f"{count['n']} traced-fn calls", int(sol.stats["num_steps"]),
            dt, str(sol.result))


class _OptxState:
    def __init__(self, sol):
        self.u = [float(x) for x in np.asarray(sol.value)]
        self.converged = bool(sol.result == optx.RESULTS.successful)
        self.iteration = int(sol.stats["num_steps"])


def optx_lm(residual, u0, *, max_iterations, tol):
    """optimistix's LM behind motorjax's signature (the calibration's former solver)."""
    solver = optx.LevenbergMarquardt(rtol=1e-10, atol=1e-10)
    sol = optx.least_squares(lambda u, _: residual(u), solver, jnp.asarray(u0),
                             max_steps=max_iterations, throw=False)
    return _OptxState(sol), None


def calibration():
    import tomllib

    from motorjax.flexbody import calibration as cal_module
    from motorjax.flexbody.fe import DEFAULT_MATERIALS
    from motorjax.flexbody.housing import load_part

    cfg = mj.load_config("configs/atlas.toml")
    with open("data/atlas_reference.toml", "rb") as fh:
        modal = tomllib.load(fh)["modal"]
    print("| part | solver | calibrated moduli [GPa] | errors [%] | LM iterations | time (s) |")
    print("|---|---|---|---|---|---|")
    ours = cal_module.levenberg_marquardt
    for part in ("KT", "KTA", "stator"):
        _, body, _, rho = load_part(cfg, part)
        e0 = jnp.asarray([DEFAULT_MATERIALS[m].youngs_modulus for m in body.materials])
        oop = modal["stator_out_of_plane_hz"] if part == "stator" else None
        for label, solver in (("motorjax", ours), ("optimistix", optx_lm)):
            cal_module.levenberg_marquardt = solver
            iterations = []
            calibrate = cal_module.calibrate

            def counted(*a, **k):
                c = calibrate(*a, **k)
                iterations.append(c.iterations)
                return c
            cal_module.calibrate = counted
            t0 = time.perf_counter()
            cal = cal_module.calibrate_part(body, e0, rho, part, modal[f"{part.lower()}_measured_hz"],
                                            oop)
            dt = time.perf_counter() - t0
            cal_module.calibrate = calibrate
            moduli = ", ".join(f"{cal.modulus[m] / 1e9:.6f}" for m in cal_module.FREE_MATERIALS[part])
            errors = ", ".join(f"{e:+.3f}" for e in cal.error_percent)
            print(f"| {part} | {label} | {moduli} | {errors} | {iterations} | {dt:.1f} |",
                  flush=True)
    cal_module.levenberg_marquardt = ours


def main():
    import sys

    if "--calibration" in sys.argv[1:]:
        calibration()
        return
    cfg = mj.load_config("configs/atlas_fit.toml")
    data = read_set("data/atlas_rig")
    fm = FitModel.from_config(cfg)
    comp = [n for n in cfg.fit.free if n in MODULI] + ["damping_ratio"]
    asm = ["damping_ratio", "lamination_damping.loss_factor",
           "joint_compliance.kt_compliance_m3_per_n", "joint_compliance.kta_compliance_m3_per_n"]
    cases = []
    residual, u0, values, pairs, fixed = problem(fm, data, cfg, ("KT", "KTA", "stator"), comp)
    cases.append(("components, job start", residual, u0))
    parts = {p: frf_stage_residual(fm, [q for q in pairs if q[0].part == p], comp, fixed,
                                   cfg.fit.frf_averages, data.exponential_window_s)
             for p in ("KT", "KTA", "stator")}
    starts, _ = multi_starts(parts, comp, u0, values, MODULI, 1)
    cases.append(("components, best grid point", residual, starts[0]))
    residual_a, u0_a, *_ = problem(fm, data, cfg, ("assembly",), asm)
    cases.append(("assembly, job start", residual_a, u0_a))
    print("| problem | method | final cost | evaluations | steps | time, 1st run (s) | "
          "time, 2nd run (s) | result |")
    print("|---|---|---|---|---|---|---|---|")
    for label, res, u in cases:
        a = run_ours(res, u)
        a2 = run_ours(res, u)
        print(f"| {label} | motorjax LM | {a[0]:.6g} | {a[1]} | {a[2]} | {a[3]:.1f} | "
              f"{a2[3]:.1f} | |", flush=True)
        b = run_optx(res, u)
        b2 = run_optx(res, u)
        print(f"| {label} | optx.LevenbergMarquardt | {b[0]:.6g} | {b[1]} | {b[2]} | "
              f"{b[3]:.1f} | {b2[3]:.1f} | {b[4]} |", flush=True)


if __name__ == "__main__":
    main()
