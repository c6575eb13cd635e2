"""Simulation: static equilibrium, steady-state runs, RPM sweeps and linearisation.

Two integration paths:

* **fixed** (fast): classical RK4 (:func:`rk4_step`, forward- and reverse-mode
  differentiable) stepped inside ``lax.scan`` at ``step_hz``; the accelerometer is evaluated
  every ``output_decimation`` steps inside the loop, so only the signal is stored.
* **adaptive** (reference): ``diffrax.diffeqsolve`` with Dopri8 and a PID controller,
  saving the state at the output instants.

The fixed path is not diffrax's fixed-step RK4, which bench/integrators.py measures at
1.4–2.3× its time on the same problem (:func:`rk4_step`).

Every run starts from the static equilibrium under gravity (optimistix Newton), at
rest, with the forcing ramped in (see :mod:`motorjax.motor`).
"""

from __future__ import annotations

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx
from jax.sharding import NamedSharding, PartitionSpec

from motorjax.bearing.contact import HertzBearing
from motorjax.errors import InputError
from motorjax.motor import N_ROTOR, MotorModel
from motorjax.signal import amplitude_spectrum, to_db


def rk4_step(vector_field, t, y, dt, args):
    """One classical Runge–Kutta step (Kutta 1901):

        k1 = f(t, y),  k2 = f(t + h/2, y + h/2 k1),  k3 = f(t + h/2, y + h/2 k2),
        k4 = f(t + h, y + h k3),  y ← y + h/6 (k1 + 2 k2 + 2 k3 + k4).

    Written out and stepped in ``lax.scan`` rather than run by ``diffrax.diffeqsolve``:
    on the shipped motor's steady state at 10000 RPM, diffrax 0.7's fixed-step RK4
    (the same tableau as an ``AbstractERK``, ``ConstantStepSize``, ``SaveAt(ts)``) took
    1.41× this loop's time for the signal, 2.04× for the updating job's Jacobian
    (``ForwardMode``, ``jax.jacfwd``) and 2.25× for a gradient (its checkpointed
    adjoint), with the same signal to 2e-12 (``python bench/integrators.py``,
    decision 0013).
    """
    k1 = vector_field(t, y, args)
    k2 = vector_field(t + 0.5 * dt, y + 0.5 * dt * k1, args)
    k3 = vector_field(t + 0.5 * dt, y + 0.5 * dt * k2, args)
    k4 = vector_field(t + dt, y + dt * k3, args)
    return y + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


# --------------------------------------------------------------------------- equilibrium

def _rest_residual(q, model: MotorModel):
    """Accelerations at rest (zero velocities, Ω = 0, forcing off) for positions q."""
    y = jnp.concatenate([q, jnp.zeros_like(q)])
    return model.vector_field(0.0, y, {"omega": 0.0})[q.shape[0]:]


def static_equilibrium(model: MotorModel, *, rtol: float = 1e-10, atol: float = 1e-9):
    """State y0 at static equilibrium under gravity (velocities zero).

    Solves M⁻¹(F_bearing + F_gravity + F_suspension) = 0 with optimistix's Newton
    method, starting from the shaft pressed by the clearance plus 2 µm into its bearings
    at each bearing towards its load from two-support statics (the stiff side of the
    Hertz law, where Newton converges monotonically). Newton stops when a step is
    below atol + rtol·|y| (metres, √kg·m) and the acceleration residual changes by less
    than atol [m/s²]; convergence is quadratic, so the last step is far smaller.
    """
    g = model.gravity
    # two-support statics of the rotor give each bearing's load direction; press the
    # shaft by clearance + 2 µm towards it (an overhung flywheel lifts the far bearing)
    z_a, z_b = model.bearing_z[0], model.bearing_z[1]
    z_g = model.rotor.cg_z
    load_b = model.rotor.mass * g * (z_g - z_a) / (z_b - z_a)
    load_a = model.rotor.mass * g - load_b
    sink = _max_clearance(model) + 2e-6
    d_a = -jnp.sign(load_a) * sink
    d_b = -jnp.sign(load_b) * sink
    theta_x = -(d_b - d_a) / (z_b - z_a)
    y_g = d_a + theta_x * (z_a - z_g)
    q_r0 = jnp.array([0.0, y_g, theta_x, 0.0])
    q0 = jnp.concatenate([q_r0, jnp.zeros(model.n_modes)])
    solver = optx.Newton(rtol=rtol, atol=atol)
    sol = optx.root_find(_rest_residual, solver, q0, args=model, max_steps=EQUILIBRIUM_STEPS,
                         throw=False)
    failed = sol.result != optx.RESULTS.successful
    if isinstance(failed, jax.core.Tracer):
        q = eqx.error_if(sol.value, failed, EquilibriumError.MESSAGE)
    elif bool(failed):
        raise EquilibriumError(EquilibriumError.MESSAGE)
    else:
        q = sol.value
    return jnp.concatenate([q, jnp.zeros_like(q)])


EQUILIBRIUM_STEPS = 200


class EquilibriumError(InputError):
    """No static equilibrium: Newton did not converge (raised where the model's values
    are known; under ``jit`` the same check is an ``equinox.error_if``)."""

    MESSAGE = (f"static equilibrium: Newton did not converge in {EQUILIBRIUM_STEPS} steps; "
               "look for a NaN parameter, or bearings that carry no load (clearance and "
               "preload)")


def _max_clearance(model: MotorModel):
    """Largest radial gap g / cos α of the Hertz bearings [m] (≤ 0 when preloaded)."""
    out = jnp.zeros(())
    for b in model.bearings:
        if isinstance(b, HertzBearing):
            alpha, gap = b.effective_angle_and_clearance()
            out = jnp.maximum(out, gap / jnp.cos(alpha))
    return out


# --------------------------------------------------------------------------- integration

def speed_args(rpm):
    """The vector field's ``args`` at ``rpm``: {"omega": Ω = 2π rpm/60 [rad/s]}."""
    return {"omega": jnp.asarray(rpm, dtype=jnp.float64) * (2.0 * jnp.pi / 60.0)}


def integrate_fixed(model: MotorModel, y0, rpm, n_settle_steps: int, n_samples: int,
                    checkpoint_steps: bool = True):
    """RK4 in ``lax.scan``: accelerometer samples (n_samples,) after the settling steps
    ((n_sensors, n_samples) for a model read at every sensor).

    Steps have dt = 1/step_hz; a sample is taken every ``output_decimation`` steps.
    Returns (signal, final state).

    ``checkpoint_steps``: reverse-mode AD keeps only each step's state and recomputes
    the step's RK4 stages on the way back (``jax.checkpoint``; Griewank & Walther,
    Evaluating Derivatives, 2008, Ch. 12), instead of every stage's intermediates for
    all the steps: memory grows with the state, not with the vector field's work.
    The values, forward-mode derivatives and vmapped sweeps are the same either way
    (bench/steady_state.py measures both).
    """
    s = model.settings
    dt = 1.0 / s.step_hz
    args = speed_args(rpm)

    def advance(i, y):
        return rk4_step(model.vector_field, i * dt, y, dt, args)
    if checkpoint_steps:
        advance = jax.checkpoint(advance)

    def step(carry, _):
        i, y = carry
        return (i + 1, advance(i, y)), None

    def sample(carry, _):
        carry, _ = jax.lax.scan(step, carry, None, length=s.output_decimation)
        i, y = carry
        return carry, model.accelerometer(i * dt, y, args)

    carry = (jnp.asarray(0, dtype=jnp.int64), y0)
    if n_settle_steps:
        carry, _ = jax.lax.scan(step, carry, None, length=n_settle_steps)
    carry, signal = jax.lax.scan(sample, carry, None, length=n_samples)
    return jnp.moveaxis(signal, 0, -1), carry[1]      # samples last (after any sensor axis)


def integrate_adaptive(model: MotorModel, y0, rpm, n_settle_steps: int, n_samples: int,
                       *, rtol=1e-9, atol=1e-12, max_steps=2_000_000,
                       solver=None):
    """Reference path: diffeqsolve (Dopri8 + PID controller) saving at the sample times.

    Returns (signal, diffrax Solution) — the solution's ``result`` tells failures.
    """
    dt = 1.0 / model.settings.step_hz
    ts = sample_times(model, n_settle_steps, n_samples)
    args = speed_args(rpm)
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(model.vector_field), solver or diffrax.Dopri8(), 0.0, ts[-1], dt,
        y0, args, saveat=diffrax.SaveAt(ts=ts),
        stepsize_controller=diffrax.PIDController(rtol=rtol, atol=atol, pcoeff=0.0,
                                                  icoeff=1.0),
        max_steps=max_steps, throw=False)
    signal = jax.vmap(lambda t, y: model.accelerometer(t, y, args))(ts, sol.ys)
    return jnp.moveaxis(signal, 0, -1), sol


def sample_times(model: MotorModel, n_settle_steps: int, n_samples: int):
    """Times [s] of the accelerometer samples: every output_decimation steps after settling."""
    s = model.settings
    return (n_settle_steps + s.output_decimation * (1 + jnp.arange(n_samples))) / s.step_hz


def record_lengths(model: MotorModel, settle_s=None, record_s=None) -> tuple[int, int]:
    """(settling steps, recorded samples) for the model's settings or overrides."""
    s = model.settings
    settle = s.settle_s if settle_s is None else settle_s
    record = s.record_s if record_s is None else record_s
    n_settle = int(round(settle * s.step_hz / s.output_decimation)) * s.output_decimation
    return n_settle, int(round(record * s.sample_hz))


class SteadyState(eqx.Module):
    """Result of :func:`steady_state`; SI units, amplitudes peak (see motorjax.signal)."""

    rpm: jax.Array
    time_s: jax.Array
    acceleration: jax.Array       # m/s², accelerometer direction
    freq_hz: jax.Array
    amplitude: jax.Array          # m/s² peak, Hann window
    amplitude_db: jax.Array       # dB re 1 m/s²
    ok: jax.Array                 # False if the run failed (non-finite, solver failure)
    sample_hz: float = eqx.field(static=True)

    @property
    def shaft_hz(self):
        return self.rpm / 60.0


def _check_rpm(rpm):
    r = np.asarray(rpm, dtype=float)
    if not np.all(np.isfinite(r)) or np.any(r <= 0):
        raise InputError(f"rpm must be finite and > 0, got {rpm!r}")


def spectrum_frequencies(model: MotorModel, n_samples: int) -> np.ndarray:
    """The frequencies [Hz] of a steady-state spectrum of ``n_samples`` samples: the FFT
    grid up to the settings' ``band_hz``."""
    s = model.settings
    freq = np.fft.rfftfreq(n_samples, 1.0 / s.sample_hz)
    return freq[:int(np.searchsorted(freq, s.band_hz, side="right"))]


def _finish(model, rpm, signal, ok, n_settle):
    _, amp = amplitude_spectrum(signal, model.settings.sample_hz)
    freq = jnp.asarray(spectrum_frequencies(model, signal.shape[-1]))   # static: also under jit
    keep = freq.shape[0]
    t = sample_times(model, n_settle, signal.shape[-1])
    # one flag per speed: every sample of every sensor finite
    ok = ok & jnp.all(jnp.isfinite(signal).reshape(*jnp.shape(rpm), -1), axis=-1)
    return SteadyState(jnp.asarray(rpm, dtype=jnp.float64), t, signal, freq,
                       amp[..., :keep], to_db(amp[..., :keep]), ok, model.settings.sample_hz)


def steady_state(model: MotorModel, rpm, *, method: str = "fixed", y0=None,
                 settle_s=None, record_s=None, **adaptive_options) -> SteadyState:
    """Steady-state accelerometer signal and its Hann amplitude spectrum at one speed.

    The first ``settle_s`` seconds (default from the config) are discarded, then
    ``record_s`` seconds are recorded at ``step_hz / output_decimation``.
    ``method`` is "fixed" (RK4 in lax.scan) or "adaptive" (Dopri8, PID controller).
    Differentiable with respect to the model's arrays on the fixed path.
    """
    if not isinstance(rpm, jax.core.Tracer):
        _check_rpm(rpm)
    n_settle, n_samples = record_lengths(model, settle_s, record_s)
    if y0 is None:
        y0 = static_equilibrium(model)
    if method == "fixed":
        # one compiled function per model structure and record length: a repeated call
        # with new parameter values or a new speed runs without recompiling
        return _steady_fixed(model, y0, jnp.asarray(rpm, dtype=jnp.float64), n_settle,
                             n_samples)
    if method == "adaptive":
        signal, sol = integrate_adaptive(model, y0, rpm, n_settle, n_samples,
                                         **adaptive_options)
        ok = sol.result == diffrax.RESULTS.successful
        return _finish(model, rpm, signal, ok, n_settle)
    raise InputError(f"unknown method {method!r}; expected 'fixed' or 'adaptive'")


@eqx.filter_jit
def _steady_fixed(model, y0, rpm, n_settle: int, n_samples: int) -> SteadyState:
    """The fixed-step steady state, compiled once per (model structure, lengths)."""
    signal, _ = integrate_fixed(model, y0, rpm, n_settle, n_samples)
    return _finish(model, rpm, signal, jnp.asarray(True), n_settle)


# --------------------------------------------------------------------------- sweeps

class Sweep(eqx.Module):
    """Result of :func:`sweep`: one spectrum per RPM, with a per-RPM ``ok`` flag."""

    rpm: jax.Array
    freq_hz: jax.Array
    amplitude_db: jax.Array       # (n_rpm, n_freq) dB re 1 m/s² peak; (n_rpm, n_sensors, n_freq)
    acceleration: jax.Array       # (n_rpm, n_samples)          for a model read at every sensor
    ok: jax.Array                 # (n_rpm,)

    def failures(self) -> list[float]:
        """RPMs whose run failed (non-finite signal)."""
        return [float(r) for r, ok in zip(np.asarray(self.rpm), np.asarray(self.ok)) if not ok]


@eqx.filter_jit
def _batched_signals(model, y0, rpms, n_settle: int, n_samples: int):
    run = lambda r: integrate_fixed(model, y0, r, n_settle, n_samples)[0]  # noqa: E731
    return jax.vmap(run)(rpms)


def _shard(rpms):
    devices = jax.local_devices()
    n_dev = len(devices)
    pad = (-rpms.shape[0]) % n_dev
    padded = jnp.concatenate([rpms, jnp.full((pad,), rpms[-1])]) if pad else rpms
    if n_dev == 1:
        return padded, pad
    mesh = jax.sharding.Mesh(np.asarray(devices), ("rpm",))
    return jax.device_put(padded, NamedSharding(mesh, PartitionSpec("rpm"))), pad


def sweep(model: MotorModel, rpms, *, chunk_size: int | None = None, progress=None,
          settle_s=None, record_s=None) -> Sweep:
    """Steady-state spectra over RPMs: ``vmap`` over speed, sharded over local devices.

    The batch is split into chunks of ``chunk_size`` (all at once by default); after
    each chunk ``progress(done, total)`` is called. A failed element (non-finite
    signal) is reported in ``Sweep.ok`` / ``Sweep.failures()``, never as silent inf.
    """
    rpms = jnp.atleast_1d(jnp.asarray(rpms, dtype=jnp.float64))
    _check_rpm(rpms)
    n_settle, n_samples = record_lengths(model, settle_s, record_s)
    y0 = static_equilibrium(model)
    total = rpms.shape[0]
    chunk = total if chunk_size is None else max(1, int(chunk_size))
    signals = []
    for start in range(0, total, chunk):
        part = rpms[start:start + chunk]
        batch, pad = _shard(part)
        out = _batched_signals(model, y0, batch, n_settle, n_samples)
        signals.append(np.asarray(out)[: part.shape[0]])
        if progress is not None:
            progress(min(start + chunk, total), total)
    signal = jnp.asarray(np.concatenate(signals))
    res = _finish(model, rpms, signal, jnp.ones(total, dtype=bool), n_settle)
    return Sweep(rpms, res.freq_hz, res.amplitude_db, signal, res.ok)


def campbell(result: Sweep) -> dict[str, np.ndarray]:
    """Campbell arrays as written to campbell.npz: rpm, freq_hz, amplitude_db."""
    return {"rpm": np.asarray(result.rpm), "freq_hz": np.asarray(result.freq_hz),
            "amplitude_db": np.asarray(result.amplitude_db)}


# --------------------------------------------------------------------------- linearisation

class Linearisation(eqx.Module):
    """ẏ ≈ A (y − y0) about the static equilibrium at speed Ω (cage frozen at t = 0)."""

    rpm: jax.Array
    y0: jax.Array
    a: jax.Array
    natural_hz: jax.Array         # damped natural frequencies, ascending (one per pair)
    damping_ratio: jax.Array


def linearize(model: MotorModel, rpm, *, y0=None) -> Linearisation:
    """Jacobian of the vector field at the static equilibrium (``jax.jacfwd``).

    Includes gyroscopic coupling at the given speed; the bearing stiffness is taken at
    the cage position of t = 0 (a frozen-time linearisation of the ball passage).
    """
    if y0 is None:
        y0 = static_equilibrium(model)
    a = _state_jacobian(model, y0, rpm)
    lam = jnp.linalg.eigvals(a)
    lam = lam[jnp.imag(lam) > 0]
    order = jnp.argsort(jnp.imag(lam))
    lam = lam[order]
    return Linearisation(jnp.asarray(rpm, dtype=jnp.float64), y0, a,
                         jnp.imag(lam) / (2 * jnp.pi), -jnp.real(lam) / jnp.abs(lam))


@eqx.filter_jit
def _state_jacobian(model: MotorModel, y0, rpm):
    """∂f/∂y of the vector field at t = 0, compiled once per model structure: run op by
    op, ``jax.jacfwd`` over a 150-mode motor's 320 states took 12× as long."""
    args = speed_args(rpm)
    return jax.jacfwd(lambda y: model.vector_field(0.0, y, args))(y0)


def natural_frequencies_vs_speed(model: MotorModel, rpms) -> tuple[np.ndarray, np.ndarray]:
    """Linear natural frequencies [Hz] (n_rpm, n_modes) at each speed (whirl map).

    One static equilibrium, then the Jacobian at each speed: gyroscopic coupling
    splits each tilting mode into a backward and a forward whirl branch.
    """
    y0 = static_equilibrium(model)
    rows = [np.asarray(linearize(model, r, y0=y0).natural_hz) for r in np.atleast_1d(rpms)]
    return np.atleast_1d(np.asarray(rpms, dtype=float)), np.stack(rows)


def linear_frf(model: MotorModel, lin: Linearisation, freq_hz, force_node: str,
               force_dir: str, response: str = "accelerometer"):
    """Inertance [m/s²/N] of the linearised motor: force on a housing node/direction to
    the accelerometer (its sensing direction). H(ω) = C (iωI − A)⁻¹ B + D."""
    from motorjax.flexbody.modal import DIRECTIONS
    if response != "accelerometer":
        raise InputError("only the accelerometer response is available")
    n = N_ROTOR + model.n_modes
    phi_in = model.housing.shapes[model.housing.node_index(force_node), DIRECTIONS[force_dir]]
    b = jnp.zeros(2 * n).at[n + N_ROTOR:].set(phi_in)
    c_row = model.accelerometer_direction @ model.housing.shapes[model.accelerometer_node]
    sel = jnp.zeros((model.n_modes, 2 * n)).at[:, n + N_ROTOR:].set(jnp.eye(model.n_modes))
    c = c_row @ (sel @ lin.a)
    d = c_row @ (sel @ b)
    w = 2 * jnp.pi * jnp.asarray(freq_hz)
    eye = jnp.eye(2 * n)
    solve = lambda wi: jnp.linalg.solve(1j * wi * eye - lin.a, b)  # noqa: E731
    x = jax.vmap(solve)(w)
    return x @ c + d
