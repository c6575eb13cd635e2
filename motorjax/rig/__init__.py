"""The virtual test rig: a high-fidelity twin measured through the thesis' acquisition
chain, written as a measurement set (``python -m motorjax.rig``).

The twin is the motor of a *truth* config, usually ``configs/atlas_truth.toml``: the
default motor plus effects the fitted model lacks, at higher fidelity than any fitted
model class. What differs from ``configs/atlas_fit.toml``, and what each difference
alone moves (``python -m motorjax.rig.fidelity``, docs/rig.md): the RK4 step halved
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

import zlib
from dataclasses import dataclass

import jax.numpy as jnp
import numpy as np

from motorjax.config import MotorConfig
from motorjax.effects import on_structure, part_moduli
from motorjax.assemble import motor_from_config
from motorjax.errors import InputError
from motorjax.flexbody.housing import load_part, modal_damping
from motorjax.io import HAMMER_PARTS
from motorjax.io.manifest import MeasurementSet, Record
from motorjax.load import load_config
from motorjax.rig.acquisition import (HammerSettings, RunningSettings, hammer_test,
                                      exponential_window_damping, running_spectrum,
                                      window_time_constant_s)
from motorjax.simulate import sweep

# (part, response node:dir, reference node:dir, role) of the hammer tests
HAMMER_TESTS = (
    ("KT", "KT hammer:z", "KT hammer:z", "fit"),
    ("KTA", "KTA hammer:z", "KTA hammer:z", "fit"),
    ("stator", "accelerometer:y", "accelerometer:y", "fit"),
    ("stator", "accelerometer:y", "armature 0:x", "heldout"),
    ("assembly", "accelerometer:y", "accelerometer:y", "fit"),
    ("assembly", "accelerometer:y", "KT hammer:z", "fit"),
    ("assembly", "KTA hammer:z", "KTA hammer:z", "heldout"),
)
S1_RPM = 10000.0
OTHER_RPM = (7000.0, 8500.0)           # held out (unless in RigSettings.fit_rpm)
RUNUP_RPM = tuple(float(r) for r in range(6500, 10001, 100))


@dataclass(frozen=True)
class RigSettings:
    hammer: HammerSettings = HammerSettings()
    running: RunningSettings = RunningSettings()
    averages: int = 4                  # running spectra
    tacho_jitter_rpm: float = 3.0      # 1σ speed scatter between averages
    hammer_tests: tuple = HAMMER_TESTS
    s1_rpm: float = S1_RPM
    other_rpm: tuple = OTHER_RPM
    runup_rpm: tuple = RUNUP_RPM
    fit_rpm: tuple = ()                # speeds of other_rpm whose spectra get role fit too

    def __post_init__(self):
        stray = [r for r in self.fit_rpm if r not in self.other_rpm]
        if stray:
            raise InputError(f"rig settings: fit_rpm {stray} are not measured; expected "
                             f"speeds among other_rpm {list(self.other_rpm)}")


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


def mean_damping(cfg, parts=HAMMER_PARTS, below_hz: float = 3200.0) -> float:
    """What one fitted ζ stands for against a truth with scattered damping: the mean of
    the truth's ζ_i over the modes the FRF fit sees, the ``parts``' elastic modes below
    ``below_hz`` (the FRF band)."""
    zeta = []
    for part in parts:
        _, body, e, rho = load_part(cfg, part)
        n = body.stiffness.shape[1] - 6
        f = np.asarray(body.natural_frequencies_hz(e, rho, n))
        zeta.append(np.asarray(modal_damping(cfg.flexbody, n, part))[f < below_hz])
    return float(np.mean(np.concatenate(zeta)))


def _housing_positions(cfg) -> np.ndarray:
    return np.asarray(load_part(cfg, "housing")[0].node_positions)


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
                    settings: "RigSettings") -> list[Record]:
    """The spectrum record at ``rpm`` from the twin's signals of its averages (and at
    the fit speed, the analyser's time record of the first average)."""
    resp = ("accelerometer", _accelerometer_dir(cfg))
    role = "fit" if rpm == settings.s1_rpm or rpm in settings.fit_rpm else "heldout"
    f, amp = running_spectrum(signals, sim_hz, stream(seed, f"spectrum/{rpm:.0f}"),
                              settings.running)
    out = [Record(f"spectrum/{rpm:.0f}", "spectrum", "motor", resp, None, rpm, role, f, amp)]
    if rpm == settings.s1_rpm:
        t_sig = _analyser_time(signals[0], sim_hz, stream(seed, f"time/{rpm:.0f}"),
                               settings.running)
        out.append(Record(f"time/{rpm:.0f}", "time", "motor", resp, None, rpm, "fit",
                          np.arange(t_sig.size) / settings.running.analyser_hz, t_sig))
    return out


def measure(truth_config, *, seed: int = 0, settings: RigSettings = RigSettings(),
            progress=print) -> tuple[MeasurementSet, dict]:
    """Run the rig on a truth config (a path or a MotorConfig): (measurement set, run-up
    Campbell arrays).

    Every record draws from its own stream (:func:`stream`), so a record regenerated
    alone with the same seed is identical to the one in the set."""
    cfg = truth_config if isinstance(truth_config, MotorConfig) else load_config(truth_config)
    model = motor_from_config(cfg)
    records = []
    names = model.housing.node_names
    positions = _housing_positions(cfg)
    for part, resp, ref, role in settings.hammer_tests:
        records.extend(hammer_record(cfg, part, resp, ref, role, seed, settings.hammer))
        progress(f"hammer test {part} {resp} / {ref}: {settings.hammer.averages} averages")
    node_xyz = {nm: (i + 1, tuple(float(v) for v in positions[i])) for i, nm in enumerate(names)}

    speeds = [settings.s1_rpm, *settings.other_rpm]
    n_avg = settings.averages
    rpms = np.concatenate([*(jittered_speeds(r, seed, settings) for r in speeds),
                           np.asarray(settings.runup_rpm)])
    done = lambda k, total: progress(f"running twin: {k}/{total} speeds")  # noqa: E731
    result = sweep(model, rpms, chunk_size=12, progress=done)
    bad = result.failures()
    if bad:
        raise RuntimeError(f"the twin failed at {bad} RPM; no data written")
    acc = np.asarray(result.acceleration)
    sim_hz = model.settings.sample_hz
    for k, rpm in enumerate(speeds):
        records.extend(running_records(cfg, rpm, acc[k * n_avg:(k + 1) * n_avg], sim_hz, seed,
                                       settings))
    resp = ("accelerometer", _accelerometer_dir(cfg))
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
    mset = MeasurementSet("atlas_rig", tuple(records), node_xyz, True, description,
                          window_time_constant_s(settings.hammer))
    campbell = {"rpm": np.asarray(settings.runup_rpm),
                "freq_hz": records[-1].x if runup else np.zeros(0),
                "amplitude_db": 20 * np.log10(np.maximum(np.stack(runup), 1e-12))
                if runup else np.zeros((0, 0))}
    return mset, campbell


def _accelerometer_dir(cfg) -> str:
    """The FE accelerometer sits on top (y); the radial direction there is y."""
    if cfg.housing.accelerometer_direction not in ("radial", "y"):
        raise InputError(f"{cfg.source}: the rig's accelerometer measures radially (y); "
                         f"housing.accelerometer_direction = "
                         f"{cfg.housing.accelerometer_direction!r}")
    return "y"


def _analyser_time(signal, sim_hz, rng, s: RunningSettings) -> np.ndarray:
    import scipy.signal

    factor = int(round(sim_hz / s.analyser_hz))
    x = scipy.signal.decimate(signal, factor, ftype="fir") if factor > 1 else signal
    return x + s.sensor_noise_m_s2 * rng.standard_normal(x.shape)


def _description(cfg, path, seed, s: RigSettings) -> str:
    eff = ", ".join(f"{k} {' '.join(repr(v).split())}" for k, v in cfg.effects.items()) or "none"
    zeta = exponential_window_damping(1000.0, s.hammer)
    return (f"SYNTHETIC: made by python -m motorjax.rig {path} --seed {seed}. Truth: "
            f"{cfg.flexbody.n_modes} housing modes, step {cfg.simulation.step_hz:.0f} Hz, "
            f"effects: {eff}. Hammer: {s.hammer.averages} averages, H1, exponential window "
            f"(adds damping {zeta:.1e} at 1 kHz). Running: {s.averages} averages with "
            f"{s.tacho_jitter_rpm} RPM tacho jitter, Hann, peak amplitude, sensor noise "
            f"{s.running.sensor_noise_m_s2} m/s^2.")
