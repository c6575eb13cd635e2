"""The virtual test rig: a high-fidelity twin measured through the thesis' acquisition
chain, written as a measurement set (``python -m motorjax.rig``).

The twin is the motor of a *truth* config, usually ``configs/atlas_truth.toml``: the
default motor plus effects the fitted model lacks, at higher fidelity than any fitted
model class. What differs from ``configs/atlas_fit.toml``, and what each difference
alone moves (``python -m motorjax.rig.fidelity``, docs/theory/rig.md): the RK4 step halved
(order lines −0.01 dB); all 150 reduced modes below 55 kHz instead of 60 (+0.15 dB);
per-mode damping scattered log-normally by 20 % (the first modes' ζ up to 8 %,
−0.08 dB); EM amplitudes scattered 3 % per armature (+0.91 dB at 18X, whose excitation
nearly cancels over the 12 armatures); lamination shear +4 % (0.03 % on the first
assembly modes); part densities ±1 % (0.48 %, +0.56 dB); suspension 5.2 Hz instead of
5.0. Both have the seats' residual compliance. Every record has its own random stream
(:func:`stream`), so each regenerates alone. The rig measures it the way the thesis did:
- free-free hammer FRFs (H1, coherence) of KT, KTA, the stator and the welded
  assembly, the accelerometer's mass loading the response point;
- steady-state accelerometer spectra at 10000 RPM (S1, fit) and at other speeds
  (held out), each average at a tacho-jittered speed;
- a run-up, measured as steady-state spectra every 100 RPM from 6500 to 10000 RPM
  (held out). At the thesis' 5 RPM/s the speed changes by < 0.1 % over a 1-s record,
  so each record of the real run-up is a steady state at its speed: the stepped
  equivalent gives the same order-tracked Campbell diagram in ~minutes instead of
  the 700-s sweep.
"""

from __future__ import annotations

import dataclasses
import zlib
from dataclasses import dataclass
from pathlib import Path

import jax.numpy as jnp
import numpy as np

from motorjax.config import MotorConfig
from motorjax.effects import on_structure, part_moduli
from motorjax.assemble import motor_from_config, sensor_direction
from motorjax.errors import InputError
from motorjax.flexbody.housing import hammer_parts, housing_part, load_part, modal_damping
from motorjax.flexbody.nodes import armature_node
from motorjax.io.manifest import MeasurementSet, Record
from motorjax.load import load_config
from motorjax.rig.acquisition import (HammerSettings, RunningSettings, hammer_test,
                                      exponential_window_damping, running_spectrum,
                                      window_time_constant_s)
from motorjax.simulate import sweep

# (part, response node:dir, reference node:dir, role) of the Atlas' hammer tests
HAMMER_TESTS = (
    ("KT", "KT hammer:z", "KT hammer:z", "fit"),
    ("KTA", "KTA hammer:z", "KTA hammer:z", "fit"),
    ("stator", "accelerometer:y", "accelerometer:y", "fit"),
    ("stator", "accelerometer:y", "armature 0:x", "heldout"),
    ("assembly", "accelerometer:y", "accelerometer:y", "fit"),
    ("assembly", "accelerometer:y", "KT hammer:z", "fit"),
    ("assembly", "KTA hammer:z", "KTA hammer:z", "heldout"),
)


@dataclass(frozen=True)
class RigSettings:
    hammer: HammerSettings | None = None   # None: for the config's [measurement] frf_band_hz
    running: RunningSettings = RunningSettings()
    averages: int = 4                  # running spectra
    tacho_jitter_rpm: float = 3.0      # 1σ speed scatter between averages
    hammer_tests: tuple | None = None  # None: the config's (:func:`hammer_tests`)
    s1_rpm: float | None = None        # None: the config's [measurement] rpm
    other_rpm: tuple | None = None     # None: its heldout_rpm
    runup_rpm: tuple | None = None     # None: its run-up speeds
    fit_rpm: tuple = ()                # speeds of other_rpm whose spectra get role fit too
    # truth mechanisms (motorjax.truths): each one's apply(motor) -> motor, in order, on the
    # running twin built from the config; a fault made otherwise than the config can say
    mechanisms: tuple = ()

    def __post_init__(self):
        if self.other_rpm is None:
            return
        stray = [r for r in self.fit_rpm if r not in self.other_rpm]
        if stray:
            raise InputError(f"rig settings: fit_rpm {stray} are not measured; expected "
                             f"speeds among other_rpm {list(self.other_rpm)}")

    def for_config(self, cfg) -> "RigSettings":
        """These settings with the speeds and the hammer not given taken from
        ``cfg.measurement`` (:func:`hammer_for_band`)."""
        op = cfg.measurement
        return dataclasses.replace(
            self, hammer=hammer_for_band(op.frf_band_hz) if self.hammer is None else self.hammer,
            s1_rpm=op.rpm if self.s1_rpm is None else self.s1_rpm,
            other_rpm=op.heldout_rpm if self.other_rpm is None else self.other_rpm,
            runup_rpm=op.runup_speeds if self.runup_rpm is None else self.runup_rpm)


def hammer_for_band(band_hz: float) -> HammerSettings:
    """The hammer test of a band: the thesis' (0–3200 Hz, 8192 Hz sampling, a 0.25-ms
    metal-tip pulse) scaled to ``band_hz``: sampling and the pulse's bandwidth (its
    spectrum's first zero at 1.5/τ_pulse) in proportion, record length and windows
    alike, so that the force spectrum over the band has the same shape."""
    base = HammerSettings()
    k = band_hz / base.band_hz
    return dataclasses.replace(base, band_hz=band_hz, sample_hz=base.sample_hz * k,
                               pulse_s=base.pulse_s / k)


def sensor_axis(cfg, sensor, position) -> str:
    """The global axis (x, y or z) a sensor measures along at its node ``position``: the
    rig writes global directions, so a radial or tangential sensor must lie along one."""
    d = sensor_direction(sensor.direction, position)
    axis = int(np.argmax(np.abs(d)))
    if abs(d[axis] - 1.0) > 1e-12:
        raise InputError(f"{cfg.source}: sensors {sensor.name!r}: direction "
                         f"{sensor.direction!r} at the node's angle is {np.round(d, 6).tolist()}; "
                         f"the rig measures along +x, +y or +z: place the sensor where its "
                         f"direction is one, or give the axis")
    return "xyz"[axis]


def sensor_channel(cfg, name: str) -> tuple[int, tuple, str]:
    """(UFF node number, position [m], global axis) of the config's sensor ``name``, in
    the numbering of the rig's sets: the housing's nodes in order, from 1."""
    sensors = {s.name: s for s in cfg.sensors}
    if name not in sensors:
        raise InputError(f"{cfg.source}: no sensor {name!r}; the config's [[sensors]]: "
                         f"{list(sensors)}")
    names = list(motor_from_config(cfg).housing.node_names)
    position = _housing_positions(cfg)[names.index(name)]
    return (names.index(name) + 1, tuple(float(v) for v in position),
            sensor_axis(cfg, sensors[name], position))


def hammer_tests(cfg, positions: dict) -> tuple:
    """The hammer tests of ``cfg``'s structures: the Atlas' thesis campaign
    (:data:`HAMMER_TESTS`), or for a mesh housing, with its sensors s_0, s_1, …: each
    sensor's driving point (fit), the cross FRF s_1 / s_0 (fit) and s_0 / armature 0
    along x (held out: a path the fit does not see). ``positions``: node → (3,) [m]."""
    if not cfg.is_mesh:
        return HAMMER_TESTS
    part = cfg.housing.part.name
    dofs = [f"{s.name}:{sensor_axis(cfg, s, positions[s.name])}" for s in cfg.sensors]
    tests = [(part, d, d, "fit") for d in dofs]
    if len(dofs) > 1:
        tests.append((part, dofs[1], dofs[0], "fit"))
    tests.append((part, dofs[0], f"{armature_node(0)}:x", "heldout"))
    return tuple(tests)


def channel_id(cfg, kind: str, rpm: float, sensor: str) -> str:
    """A running record's id: ``<kind>/<rpm>``, and ``/<sensor>`` on a motor with
    several sensors."""
    base = f"{kind}/{rpm:.0f}"
    return base if len(cfg.sensors) == 1 else f"{base}/{sensor}"


def _split(text: str) -> tuple[str, str]:
    node, _, direction = text.rpartition(":")
    return node, direction


def part_body(cfg, part: str, response_node: str):
    """The twin's free-free ModalBody of a part: FE at the config's moduli, all the
    reduced model's modes (no truncation), with the
    config's effects that act on a lone structure (joint compliance in the assembly,
    lamination damping where there are armatures, the sensor mass at the response)."""
    reduced, body, e, rho = load_part(cfg, part)
    e = part_moduli(cfg.effects, body.materials, e)
    n = body.stiffness.shape[1] - 6          # every mode of the reduced model: no truncation
    mb = body.modal_body(e, rho, modal_damping(cfg.flexbody, n, part), n_modes=n,
                         suspension_hz=cfg.housing.suspension_hz,
                         suspension_zeta=cfg.housing.suspension_damping_ratio)
    return on_structure(mb, cfg.effects, response_node)


def mean_damping(cfg, parts=None, below_hz: float = 3200.0) -> float:
    """What one fitted ζ stands for against a truth with scattered damping: the mean of
    the truth's ζ_i over the modes the FRF fit sees, the ``parts``' (default: the
    hammer-tested ones) elastic modes below ``below_hz`` (the FRF band)."""
    zeta = []
    for part in parts or hammer_parts(cfg):
        _, body, e, rho = load_part(cfg, part)
        n = body.stiffness.shape[1] - 6
        f = np.asarray(body.natural_frequencies_hz(e, rho, n))
        zeta.append(np.asarray(modal_damping(cfg.flexbody, n, part))[f < below_hz])
    return float(np.mean(np.concatenate(zeta)))


def _housing_positions(cfg) -> np.ndarray:
    return np.asarray(load_part(cfg, housing_part(cfg))[0].node_positions)


def stream(seed: int, name: str) -> np.random.Generator:
    """The random stream of one record (or one group of averages): seeded by the rig's
    seed and the record's name, so that any record can be regenerated alone."""
    return np.random.default_rng([seed, zlib.crc32(name.encode())])


def hammer_record(cfg, part: str, resp: str, ref: str, role: str, seed: int,
                  s: HammerSettings = HammerSettings()) -> tuple[Record, Record]:
    """(FRF record, coherence record) of one hammer test of the truth ``cfg``."""
    a, b = _split(resp), _split(ref)
    body = part_body(cfg, part, a[0])
    inertance = lambda f: body.frf(2 * np.pi * jnp.asarray(f), a[0], a[1], b[0], b[1],  # noqa: E731
                                   kind="inertance")
    rid = f"{part}/{resp}/{ref}"
    f, h1, coh = hammer_test(inertance, stream(seed, f"frf/{rid}"), s)
    return (Record(f"frf/{rid}", "frf", part, a, b, None, role, f, h1),
            Record(f"coherence/{rid}", "coherence", part, a, b, None, role, f, coh))


def jittered_speeds(rpm: float, seed: int, settings: "RigSettings") -> np.ndarray:
    """The speeds of the averages of the spectrum at ``rpm`` (tacho jitter, 1σ)."""
    rng = stream(seed, f"tacho/{rpm:.0f}")
    return rpm + settings.tacho_jitter_rpm * rng.standard_normal(settings.averages)


def running_records(cfg, rpm: float, signals, sim_hz: float, seed: int,
                    settings: "RigSettings", resp: tuple[str, str]) -> list[Record]:
    """The spectrum record at ``rpm`` of sensor ``resp`` (node, axis) from the twin's
    signals of its averages (and at the fit speed, the analyser's time record of the
    first average)."""
    role = "fit" if rpm == settings.s1_rpm or rpm in settings.fit_rpm else "heldout"
    rid = channel_id(cfg, "spectrum", rpm, resp[0])
    f, amp = running_spectrum(signals, sim_hz, stream(seed, rid), settings.running)
    out = [Record(rid, "spectrum", "motor", resp, None, rpm, role, f, amp)]
    if rpm == settings.s1_rpm:
        tid = channel_id(cfg, "time", rpm, resp[0])
        t_sig = _analyser_time(signals[0], sim_hz, stream(seed, tid), settings.running)
        out.append(Record(tid, "time", "motor", resp, None, rpm, "fit",
                          np.arange(t_sig.size) / settings.running.analyser_hz, t_sig))
    return out


def measure(truth_config, *, seed: int = 0, settings: RigSettings = RigSettings(),
            progress=print) -> tuple[MeasurementSet, dict]:
    """Run the rig on a truth config (a path or a MotorConfig): (measurement set, run-up
    Campbell arrays).

    Every record draws from its own stream (:func:`stream`), so a record regenerated
    alone with the same seed is identical to the one in the set."""
    cfg = truth_config if isinstance(truth_config, MotorConfig) else load_config(truth_config)
    settings = settings.for_config(cfg)
    model = motor_from_config(cfg)
    for mechanism in settings.mechanisms:
        model = mechanism.apply(model)
    records = []
    names = model.housing.node_names
    positions = _housing_positions(cfg)
    where = dict(zip(names, positions))
    tests = settings.hammer_tests if settings.hammer_tests is not None else \
        hammer_tests(cfg, where)
    for part, resp, ref, role in tests:
        records.extend(hammer_record(cfg, part, resp, ref, role, seed, settings.hammer))
        progress(f"hammer test {part} {resp} / {ref}: {settings.hammer.averages} averages")
    node_xyz = {nm: (i + 1, tuple(float(v) for v in positions[i])) for i, nm in enumerate(names)}

    speeds = [settings.s1_rpm, *settings.other_rpm]
    n_avg = settings.averages
    rpms = np.concatenate([*(jittered_speeds(r, seed, settings) for r in speeds),
                           np.asarray(settings.runup_rpm)])
    done = lambda k, total: progress(f"running twin: {k}/{total} speeds")  # noqa: E731
    several = len(cfg.sensors) > 1          # then one integration reads every sensor
    result = sweep(model.with_channel(None) if several else model, rpms, chunk_size=12,
                   progress=done)
    bad = result.failures()
    if bad:
        raise RuntimeError(f"the twin failed at {bad} RPM; no data written")
    channels = np.asarray(result.acceleration)
    channels = channels if several else channels[:, None]       # (n_rpm, n_sensors, n_samples)
    sim_hz = model.settings.sample_hz
    responses = [(s.name, sensor_axis(cfg, s, where[s.name])) for s in cfg.sensors]
    for k_sensor, resp_k in enumerate(responses):
        for k, rpm in enumerate(speeds):
            records.extend(running_records(cfg, rpm, channels[k * n_avg:(k + 1) * n_avg, k_sensor],
                                           sim_hz, seed, settings, resp_k))
    acc, resp = channels[:, 0], responses[0]     # the run-up (Campbell diagram): the first's
    runup = []
    for j, rpm in enumerate(settings.runup_rpm):
        f, amp = running_spectrum(acc[len(speeds) * n_avg + j][None], sim_hz,
                                  stream(seed, f"runup/{rpm:.0f}"), settings.running)
        runup.append(amp)
        records.append(Record(f"runup/{rpm:.0f}", "runup", "motor", resp, None, rpm,
                              "heldout", f, amp))
    source = truth_config if not isinstance(truth_config, MotorConfig) else \
        f"<a MotorConfig from {truth_config.source}>"
    description = _description(cfg, source, seed, settings)
    mset = MeasurementSet(f"{rig_name(cfg)}_rig", tuple(records), node_xyz, True, description,
                          window_time_constant_s(settings.hammer))
    campbell = {"rpm": np.asarray(settings.runup_rpm),
                "freq_hz": records[-1].x if runup else np.zeros(0),
                "amplitude_db": 20 * np.log10(np.maximum(np.stack(runup), 1e-12))
                if runup else np.zeros((0, 0))}
    return mset, campbell


def rig_name(cfg) -> str:
    """The measurement set's name stem: ``atlas`` for the built-in housing, else the truth
    config's file name without ``_truth`` (``cwru_truth.toml``: ``cwru``)."""
    return Path(cfg.source).stem.removesuffix("_truth") if cfg.is_mesh else "atlas"


def _analyser_time(signal, sim_hz, rng, s: RunningSettings) -> np.ndarray:
    import scipy.signal

    factor = int(round(sim_hz / s.analyser_hz))
    x = scipy.signal.decimate(signal, factor, ftype="fir") if factor > 1 else signal
    return x + s.sensor_noise_m_s2 * rng.standard_normal(x.shape)


def _mechanisms(s: RigSettings) -> str:
    """The description's sentence on the running twin's truth mechanisms, if any."""
    if not s.mechanisms:
        return ""
    return " Running twin's truth mechanisms: " + "; ".join(
        " ".join(repr(m).split()) for m in s.mechanisms) + "."


def _description(cfg, path, seed, s: RigSettings) -> str:
    eff = ", ".join(f"{k} {' '.join(repr(v).split())}" for k, v in cfg.effects.items()) or "none"
    zeta = exponential_window_damping(1000.0, s.hammer)
    return (f"SYNTHETIC: made by python -m motorjax.rig {path} --seed {seed}. Truth: "
            f"{cfg.flexbody.n_modes} housing modes, step {cfg.simulation.step_hz:.0f} Hz, "
            f"effects: {eff}.{_mechanisms(s)} Hammer: {s.hammer.averages} averages, H1, exponential window "
            f"(adds damping {zeta:.1e} at 1 kHz). Running: {s.averages} averages with "
            f"{s.tacho_jitter_rpm} RPM tacho jitter, Hann, peak amplitude, sensor noise "
            f"{s.running.sensor_noise_m_s2} m/s^2.")
