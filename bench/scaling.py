"""Benchmark: how a steady state's cost grows with the housing's mode count and a sweep's
with the number of speeds.

Run:  python bench/scaling.py

The default motor (configs/atlas.toml, its seat compliance and residual flexibility
included) with ``flexbody.n_modes`` = 20, 60 (the default) and 150 elastic modes (150 at the
rig truth's RK4 step, 131072 Hz, which its top mode needs): one
steady state at 10000 RPM (compile, then the best of 3 runs) and the gradient of a
spectrum loss w.r.t. the modal dampings and the EM amplitudes (reverse mode, each RK4
step checkpointed), with each process's peak RSS (one process per mode count). Then
sweeps of 2, 8 and 32 speeds at 60 modes, vmapped and sharded over the cores.
"""

from __future__ import annotations

import dataclasses
import os
import resource
import subprocess
import sys
import time

os.environ.setdefault("XLA_FLAGS", f"--xla_force_host_platform_device_count={os.cpu_count()}")

import equinox as eqx  # noqa: E402
import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

import motorjax as mj  # noqa: E402
from motorjax.signal import order_amplitudes, to_db  # noqa: E402
from motorjax.simulate import integrate_fixed, record_lengths, sweep  # noqa: E402
from timing import best_of  # noqa: E402

RPM = 10000.0


STEP_HZ = {20: 65536.0, 60: 65536.0, 150: 131072.0}   # RK4 stable up to the top mode
# (ω dt < 2.83: 150 modes reach 54 kHz, so the rig's truth steps at 131072 Hz too)


def model_with(n_modes: int):
    cfg = mj.atlas_config()
    cfg = dataclasses.replace(
        cfg, flexbody=dataclasses.replace(cfg.flexbody, n_modes=n_modes),
        simulation=dataclasses.replace(cfg.simulation, step_hz=STEP_HZ[n_modes]))
    return mj.motor_from_config(cfg)


def modes_row(n_modes: int):
    model = model_with(n_modes)
    y0 = mj.static_equilibrium(model)
    n_settle, n_samples = record_lengths(model)
    fs = model.settings.sample_hz
    t0 = time.perf_counter()
    jax.block_until_ready(mj.steady_state(model, RPM, y0=y0).amplitude)
    first = time.perf_counter() - t0
    t_point, _ = best_of(lambda: mj.steady_state(model, RPM, y0=y0).amplitude)

    def loss(theta, m):
        m = eqx.tree_at(lambda x: (x.housing.zeta, x.excitation.amplitudes), m, theta)
        sig = integrate_fixed(m, y0, RPM, n_settle, n_samples)[0]
        return jnp.sum(to_db(order_amplitudes(sig, fs, RPM / 60, np.arange(1, 20))))
    theta = (model.housing.zeta, model.excitation.amplitudes)
    grad = eqx.filter_jit(jax.grad(loss))
    jax.block_until_ready(grad(theta, model))
    t_grad, _ = best_of(lambda: grad(theta, model), repeat=2)
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024**2
    print(f"| {n_modes} | {model.n_modes} | {STEP_HZ[n_modes]:.0f} | {first - t_point:.1f} | "
          f"{t_point:.3f} | "
          f"{t_grad:.2f} | {t_grad / t_point:.1f} | {rss:.2f} |", flush=True)


def main():
    print("| elastic modes asked | modes in the model | RK4 step Hz | compile s | s per point "
          "| gradient s | gradient / point | peak RSS GB |\n|---|---|---|---|---|---|---|---|",
          flush=True)
    for n in (20, 60, 150):
        subprocess.run([sys.executable, __file__, "--modes", str(n)], check=True)
    model = model_with(60)
    print(f"\n| speeds | sweep s (warm) | s per speed |  ({len(jax.local_devices())} XLA "
          "devices)\n|---|---|---|")
    for n in (2, 8, 32):
        rpms = np.linspace(6500.0, 10000.0, n)
        jax.block_until_ready(sweep(model, rpms).amplitude_db)
        t, _ = best_of(lambda: sweep(model, rpms).amplitude_db, repeat=1)
        print(f"| {n} | {t:.2f} | {t / n:.3f} |", flush=True)


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--modes":
        modes_row(int(sys.argv[2]))
    else:
        main()
