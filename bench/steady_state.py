"""Benchmark: one steady-state point at 10000 RPM (1 s record after settling, 0–3200 Hz).

Run:  python bench/steady_state.py   (needs the bench extra: pip install -e '.[bench]')

Reports, in one process: JAX fixed-path compile time and seconds per point; the same
equations in a Numba fixed-step RK4 loop; a 71-point vmapped/sharded sweep
(6500–10000 step 50) against the same 71 speeds run by Numba with ``prange`` on as many
threads as XLA has devices (one per core), and against the user's command for the same
speeds, ``python -m motorjax.sweep configs/atlas.toml --rpm 6500:10000:50``, timed as a
process; scipy solve_ivp at matched spectral accuracy, with the JAX right-hand side and
with the Numba one (Python calls into each). Then the gradient of a spectrum loss
w.r.t. the running parameters against the forward time, with the peak resident memory:
each variant in its own process, ``REPEATS`` times, and the spread of the ratio over
those runs. Threads: XLA one device per core (XLA_FLAGS), Numba ``set_num_threads`` to
the same count, both printed.

The model is the shipped default motor, as the user runs it: its housing's residual
flexibility puts the seats' static compliance in series with the contacts and adds the
EM forces' share of the left-out modes to the output (``MotorModel.bearing_forces``,
``MotorModel.accelerometer``), and the Numba loop has the same equations
(``numba_motor``).
"""

import os

os.environ.setdefault("XLA_FLAGS", f"--xla_force_host_platform_device_count={os.cpu_count()}")

import json  # noqa: E402
import resource  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

import equinox as eqx  # noqa: E402
import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numba  # noqa: E402
import numpy as np  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

sys.path.insert(0, os.path.dirname(__file__))
import motorjax as mj  # noqa: E402
import numba_motor  # noqa: E402
from timing import best_of  # noqa: E402
from motorjax.signal import order_amplitudes, to_db  # noqa: E402
from motorjax.simulate import integrate_fixed, record_lengths, sample_times, speed_args, \
    sweep  # noqa: E402

RPM = 10000.0
ORDERS = np.arange(1, 20)


def order_db(sig, fs, rpm=RPM):
    return np.asarray(to_db(order_amplitudes(jnp.asarray(sig), fs, rpm / 60, ORDERS)))


REPEATS = 3          # processes per gradient variant


def bench_model():
    """The shipped default motor (module docstring)."""
    return mj.atlas_example()


def main():
    model = bench_model()
    s = model.settings
    y0 = mj.static_equilibrium(model)
    n_settle, n_samples = record_lengths(model)
    fs = s.sample_hz
    run = eqx.filter_jit(lambda m, r: integrate_fixed(m, y0, r, n_settle, n_samples)[0])
    t0 = time.perf_counter()
    jax.block_until_ready(run(model, RPM))
    t_first = time.perf_counter() - t0
    t_jax, sig = best_of(lambda: run(model, RPM))
    print(f"JAX fixed path: first call {t_first:.2f} s, compile ≈ {t_first - t_jax:.2f} s, "
          f"{t_jax:.3f} s per point ({s.settle_s + s.record_s:.2f} s simulated, "
          f"{n_settle + n_samples * s.output_decimation} RK4 steps)")

    p = numba_motor.pack(model)
    dt = 1 / s.step_hz
    numba_motor.run(p, y0, RPM, dt, 10, 4, s.output_decimation)  # compile
    t_nb, nb_sig = best_of(lambda: numba_motor.run(p, y0, RPM, dt, n_settle, n_samples,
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
    numba.set_num_threads(n_dev)
    numba_motor.sweep(p, y0, rpms[:n_dev], dt, 10, 4, s.output_decimation)      # compile
    t_nb_sweep, nb_sw = best_of(lambda: numba_motor.sweep(p, y0, rpms, dt, n_settle, n_samples,
                                                        s.output_decimation), repeat=1)
    diff_sw = max(np.max(np.abs(order_db(nb_sw[i], fs, r) - order_db(
        np.asarray(sw.acceleration[i]), fs, r))) for i, r in enumerate(rpms))
    print(f"71-point sweep on {n_dev} XLA devices: {t_sweep:.2f} s (first call "
          f"{t_sweep_first:.2f} s); Numba prange over the 71 speeds on "
          f"{numba.get_num_threads()} threads, run: {t_nb_sweep:.2f} s (orders differ by "
          f"{diff_sw:.2e} dB); JAX/Numba = {t_sweep / t_nb_sweep:.2f}; "
          f"all ok: {bool(np.all(np.asarray(sw.ok)))}")
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "motorjax.sweep", "configs/atlas.toml", "--rpm",
                        "6500:10000:50", "--out", tmp], check=True, capture_output=True)
        t_cli = time.perf_counter() - t0
        cli = np.load(os.path.join(tmp, "campbell.npz"))
        same = float(np.max(np.abs(cli["amplitude_db"] - np.asarray(sw.amplitude_db))))
    print(f"the same sweep as the user's command (python -m motorjax.sweep configs/atlas.toml "
          f"--rpm 6500:10000:50), a process: {t_cli:.2f} s wall against {t_sweep_first:.2f} s "
          f"in process with compilation ({t_sweep:.2f} s without); spectra differ by "
          f"{same:.2e} dB")

    # scipy at matched spectral accuracy: loosest DOP853 rtol whose orders agree with the
    # JAX fast path within 0.1 dB (the accuracy the fast path is tested to)
    ts = np.asarray(sample_times(model, n_settle, n_samples))
    args = speed_args(RPM)
    vf = jax.jit(lambda t, y: model.vector_field(t, y, args))
    acc = jax.jit(jax.vmap(lambda t, y: model.accelerometer(t, y, args)))
    vf(0.0, y0)
    rhs = {"JAX right-hand side": lambda t, y: np.asarray(vf(t, y)),
           "Numba right-hand side": numba_motor.vector_field(p, RPM, np.size(y0))}
    rhs["Numba right-hand side"](0.0, np.asarray(y0))                             # compile
    for name, f in rhs.items():
        for rtol in (1e-6, 1e-8):
            t0 = time.perf_counter()
            sol = solve_ivp(f, (0.0, ts[-1]), np.asarray(y0), method="DOP853", t_eval=ts,
                            rtol=rtol, atol=rtol * 1e-4)
            t_ivp = time.perf_counter() - t0
            sp = np.asarray(acc(jnp.asarray(ts), jnp.asarray(sol.y.T)))
            d = np.max(np.abs(order_db(sp, fs) - order_db(sig, fs)))
            print(f"scipy solve_ivp DOP853, {name}, rtol={rtol:g}: {t_ivp:.1f} s "
                  f"({sol.nfev} evaluations), max order difference to JAX {d:.3f} dB; "
                  f"solve_ivp/JAX = {t_ivp / t_jax:.0f}")
            if d < 0.1:
                break

    # the gradient variants, each in a fresh process (the peak RSS is the process's),
    # REPEATS times: the spread of the ratio is the machine's
    for variant in GRADIENTS:
        runs = []
        for _ in range(REPEATS):
            out = subprocess.run([sys.executable, __file__, "--gradient", variant], check=True,
                                 capture_output=True, text=True).stdout.strip().splitlines()
            print(out[0], flush=True)
            runs.append(json.loads(out[-1]))
        ratio = sorted(r["ratio"] for r in runs)
        print(f"{variant}: gradient / forward over {REPEATS} processes: min {ratio[0]:.2f}, "
              f"median {ratio[len(ratio) // 2]:.2f}, max {ratio[-1]:.2f}; peak RSS "
              f"{max(r['peak_rss_gb'] for r in runs):.2f} GB", flush=True)


GRADIENTS = ("checkpointed", "previous", "forward")


def gradient(variant: str):
    """The gradient of a spectrum loss w.r.t. the running parameters (unbalance, phase,
    5 EM amplitudes, the modal dampings, the clearance), against the forward pass, and
    the peak RSS: ``checkpointed`` (reverse, each RK4 step checkpointed), ``previous``
    (reverse, no checkpoint: the version before), ``forward`` (jacfwd)."""
    model = bench_model()
    s = model.settings
    y0 = mj.static_equilibrium(model)
    n_settle, n_samples = record_lengths(model)
    fs = s.sample_hz

    def params(m):
        return (m.rotor.unbalance_mass, m.rotor.unbalance_phase, m.excitation.amplitudes,
                m.housing.zeta, m.bearings[0].clearance)

    def loss(theta, m, checkpoint_steps=True):
        m = eqx.tree_at(params, m, theta)
        a = order_amplitudes(integrate_fixed(m, y0, RPM, n_settle, n_samples,
                                             checkpoint_steps)[0], fs, RPM / 60, ORDERS)
        return jnp.sum(to_db(a))

    theta = params(model)
    n_par = sum(np.size(x) for x in theta)
    fwd = eqx.filter_jit(loss)
    jax.block_until_ready(fwd(theta, model))
    t_fwd, _ = best_of(lambda: fwd(theta, model))
    rss_fwd = peak_rss_gb()
    g = {"checkpointed": jax.grad(loss),
         "previous": jax.grad(lambda th, m: loss(th, m, False)),
         "forward": jax.jacfwd(loss)}[variant]
    f = eqx.filter_jit(g)
    jax.block_until_ready(f(theta, model))
    t_grad, out = best_of(lambda: f(theta, model))
    flat = np.concatenate([np.ravel(x) for x in jax.tree_util.tree_leaves(out)])
    print(f"gradient w.r.t. {n_par} parameters, {variant}: {t_grad:.3f} s, forward "
          f"{t_fwd:.3f} s, ratio {t_grad / t_fwd:.2f}; peak RSS {peak_rss_gb():.2f} GB "
          f"(after the forward pass alone {rss_fwd:.2f} GB); |grad| {np.linalg.norm(flat):.6e}",
          flush=True)
    print(json.dumps({"gradient_s": t_grad, "forward_s": t_fwd, "ratio": t_grad / t_fwd,
                      "peak_rss_gb": peak_rss_gb()}), flush=True)


def peak_rss_gb() -> float:
    """The process's peak resident memory so far [GB] (Linux ru_maxrss is in kB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024**2


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--gradient":
        gradient(sys.argv[2])
    else:
        main()
