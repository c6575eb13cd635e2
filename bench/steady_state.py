"""Benchmark: one steady-state point at 10000 RPM (1 s record after settling, 0–3200 Hz).

Run:  python bench/steady_state.py   (needs the bench extra: pip install -e '.[bench]')

Reports, in one process: JAX fixed-path compile time and seconds per point; the same
equations in a Numba fixed-step RK4 loop; a 71-point vmapped/sharded sweep
(6500–10000 step 50) against 71 Numba points shared over the cores; scipy solve_ivp at
matched spectral accuracy; and the gradient of a spectrum loss w.r.t. 12 parameters
against the forward time, with the peak resident memory.

The model is the default motor with its housing's residual-flexibility output term
removed (``residual_flexibility = None``): the Numba loop implements the equations of
motion and the modal accelerometer only, and a baseline must run the same equations.
The term touches the output, not the dynamics (see ``MotorModel.accelerometer``).
"""

import os

os.environ.setdefault("XLA_FLAGS", f"--xla_force_host_platform_device_count={os.cpu_count()}")

import resource  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import equinox as eqx  # noqa: E402
import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

sys.path.insert(0, os.path.dirname(__file__))
import motorjax as mj  # noqa: E402
import numba_motor  # noqa: E402
from motorjax.signal import order_amplitudes, to_db  # noqa: E402
from motorjax.simulate import integrate_fixed, record_lengths, sample_times, sweep  # noqa: E402

RPM = 10000.0
ORDERS = np.arange(1, 20)


def timed(fn, repeat=3):
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        jax.block_until_ready(out)
        best = min(best, time.perf_counter() - t0)
    return best, out


def order_db(sig, fs):
    return np.asarray(to_db(order_amplitudes(jnp.asarray(sig), fs, RPM / 60, ORDERS)))


def main():
    model = eqx.tree_at(lambda m: m.housing.residual_flexibility, mj.atlas_example(), None,
                        is_leaf=lambda x: x is None)
    s = model.settings
    y0 = mj.static_equilibrium(model)
    n_settle, n_samples = record_lengths(model)
    fs = s.sample_hz
    run = eqx.filter_jit(lambda m, r: integrate_fixed(m, y0, r, n_settle, n_samples)[0])
    t0 = time.perf_counter()
    jax.block_until_ready(run(model, RPM))
    t_first = time.perf_counter() - t0
    t_jax, sig = timed(lambda: run(model, RPM))
    print(f"JAX fixed path: first call {t_first:.2f} s, compile ≈ {t_first - t_jax:.2f} s, "
          f"{t_jax:.3f} s per point ({s.settle_s + s.record_s:.2f} s simulated, "
          f"{n_settle + n_samples * s.output_decimation} RK4 steps)")

    p = numba_motor.pack(model)
    dt = 1 / s.step_hz
    numba_motor.run(p, y0, RPM, dt, 10, 4, s.output_decimation)  # compile
    t_nb, nb_sig = timed(lambda: numba_motor.run(p, y0, RPM, dt, n_settle, n_samples,
                                                 s.output_decimation))
    diff = np.max(np.abs(order_db(nb_sig, fs) - order_db(sig, fs)))
    print(f"Numba RK4 loop: {t_nb:.3f} s per point (orders differ from JAX by {diff:.2e} dB); "
          f"JAX/Numba = {t_jax / t_nb:.2f}")

    rpms = np.arange(6500.0, 10000.0 + 1, 50.0)
    n_dev = len(jax.local_devices())
    t0 = time.perf_counter()
    sw = sweep(model, rpms)
    t_sweep_first = time.perf_counter() - t0
    t0 = time.perf_counter()
    sw = sweep(model, rpms)
    t_sweep = time.perf_counter() - t0
    t_nb_sweep = len(rpms) * t_nb / n_dev
    print(f"71-point sweep on {n_dev} devices: {t_sweep:.2f} s (first call {t_sweep_first:.2f} s); "
          f"71 Numba points / {n_dev} cores = {t_nb_sweep:.2f} s; ratio {t_sweep / t_nb_sweep:.2f}; "
          f"all ok: {bool(np.all(np.asarray(sw.ok)))}")

    # scipy at matched spectral accuracy: loosest DOP853 rtol whose orders agree with the
    # JAX fast path within 0.1 dB (the accuracy the fast path is tested to)
    ts = np.asarray(sample_times(model, n_settle, n_samples))
    args = {"omega": RPM * 2 * np.pi / 60}
    vf = jax.jit(lambda t, y: model.vector_field(t, y, args))
    acc = jax.jit(jax.vmap(lambda t, y: model.accelerometer(t, y, args)))
    vf(0.0, y0)
    for rtol in (1e-6, 1e-8):
        t0 = time.perf_counter()
        sol = solve_ivp(lambda t, y: np.asarray(vf(t, y)), (0.0, ts[-1]), np.asarray(y0),
                        method="DOP853", t_eval=ts, rtol=rtol, atol=rtol * 1e-4)
        t_ivp = time.perf_counter() - t0
        sp = np.asarray(acc(jnp.asarray(ts), jnp.asarray(sol.y.T)))
        d = np.max(np.abs(order_db(sp, fs) - order_db(sig, fs)))
        print(f"scipy solve_ivp DOP853 rtol={rtol:g}: {t_ivp:.1f} s ({sol.nfev} evaluations), "
              f"max order difference to JAX {d:.3f} dB; solve_ivp/JAX = {t_ivp / t_jax:.0f}")
        if d < 0.1:
            break

    # gradient of a spectrum loss w.r.t. 22 parameters (unbalance, phase, 5 EM, 14 dampings, clearance)
    def params(m):
        return (m.rotor.unbalance_mass, m.rotor.unbalance_phase, m.excitation.amplitudes,
                m.housing.zeta, m.bearings[0].clearance)

    def loss(theta, m):
        m = eqx.tree_at(params, m, theta)
        a = order_amplitudes(integrate_fixed(m, y0, RPM, n_settle, n_samples)[0], fs, RPM / 60,
                             ORDERS)
        return jnp.sum(to_db(a))

    theta = params(model)
    n_par = sum(np.size(x) for x in theta)
    fwd = eqx.filter_jit(loss)
    grad = eqx.filter_jit(jax.grad(loss))
    jax.block_until_ready(fwd(theta, model))
    jax.block_until_ready(grad(theta, model))
    t_fwd, _ = timed(lambda: fwd(theta, model))
    t_grad, _ = timed(lambda: grad(theta, model))
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024**2
    print(f"gradient of a spectrum loss w.r.t. {n_par} parameters: {t_grad:.3f} s, forward "
          f"{t_fwd:.3f} s, ratio {t_grad / t_fwd:.2f}; peak RSS of the process {rss:.2f} GB")


if __name__ == "__main__":
    main()
