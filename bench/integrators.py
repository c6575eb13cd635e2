"""Benchmark: diffrax's fixed-step RK4 against motorjax's own RK4 loop, on the same problem.

Run:  python bench/integrators.py [--settle-s S --record-s S]   (default: the config's)

The steady state of the shipped default motor at 10000 RPM (the settling and the record
of its config, the accelerometer every ``output_decimation`` steps), integrated two ways
in one process:

* **own**: :func:`motorjax.simulate.integrate_fixed`, classical RK4 (``rk4_step``) in
  ``lax.scan``, each step checkpointed for reverse mode;
* **diffrax**: ``diffrax.diffeqsolve`` with the classical RK4 tableau as an
  ``AbstractERK`` (:class:`RK4`; diffrax 0.7 ships no classical RK4), a
  ``ConstantStepSize`` at the same step and ``SaveAt(ts=…)`` at the sample times;
  ``adjoint=ForwardMode()`` with ``scan_kind="lax"`` stages for forward-mode
  derivatives, the default ``RecursiveCheckpointAdjoint`` for reverse mode.

Timed, each the best and the worst of ``REPEATS`` calls after compilation: the signal;
the Jacobian of the 19 order levels w.r.t. the updating job's running parameters (the
unbalance, its phase and the EM amplitudes; ``jax.jacfwd``, as the job); the gradient
of their sum (``jax.grad``). The two signals must agree to 1e-9 of their peak: the same
arithmetic in another order, and a time accumulated step by step in diffrax.
"""

import os

os.environ.setdefault("XLA_FLAGS", f"--xla_force_host_platform_device_count={os.cpu_count()}")

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from typing import Callable, ClassVar  # noqa: E402

import diffrax  # noqa: E402
import equinox as eqx  # noqa: E402
import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(__file__))
import motorjax as mj  # noqa: E402
from motorjax.signal import order_amplitudes, to_db  # noqa: E402
from motorjax.simulate import integrate_fixed, record_lengths, sample_times, \
    speed_args  # noqa: E402

RPM = 10000.0
ORDERS = np.arange(1, 20)
REPEATS = 3


class RK4(diffrax.AbstractERK):
    """The classical RK4 (Kutta 1901) as a diffrax Butcher tableau; no embedded error
    estimate (a constant step size needs none)."""

    tableau: ClassVar[diffrax.ButcherTableau] = diffrax.ButcherTableau(
        a_lower=(np.array([0.5]), np.array([0.0, 0.5]), np.array([0.0, 0.0, 1.0])),
        b_sol=np.array([1 / 6, 1 / 3, 1 / 3, 1 / 6]), b_error=np.zeros(4),
        c=np.array([0.5, 0.5, 1.0]))
    interpolation_cls: ClassVar[Callable] = \
        diffrax.ThirdOrderHermitePolynomialInterpolation.from_k

    def order(self, terms):
        return 4


def integrate_diffrax(model, y0, rpm, n_settle: int, n_samples: int, forward: bool):
    """The accelerometer samples of :func:`integrate_fixed`, integrated by diffeqsolve."""
    s = model.settings
    dt = 1.0 / s.step_hz
    n_steps = n_settle + s.output_decimation * n_samples
    ts = sample_times(model, n_settle, n_samples)
    args = speed_args(rpm)
    solver = RK4(scan_kind="lax") if forward else RK4()
    adjoint = diffrax.ForwardMode() if forward else diffrax.RecursiveCheckpointAdjoint()
    sol = diffrax.diffeqsolve(diffrax.ODETerm(model.vector_field), solver, 0.0, ts[-1], dt, y0,
                              args, saveat=diffrax.SaveAt(ts=ts),
                              stepsize_controller=diffrax.ConstantStepSize(),
                              adjoint=adjoint, max_steps=n_steps + 1)
    return jax.vmap(lambda t, y: model.accelerometer(t, y, args))(ts, sol.ys)


def timed(fn, *args):
    """(best, worst) seconds of REPEATS calls after a first (compiling) one, the result."""
    out = jax.block_until_ready(fn(*args))
    times = []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        out = jax.block_until_ready(fn(*args))
        times.append(time.perf_counter() - t0)
    return min(times), max(times), out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--settle-s", type=float, help="settling time [s]")
    parser.add_argument("--record-s", type=float, help="record length [s]")
    args = parser.parse_args()
    model = mj.atlas_example()
    s = model.settings
    y0 = mj.static_equilibrium(model)
    n_settle, n_samples = record_lengths(model, args.settle_s, args.record_s)
    fs = s.sample_hz
    names = ("unbalance_kg_m", "unbalance_phase_rad", *model.excitation.names)

    def params(m):
        return (m.rotor.unbalance_mass, m.rotor.unbalance_phase, m.excitation.amplitudes)

    def signal(m, path):
        if path == "own":
            return integrate_fixed(m, y0, RPM, n_settle, n_samples)[0]
        return integrate_diffrax(m, y0, RPM, n_settle, n_samples, forward=path == "diffrax fwd")

    def levels(theta, m, path):
        sig = signal(eqx.tree_at(params, m, theta), path)
        return to_db(order_amplitudes(sig, fs, RPM / 60, ORDERS))

    theta = params(model)
    print(f"{n_settle + s.output_decimation * n_samples} RK4 steps at {s.step_hz:.0f} Hz, "
          f"{np.size(y0)} states, {n_samples} samples; d/d({', '.join(names)}); "
          f"jax {jax.__version__}, diffrax {diffrax.__version__}, "
          f"{len(jax.local_devices())} XLA devices", flush=True)
    rows = []
    cases = (("signal", ("own", "diffrax fwd", "diffrax rev"), (model,),
              lambda p: lambda m: signal(m, p)),
             ("jacfwd of the order levels", ("own", "diffrax fwd"), (theta, model),
              lambda p: jax.jacfwd(lambda th, m: levels(th, m, p))),
             ("grad of their sum", ("own", "diffrax rev"), (theta, model),
              lambda p: jax.grad(lambda th, m: jnp.sum(levels(th, m, p)))))
    for what, paths, fargs, make in cases:
        ref = None
        for path in paths:
            lo, hi, out = timed(eqx.filter_jit(make(path)), *fargs)
            flat = np.concatenate([np.ravel(x) for x in jax.tree_util.tree_leaves(out)])
            if ref is None:
                ref, t_own = flat, lo
            agree = float(np.max(np.abs(flat - ref)) / np.max(np.abs(ref)))
            rows.append((what, path, lo, hi, lo / t_own, agree))
            print(f"{what}, {path}: best {lo:.3f} s, worst {hi:.3f} s of {REPEATS}; / own "
                  f"{lo / t_own:.3f}; max relative difference to own {agree:.2e}", flush=True)
    print("\n| quantity | integrator | best s | worst s | / own | max rel. difference to own |")
    print("|---|---|---|---|---|---|")
    for what, path, lo, hi, ratio, agree in rows:
        print(f"| {what} | {path} | {lo:.3f} | {hi:.3f} | {ratio:.3f} | {agree:.1e} |")


if __name__ == "__main__":
    main()
