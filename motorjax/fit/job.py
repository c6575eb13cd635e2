"""The updating job: components → assembly → running motor, each by gradients.

Stages run in the thesis' order (Sections 4.2–4.4, 5.2), each a Levenberg–Marquardt
fit (:mod:`motorjax.fit.optimise`) of the free parameters it can see:

==========  =====================================  ====================================
stage       data (role ``fit``)                    parameters (those that are free)
==========  =====================================  ====================================
components  hammer FRFs of KT, KTA, stator         moduli, modal damping; sensor_mass
assembly    hammer FRFs of the assembly            modal damping; joint_compliance,
                                                   lamination_damping
running     10000 RPM spectrum (S1)                unbalance, EM amplitudes, clearance;
                                                   the other effects
==========  =====================================  ====================================

(an effect's parameters, "EFFECT.FIELD", are free only if the config switches it on;
the lamination loss factor waits for the assembly, whose cross FRF KT hammer:z →
accelerometer:y excites the stator's axial modes: the stator's own in-plane FRFs barely
see it and would let it drift to a bound).

After each stage the values carry over. The Gauss–Newton covariance of a stage,
C_u = s² (JᵀJ)⁻¹ with s² = ‖r‖²/(m − n), is mapped to the physical parameters and
gives their standard deviations and correlations; |ρ| > 0.95 marks parameters the
data cannot separate.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from motorjax.cli import atomic_write_bytes
from motorjax.effects import NAMES, STRUCTURAL
from motorjax.excitation import AMPLITUDE_KEYS
from motorjax.fit.features import (frf_rms_db, frf_standardised_residuals, measured_spacing_hz,
                                   model_spacing_hz, noise_floor_power, spectrum_features)
from motorjax.fit.model import FitModel
from motorjax.fit.optimise import LMState, levenberg_marquardt
from motorjax.fit.settings import FitSettings
from motorjax.io import COHERENCE, FIT, FRF, HAMMER_PARTS, MOTOR, ROLES, SPECTRUM
from motorjax.parameters import MODULI, PARAMETERS, effect_of, parameter_table
from motorjax.simulate import record_lengths, static_equilibrium, steady_state


@dataclass(frozen=True)
class Stage:
    """One stage of the job: the model parameters and the effects whose parameters it
    may fit, and the parts whose records it sees ("motor": the running spectrum)."""

    name: str
    parameters: tuple[str, ...]
    effects: tuple[str, ...]
    parts: tuple[str, ...]


STAGES = (
    Stage("components", (*MODULI, "damping_ratio"), ("sensor_mass",), ("KT", "KTA", "stator")),
    Stage("assembly", ("damping_ratio",), ("joint_compliance", "lamination_damping"),
          ("assembly",)),
    Stage("running", ("unbalance_kg_m", "unbalance_phase_rad", *AMPLITUDE_KEYS, "clearance_m"),
          tuple(n for n in NAMES if n not in STRUCTURAL), (MOTOR,)),
)
RUNNING_RPM = 10000.0
LEVEL_SIGMA_DB = 1.0          # weight of a spectral level residual
SPACING_SIGMA_HZ = 0.01       # weight of the sideband-spacing residual
FRF_SIGMA_LN = 0.05           # model-error floor of an FRF ln-magnitude residual (≈ 0.43 dB)


class FitError(ValueError):
    """A fit that cannot start: the message names the config key or the record."""


@dataclass
class FitResult:
    parameters: dict
    metrics: dict
    converged: bool
    iterations: int
    seconds: float
    stages: list = field(default_factory=list)
    messages: list = field(default_factory=list)

    def to_json(self) -> dict:
        return {"parameters": self.parameters, "metrics": self.metrics,
                "converged": self.converged, "iterations": self.iterations,
                "seconds": self.seconds, "stages": self.stages, "messages": self.messages}


# ----------------------------------------------------------------------------- data

def frf_pairs(data, parts, role):
    """[(frf record, coherence record)] of the parts with the given role."""
    out = []
    for r in data.records:
        if r.kind == FRF and r.part in parts and r.role == role:
            coh = [c for c in data.records if c.kind == COHERENCE and c.part == r.part
                   and c.response == r.response and c.reference == r.reference]
            if not coh:
                raise FitError(f"record {r.id!r}: no coherence record for this FRF")
            out.append((r, coh[0]))
    return out


def spectrum_record(data, rpm, role=None):
    """The spectrum record at ``rpm`` (with ``role`` if given), None if there is none."""
    recs = [r for r in data.records if r.kind == SPECTRUM and r.rpm == rpm
            and (role is None or r.role == role)]
    return recs[0] if recs else None


def stage_free(names, effects, free) -> list:
    """The free parameters a stage fits: its model parameters and its effects' fields."""
    return [n for n in free if n in names or effect_of(n) in effects]


def check_data(settings: FitSettings, data) -> None:
    """Every free parameter must have data that sees it (clear error otherwise)."""
    for stage in STAGES:
        free = stage_free(stage.parameters, stage.effects, settings.free)
        if not free:
            continue
        if stage.name == "running":
            if spectrum_record(data, RUNNING_RPM, FIT) is None:
                raise FitError(f"fit.free has {free} but the measurement set {data.name!r} has "
                               f"no spectrum at {RUNNING_RPM:.0f} RPM with role fit")
        elif not frf_pairs(data, stage.parts, FIT):
            raise FitError(f"fit.free has {free} but the measurement set {data.name!r} has "
                           f"no FRF of {'/'.join(stage.parts)} with role fit")


# ------------------------------------------------------------------------ residuals

def frf_stage_residual(fm: FitModel, pairs, names, fixed: dict, averages: int):
    """u ↦ stacked FRF residuals / σ for the records in ``pairs`` (σ: model-error floor
    and the H1 random error of ``averages`` averages, :mod:`motorjax.fit.features`)."""
    specs = [PARAMETERS[n] for n in names]

    def residual(u):
        values = dict(fixed)
        values.update({p.name: p.to_physical(u[i]) for i, p in enumerate(specs)})
        out = []
        for rec, coh in pairs:
            body = fm.part_body(rec.part, values, rec.response[0])
            h = body.frf(2 * jnp.pi * jnp.asarray(rec.x), rec.response[0], rec.response[1],
                         rec.reference[0], rec.reference[1], kind="inertance")
            out.append(frf_standardised_residuals(h, rec.data, coh.data, rec.x, averages,
                                                  FRF_SIGMA_LN))
        return jnp.concatenate(out)
    return residual


@dataclass(frozen=True)
class RunningTarget:
    """Measured features of a spectrum, with what the model side needs."""

    rpm: float
    features: dict
    spacing_hz: float | None      # None: the sidebands do not stand 10 dB above the floor
    floor_power: float
    n_freq: int
    step_hz: float                # the measured grid: 0, step_hz, …, (n_freq − 1)·step_hz
    record_id: str

    @classmethod
    def from_record(cls, rec) -> "RunningTarget":
        """Measured features; the sideband spacing and levels only where the pair stands
        at least 10 dB above the noise floor (else the estimator would pick noise)."""
        step = float(rec.x[1] - rec.x[0])
        if abs(rec.x[0]) > 1e-9 * step or not np.allclose(np.diff(rec.x), step, rtol=1e-9,
                                                             atol=0.0):
            raise FitError(f"record {rec.id!r}: the spectrum's frequencies must be the uniform "
                           f"grid 0, df, 2 df, … of an FFT; got {rec.x[0]:g}, {rec.x[1]:g}, …")
        shaft = rec.rpm / 60.0
        floor = noise_floor_power(rec.x, rec.data)
        spacing = measured_spacing_hz(rec.x, rec.data, shaft)
        feats = {k: float(v) for k, v in spectrum_features(rec.x, rec.data, shaft, spacing,
                                                           floor).items()}
        floor_db = 10 * np.log10(floor)
        sidebands = [k for k in feats if k.startswith("sideband")]
        if min(feats[k] for k in sidebands) < floor_db + 10.0:
            spacing = None
            feats = {k: v for k, v in feats.items() if k not in sidebands}
        return cls(rec.rpm, feats, spacing, floor, rec.x.size, step, rec.id)

    def check_grid(self, freq_hz) -> None:
        """The model's FFT grid must be the measured one over the measured band: the
        features sum the same bins on both sides (no resampling, no silent cut)."""
        f = np.asarray(freq_hz)
        if f.size < self.n_freq or abs((f[1] - f[0]) / self.step_hz - 1.0) > 1e-9:
            raise FitError(
                f"record {self.record_id!r}: measured on a {self.step_hz:g} Hz grid up to "
                f"{(self.n_freq - 1) * self.step_hz:g} Hz, but the model's spectrum has a "
                f"{f[1] - f[0]:g} Hz grid up to {f[-1]:g} Hz: set simulation.record_s to "
                f"1/df = {1.0 / self.step_hz:g} s and sample fast enough for the band")


def model_features(fm: FitModel, values: dict, target: RunningTarget):
    """(features, spacing, model spectrum) of the model at the target's speed."""
    motor = fm.motor_at(values)
    freq = np.fft.rfftfreq(record_lengths(motor)[1], 1.0 / motor.settings.sample_hz)
    target.check_grid(freq)                                  # static: before simulating
    freq = freq[:target.n_freq]
    # the start state does not carry gradients: after the settling time the spectrum no
    # longer depends on it (and the Newton solve's implicit derivative is reverse-only)
    y0 = jax.lax.stop_gradient(static_equilibrium(motor))
    res = steady_state(motor, target.rpm, y0=y0)
    shaft = target.rpm / 60.0
    spacing = model_spacing_hz(motor.bearings[1], shaft)
    amp = res.amplitude[:target.n_freq]
    feats = spectrum_features(freq, amp, shaft, target.spacing_hz, target.floor_power)
    return {k: v for k, v in feats.items() if k in target.features}, spacing, (freq, amp)


def running_residual(fm: FitModel, target: RunningTarget, names, fixed: dict):
    specs = [PARAMETERS[n] for n in names]
    keys = sorted(target.features)

    def residual(u):
        values = dict(fixed)
        values.update({p.name: p.to_physical(u[i]) for i, p in enumerate(specs)})
        feats, spacing, _ = model_features(fm, values, target)
        levels = jnp.stack([feats[k] - target.features[k] for k in keys]) / LEVEL_SIGMA_DB
        if target.spacing_hz is None:
            return levels
        return jnp.concatenate([levels, jnp.atleast_1d((spacing - target.spacing_hz)
                                                       / SPACING_SIGMA_HZ)])
    return residual


def with_prior(residual, names, prior: dict):
    """u ↦ [residual(u), (p_i − mean_i)/std_i] for the names with a Gaussian prior
    (:mod:`motorjax.parameters`); the residual itself when none has one."""
    terms = [(i, PARAMETERS[n], *prior[n]) for i, n in enumerate(names) if n in prior]
    if not terms:
        return residual

    def total(u):
        extra = jnp.stack([(p.to_physical(u[i]) - mean) / std for i, p, mean, std in terms])
        return jnp.concatenate([residual(u), extra])
    return total


# -------------------------------------------------------------------------- metrics

def metrics(fm: FitModel, values: dict, data) -> dict:
    """Scalar measures of model–data agreement (fit and held-out records)."""
    out = {}
    for role in ROLES:
        for rec, coh in frf_pairs(data, HAMMER_PARTS, role):
            body = fm.part_body(rec.part, values, rec.response[0])
            h = body.frf(2 * jnp.pi * jnp.asarray(rec.x), rec.response[0], rec.response[1],
                         rec.reference[0], rec.reference[1], kind="inertance")
            out[f"{role} FRF rms dB: {rec.id}"] = frf_rms_db(np.asarray(h), rec.data, coh.data,
                                                            rec.x)
    for rec in data.records:
        if rec.kind != SPECTRUM or rec.part != MOTOR:
            continue
        target = RunningTarget.from_record(rec)
        feats, spacing, _ = model_features(fm, values, target)
        errors = {k: float(feats[k]) - v for k, v in target.features.items()}
        above = [k for k, v in target.features.items() if k.startswith("order")
                 and v > 10 * np.log10(target.floor_power) + 10.0]
        tag = f"{rec.role} {rec.rpm:.0f} RPM"
        out[f"{tag}: order level rms error dB"] = float(np.sqrt(np.mean(
            [errors[k] ** 2 for k in above])))
        if rec.role == FIT:
            out[f"{tag}: 1X error dB"] = errors["order 1X"]
            if target.spacing_hz is not None:
                out[f"{tag}: sideband spacing model - measured Hz"] = (float(spacing)
                                                                       - target.spacing_hz)
            for k in sorted(above, key=lambda s: int(s.split()[1][:-1])):
                out[f"{tag}: {k} error dB"] = errors[k]
    return out


# ------------------------------------------------------------------------------ job

def _covariance(j, r_cost, n_res, names, u):
    """(std in physical units, correlation) from the Gauss–Newton covariance."""
    n = len(names)
    dof = max(n_res - n, 1)
    s2 = 2.0 * r_cost / dof
    cov_u = s2 * np.linalg.pinv(j.T @ j)     # pseudo-inverse: a saturated (at-bound)
                                              # parameter has a zero column
    d = []
    for i, name in enumerate(names):
        p = PARAMETERS[name]
        h = 1e-6
        d.append(float((p.to_physical(u[i] + h) - p.to_physical(u[i] - h)) / (2 * h)))
    d = np.asarray(d)
    with np.errstate(invalid="ignore", divide="ignore"):
        cov_p = cov_u * np.outer(d, d)
        std = np.sqrt(np.abs(np.diag(cov_p)))
        corr = cov_p / np.outer(std, std)
    return std, corr


def fit(cfg, data, *, settings: FitSettings | None = None, out_dir=None, resume: bool = False,
        progress=print) -> FitResult:
    """Update the model of ``cfg`` to the measurement set ``data`` (module docstring).

    out_dir: where ``.checkpoint.json`` is written after every iteration (None: no
    checkpoints); resume: continue from that checkpoint.
    """
    t0 = time.perf_counter()
    settings = settings or cfg.fit or FitSettings()
    check_data(settings, data)
    fm = FitModel.from_config(cfg)
    config_values = fm.initial_values()
    initial = dict(config_values)
    initial.update(settings.initial)
    table = parameter_table(cfg.effects)
    for name in settings.free:
        effect = effect_of(name)
        if name not in table:
            raise FitError(f"fit.free has {name!r} but the config does not switch the effect "
                           f"on: add an [effects.{effect}] table (its values are the start)")
        PARAMETERS[name].to_internal(initial[name])        # bounds check, clear error
    ckpt_path = Path(out_dir) / ".checkpoint.json" if out_dir is not None else None
    state = {"values": dict(initial), "stage": 0, "lm": None, "stages": []}
    if resume:
        if ckpt_path is None or not ckpt_path.exists():
            raise FitError(f"--resume: no checkpoint {ckpt_path} to resume from")
        state = json.loads(ckpt_path.read_text())
        progress(f"resuming at stage {state['stage'] + 1}")
    jvals = lambda v: {k: jnp.asarray(x, dtype=jnp.float64) for k, x in v.items()}  # noqa: E731
    before = metrics(fm, jvals(initial), data)
    for i_stage, stage_spec in enumerate(STAGES):
        stage = stage_spec.name
        free = stage_free(stage_spec.parameters, stage_spec.effects, settings.free)
        if i_stage < state["stage"] or not free:
            continue
        values = {k: float(v) for k, v in state["values"].items()}
        fixed = jvals({k: v for k, v in values.items() if k not in free})
        if stage == "running":
            target = RunningTarget.from_record(spectrum_record(data, RUNNING_RPM, FIT))
            residual = running_residual(fm, target, free, fixed)
        else:
            residual = frf_stage_residual(fm, frf_pairs(data, stage_spec.parts, FIT), free, fixed,
                                          settings.frf_averages)
        residual = with_prior(residual, free, settings.prior)
        u0 = np.asarray([PARAMETERS[n].to_internal(values[n]) for n in free])
        lm = LMState.from_json(state["lm"]) if state["lm"] is not None else None
        stage_t0 = time.perf_counter()

        def report(st, stage=stage):
            progress(f"{stage}: iteration {st.iteration}, cost {st.cost:.6g}, "
                     f"{st.evaluations} evaluations, {st.jacobians} Jacobians, "
                     f"{time.perf_counter() - stage_t0:.1f} s")

        def save(st, i_stage=i_stage, free=free):
            if ckpt_path is None:
                return
            v = dict(state["values"])
            v.update({n: float(PARAMETERS[n].to_physical(st.u[i])) for i, n in enumerate(free)})
            snapshot = {"values": v, "stage": i_stage, "lm": st.to_json(), "stages": state["stages"]}
            atomic_write_bytes(ckpt_path, json.dumps(snapshot).encode())

        progress(f"{stage}: fitting {free}")
        st, jac = levenberg_marquardt(residual, u0, max_iterations=settings.max_iterations,
                                      tol=settings.tolerance, resume=lm, checkpoint=save,
                                      progress=report)
        u = np.asarray(st.u)
        fitted = {n: float(PARAMETERS[n].to_physical(u[i])) for i, n in enumerate(free)}
        state["values"].update(fitted)
        std, corr = _covariance(jac, st.cost, jac.shape[0], free, u)
        at_bound = [n for n in free if PARAMETERS[n].at_bound(fitted[n])]
        unseen = [n for i, n in enumerate(free) if not np.any(np.asarray(jac)[:, i])]
        std = [None if n in at_bound or n in unseen or not np.isfinite(v) else float(v)
               for n, v in zip(free, std)]
        state["stages"].append({
            "stage": stage, "free": free, "iterations": st.iteration, "converged": st.converged,
            "reason": st.reason, "cost_before": st.history[0]["cost"], "cost_after": st.cost,
            "evaluations": st.evaluations, "jacobians": st.jacobians,
            "at_bound": at_bound, "unseen": unseen, "std": dict(zip(free, std)),
            # undefined correlations (a parameter the data do not see) stay null, not 0
            "correlation": [[float(c) if np.isfinite(c) else None for c in row]
                            for row in corr]})
        state["stage"], state["lm"] = i_stage + 1, None
        if ckpt_path is not None:
            atomic_write_bytes(ckpt_path, json.dumps(state).encode())
    final = {k: float(v) for k, v in state["values"].items()}
    after = metrics(fm, jvals(final), data)
    std_of = {}
    for s in state["stages"]:
        std_of.update(s["std"])
    params = {n: {"value": final[n], "unit": PARAMETERS[n].unit, "initial": initial[n],
                  "std": std_of.get(n)} for n in settings.free}
    msgs = []
    for s in state["stages"]:
        if not s["converged"]:
            msgs.append(f"stage {s['stage']} did not converge: {s['reason']}")
        if s["at_bound"]:
            msgs.append(f"stage {s['stage']}: {s['at_bound']} ended at a bound")
        if s.get("unseen"):
            msgs.append(f"stage {s['stage']}: the data do not determine {s['unseen']} (zero "
                        "sensitivity): their std and correlations are null")
    converged = all(s["converged"] for s in state["stages"]) and not any(
        s["at_bound"] for s in state["stages"])
    return FitResult(params, {k: {"before": before[k], "after": after.get(k)} for k in before},
                     converged, sum(s["iterations"] for s in state["stages"]),
                     time.perf_counter() - t0, state["stages"], msgs)
