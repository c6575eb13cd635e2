"""The updating job: components → assembly → running motor, each by gradients.

Stages run in the thesis' order (Sections 4.2–4.4, 5.2), each a Levenberg–Marquardt
fit (:mod:`motorjax.least_squares`) of the free parameters it can see:

==========  =====================================  ====================================
stage       data (role ``fit``)                    parameters (those that are free)
==========  =====================================  ====================================
components  hammer FRFs of KT, KTA, stator         moduli, modal damping; sensor_mass
assembly    hammer FRFs of the assembly            modal damping; joint_compliance,
                                                   lamination_damping
running     the motor's spectra: S1 (10000 RPM),   unbalance, EM amplitudes, clearance;
            and any other speed with role fit      the other effects
==========  =====================================  ====================================

(an effect's parameters, "EFFECT.FIELD", are free only if the config switches it on;
the lamination loss factor waits for the assembly, whose cross FRF KT hammer:z →
accelerometer:y excites the stator's axial modes: the stator's own in-plane FRFs barely
see it and would let it drift to a bound).

After each stage the values carry over. The uncertainty of a stage's parameters is the
Gauss–Newton covariance C_u = s² (JᵀJ)⁻¹ with s² = ‖r‖²/(m − n) (the noise, scaled by
the reduced χ², at least 1 in an FRF stage) plus the model-error terms the noise does
not show, in an FRF stage's fit.json entry under ``model_error``:

* the consider covariance of the parameters held fixed but known only to a std
  (``[fit.consider]``; :func:`consider_covariance`);
* for the one modal damping ratio, the standard error of a mean of the stage's
  identified modes' damping (:func:`motorjax.fit.modal.mean_damping_error`);
* the misfit correlated along each record over a mode's bandwidth, which the
  independent-line covariance cannot see (:func:`correlated_misfit_covariance`).

With ``[fit] damping = "per_mode"`` (the default) each FRF stage first identifies its
structures' modes (LSCF; a stage after the first also looks for stable poles at the
model's visible modes, whose moduli the earlier stage fitted), and every model mode
paired with one takes its measured ζ (:mod:`motorjax.fit.mode_damping`); the fitted
``damping_ratio`` is then the unpaired modes'. After the assembly stage the motor's
housing takes the assembly's measured modes, carried over by MAC.

An effect's field that ends at the null end of its range is tested, not assumed: the
stage is fitted again with the field held at its start value, and the likelihood ratio
2 Δcost / s² against χ²₁ (95 %) says whether the data prefer the effect absent or do
not determine it (:func:`null_evidence`). Parameters correlated beyond
:data:`SPLIT_CORRELATION` are reported by the combination the data determine and the
one they do not (:func:`determined_combinations`).

Mapped to the physical parameters they give the standard deviations (``std``; the noise
part alone is ``std_noise``) and correlations; |ρ| > 0.95 marks parameters the data
cannot separate.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from motorjax.effects import fitted_in
from motorjax.errors import InputError
from motorjax.fit.checkpoint import CHECKPOINT, FitCheckpoint
from motorjax.fit.em_incoherent import EMLines, em_amplitudes, em_lines
from motorjax.fit.features import (ATLAS_FEATURES, FeatureSet, defect_lines_hz, feature_set,
                                   frf_noise_cost, frf_noise_rms_db, frf_rms_db,
                                   frf_standardised_residuals, informative_lines,
                                   line_levels, measured_spacing_hz, model_spacing_hz,
                                   noise_floor_power, spectrum_features)
from motorjax.fit.mode_damping import (ModeDamping, housing_damping, measured_damping,
                                       pairing_table, record_dofs, visible_model_modes)
from motorjax.fit.modal import distinct_damping, mean_damping_error, median_damping, \
    record_modes
from motorjax.fit.model import FitModel
from motorjax.fit.running_records import EnvelopeTarget, envelope_levels, level_sigma_db, \
    motor_records, raw_records, read_background
from motorjax.fit.search import multi_starts
from motorjax.least_squares import NonFiniteError, compiled, \
    levenberg_marquardt, reduced_chi2
from motorjax.fit.settings import FitSettings
from motorjax.flexbody.housing import hammer_parts, housing_modes_from
from motorjax.json_record import JSONRecord
from motorjax.io import COHERENCE, FIT, FRF, MOTOR, ROLES, SPECTRUM
from motorjax.parameters import DENSITY_SCALES, MODULI, PARAMETERS, effect_of, internal_values, \
    is_em_amplitude, moduli_names, parameter_table, physical, physical_floats
from motorjax.envelope import envelope_power_spectrum
from motorjax.simulate import record_lengths, static_equilibrium, steady_state


FRF_STAGE, RUNNING_STAGE = "frf", "running"


@dataclass(frozen=True)
class Stage:
    """One stage of the job: the model parameters and the effects whose parameters it
    may fit, the parts whose records it sees ("motor": the running spectrum), and its
    kind: ``"frf"`` (structures against hammer FRFs) or ``"running"`` (the motor against
    its spectra)."""

    name: str
    parameters: tuple[str, ...]
    effects: tuple[str, ...]
    parts: tuple[str, ...]
    grid: tuple[str, ...] = ()     # the mode-setting parameters searched on a grid first
    kind: str = FRF_STAGE

    @property
    def is_running(self) -> bool:
        return self.kind == RUNNING_STAGE

    def fits(self, name: str) -> bool:
        """True if the stage fits parameter ``name``: one of its model parameters, an EM
        order's amplitude (the running stage) or a field of one of its effects."""
        return (name in self.parameters or (self.is_running and is_em_amplitude(name))
                or effect_of(name) in self.effects)


JOINTS = ("joint_compliance.kt_compliance_m3_per_n", "joint_compliance.kta_compliance_m3_per_n")
RUNNING = Stage("running", ("unbalance_kg_m", "unbalance_phase_rad", "clearance_m"),
                fitted_in("running"), (MOTOR,), kind=RUNNING_STAGE)
STAGES = (
    Stage("components", (*MODULI, *DENSITY_SCALES, "damping_ratio"), fitted_in("components"),
          ("KT", "KTA", "stator"),
          MODULI),
    Stage("assembly", ("damping_ratio",), fitted_in("assembly"),
          ("assembly",), JOINTS),
    RUNNING,
)
"""The Atlas' stages (the module docstring's table)."""


def stages(cfg=None) -> tuple[Stage, ...]:
    """The updating job's stages for ``cfg``: the Atlas' :data:`STAGES` (also for no
    config), or for a mesh housing its components stage (the one part's moduli and
    modal damping against its hammer FRFs, the moduli searched on a grid first; the
    sensor mass) and the running stage. Each stage fits the effects whose ``stage`` it
    is (:func:`motorjax.effects.fitted_in`); a mesh housing is one part, with no
    assembly stage and so no assembly effects."""
    if cfg is None or not cfg.is_mesh:
        return STAGES
    moduli = moduli_names(cfg)
    return (Stage("components", (*moduli, "damping_ratio"), fitted_in("components"),
                  (cfg.housing.part.name,), moduli), RUNNING)


def stage_named(cfg, name: str) -> Stage:
    """The stage ``name`` of ``cfg`` (:func:`stages`)."""
    found = {s.name: s for s in stages(cfg)}
    if name not in found:
        raise InputError(f"{cfg.source}: no fit stage {name!r}; its stages: {list(found)}")
    return found[name]
NOISE_RATIO_LIMIT = 2.0       # a stage whose cost exceeds this × the noise level did not fit
STARTS = 3                    # local fits per FRF stage, from the best distinct grid points
RUNNING_RPM = 10000.0         # S1, the thesis' steady state: the fit's spectrum overlay
LEVEL_SIGMA_DB = 1.0          # weight of a spectral level residual
GRID_RTOL = 1e-5              # model and measured grid steps: a UFF record's abscissa increment is
                              #   stored in E13.5, six digits (5e-6 relative): 48 kHz reads 48000.08
SPACING_SIGMA_HZ = 0.01       # the 2X sideband-spacing estimator's RMS error on the rig's
                              # 1 Hz Hann grid: 0.008 Hz over random line positions
                              # (tests/test_fit.py); with white noise 0.010 Hz at sidebands
                              # 26 dB over the floor, 0.017 Hz at 17 dB: a weak pair's
                              # residual is up to 1.7x too large
FRF_SIGMA_LN = 0.05           # model-error floor of an FRF ln-magnitude residual (≈ 0.43 dB)
NULL_LR_LEVEL = 3.841         # χ²₁ at 95 %: an effect held at its start fits worse beyond it
SPLIT_CORRELATION = 0.95      # |ρ| beyond it: the data determine a combination, not each one


class FitError(InputError):
    """A fit that cannot start: the message names the config key or the record."""


@dataclass
class FitResult(JSONRecord):
    parameters: dict
    metrics: dict
    converged: bool
    iterations: int
    seconds: float
    stages: list = field(default_factory=list)
    messages: list = field(default_factory=list)
    damping: dict = field(default_factory=dict)      # structure → ModeDamping.to_json()
    noise_floor: dict = field(default_factory=dict)  # FRF metric of the records' noise alone

    def mode_damping(self) -> dict:
        """structure → :class:`ModeDamping` of the fit's measured modes (per_mode)."""
        return damping_from_json(self.damping)


def damping_from_json(d: dict) -> dict:
    """structure → :class:`ModeDamping` from fit.json's ``damping``."""
    return {k: ModeDamping.from_json(v) for k, v in (d or {}).items()}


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


def spectrum_record(data, rpm, role=None, sensor=None):
    """The spectrum record at ``rpm`` (with ``role`` and measured at ``sensor`` if given),
    None if there is none."""
    recs = [r for r in data.records if r.kind == SPECTRUM and r.rpm == rpm
            and (role is None or r.role == role)
            and (sensor is None or r.response[0] == sensor)]
    return recs[0] if recs else None


def start_values(fm: FitModel, settings: FitSettings) -> dict:
    """Every parameter's value where the updating job starts: the config's values
    (:meth:`FitModel.initial_values`) with ``settings.initial`` over them."""
    return {**fm.initial_values(), **settings.initial}


def stage_free(stage: Stage, free) -> list:
    """The free parameters ``stage`` fits (:meth:`Stage.fits`), in the order of ``free``."""
    return [n for n in free if stage.fits(n)]


def has_stage_data(stage: Stage, data, cfg) -> bool:
    """Whether the set holds the fit records a stage needs (the running stage: the
    motor records of :func:`motorjax.fit.running_records.raw_records`)."""
    if stage.is_running:
        return bool(raw_records(data, cfg, FIT))
    return bool(frf_pairs(data, stage.parts, FIT))


def stages_to_run(cfg, settings: FitSettings, data) -> list[tuple[int, Stage, list]]:
    """(index, stage, free) of the stages that run: those with free parameters and data.
    Every free parameter must have data that sees it (clear error otherwise); a stage
    without data is skipped if another stage fits all its free parameters (a set with
    the stator FRFs alone still fits the damping in the components stage)."""
    out, covered, plan = [], set(), stages(cfg)
    for i, stage in enumerate(plan):
        free = stage_free(stage, settings.free)
        if free and has_stage_data(stage, data, cfg):
            out.append((i, stage, free))
            covered.update(free)
    for stage in plan:
        free = stage_free(stage, settings.free)
        if not set(free) <= covered:
            what = ("no spectrum of the motor" if stage.is_running
                    else f"no FRF of {'/'.join(stage.parts)}")
            raise FitError(f"fit.free has {free} but the measurement set {data.name!r} has "
                           f"{what} with role fit")
    return out


# ------------------------------------------------------------------ per-mode damping

def measured_modes(fm: FitModel, pairs, window_s) -> dict:
    """{record or structure: [[f_Hz, ζ], ...]} of the stage's measured modes: the
    structures' per-mode damping where the job identified it, else LSCF per record."""
    parts = list(dict.fromkeys(rec.part for rec, _ in pairs))
    if all(fm.damping.get(p) is not None for p in parts):
        return {p: [[m.frequency_hz, m.damping_ratio] for m in fm.damping[p].modes]
                for p in parts}
    return {k: [[m.frequency_hz, m.damping_ratio] for m in ms]
            for k, ms in record_modes(pairs, window_s, fm.features.frf_band_hz).items()}


def sensor_node(cfg) -> str:
    """Where the accelerometer (and its mass) sits on the motor's housing: the
    sensor_mass effect's node, else the first sensor's."""
    sensor = cfg.effects.get("sensor_mass")
    return sensor.node if sensor is not None else cfg.sensors[0].name


def identify_stage_modes(fm: FitModel, spec: Stage, data, values: dict,
                         look_at_model: bool) -> dict:
    """structure → :class:`ModeDamping` of the stage's parts not yet identified: LSCF on
    their fit records; with ``look_at_model`` also at the model's visible modes at
    ``values`` (an earlier stage fitted the moduli that set them)."""
    pairs = [q for q in frf_pairs(data, spec.parts, FIT) if q[0].part not in fm.damping]
    if not pairs:
        return {}
    near = None
    if look_at_model:
        v = jvals(values)
        near = {rec.id: visible_model_modes(fm.part_body(rec.part, v, rec.response[0]),
                                            record_dofs(rec), fm.features.frf_band_hz)
                for rec, _ in pairs}
    return measured_damping(pairs, data.exponential_window_s, near, fm.features.frf_band_hz)


def with_housing_damping(fm: FitModel, values: dict) -> FitModel:
    """``fm`` with the motor's housing taking the measured modes of the structure that
    stands for it (the assembly, or a mesh housing's part: by MAC,
    :func:`motorjax.fit.mode_damping.housing_damping`) at ``values``; ``fm`` itself
    without them."""
    source = housing_modes_from(fm.cfg)
    if source not in fm.damping:
        return fm
    v, node = jvals(values), sensor_node(fm.cfg)
    bare = fm.with_damping({"housing": None})
    carried = housing_damping(bare.part_body(source, v, node),
                              bare.part_body("housing", v, node,
                                             n_modes=fm.cfg.flexbody.n_modes),
                              fm.damping[source])
    return fm.with_damping({"housing": carried})


def mode_pairs(fm: FitModel, parts, values: dict) -> dict:
    """structure → the pairs of its measured and model modes at ``values``
    (:func:`motorjax.fit.mode_damping.pairing_table`), for fit.json and report.md."""
    v, node = jvals(values), sensor_node(fm.cfg)
    out = {}
    for part in parts:
        if fm.damping.get(part) is None:
            continue
        if part == "housing":
            body = fm.part_body("housing", v, node, n_modes=fm.cfg.flexbody.n_modes)
        else:
            rec_node = fm.damping[part].modes[0].dofs[0][0] if fm.damping[part].modes and \
                fm.damping[part].modes[0].dofs else node
            body = fm.part_body(part, v, rec_node)
        out[part] = pairing_table(body, fm.damping[part])
    return out


# ---------------------------------------------------------------- evidence, splits

def null_evidence(stage: "StageProblem", free: list, u_best, cost_best: float, name: str,
                  start_value: float, settings: FitSettings) -> dict:
    """Whether the data prefer ``name`` (an effect field at its null end) absent: the
    stage refitted with it held at ``start_value``, every other free parameter free,
    from the optimum. The likelihood ratio LR = 2 (cost_held − cost_best) / s², s² the
    reduced χ² at the optimum, at least 1 (the residuals are standardised; Wilks 1938),
    against χ²₁ at 95 % (:data:`NULL_LR_LEVEL`)."""
    i = free.index(name)
    u_held = float(PARAMETERS[name].to_internal(start_value))
    residual = stage.residual

    def held(w):
        return residual(jnp.concatenate([w[:i], jnp.atleast_1d(u_held), w[i:]]))

    w0 = np.delete(np.asarray(u_best, dtype=float), i)
    if w0.size:
        cost_held = levenberg_marquardt(held, w0, max_iterations=settings.max_iterations,
                                        tol=settings.tolerance,
                                        edm_tol=settings.edm_tolerance)[0].cost
    else:
        r = np.asarray(held(jnp.zeros(0)))
        cost_held = 0.5 * float(r @ r)
    s2 = max(reduced_chi2(cost_best, stage.n_data, len(free)), 1.0)
    lr = 2.0 * (cost_held - cost_best) / s2
    return {"held_at": start_value, "cost_held": cost_held, "cost_best": cost_best,
            "likelihood_ratio": lr, "prefer_absent": bool(lr > NULL_LR_LEVEL)}


def determined_combinations(free: list, values: dict, std: dict, corr) -> list[dict]:
    """For each pair of free parameters correlated beyond :data:`SPLIT_CORRELATION`: the
    combination of their logarithms the data determine and the one they do not, from
    the 2 × 2 covariance of (ln p_i, ln p_j) = ρ (σ_i/p_i)(σ_j/p_j): its eigenvectors,
    with their std (a relative std, as a fraction)."""
    out = []
    for i, a in enumerate(free):
        for j in range(i + 1, len(free)):
            b, rho = free[j], corr[i][j]
            if rho is None or abs(rho) <= SPLIT_CORRELATION or std.get(a) is None or \
                    std.get(b) is None:
                continue
            s = np.array([std[a] / abs(values[a]), std[b] / abs(values[b])])
            cov = np.array([[s[0] ** 2, rho * s[0] * s[1]], [rho * s[0] * s[1], s[1] ** 2]])
            lam, vec = np.linalg.eigh(cov)
            combos = [{"ln_weights": {a: float(vec[0, k]), b: float(vec[1, k])},
                       "std": float(np.sqrt(max(lam[k], 0.0)))} for k in (0, 1)]
            out.append({"parameters": [a, b], "correlation": float(rho),
                        "determined": combos[0], "undetermined": combos[1]})
    return out


def combination_text(c: dict) -> str:
    """"ln a + 0.93 ln b" for a combination's weights, the first weight scaled to 1."""
    (a, wa), (b, wb) = c["ln_weights"].items()
    k = wb / wa if wa else np.inf
    return f"ln {a} {'+' if k >= 0 else '−'} {abs(k):.2g} ln {b}"


# ------------------------------------------------------------------------ residuals

def frf_stage_residual(fm: FitModel, pairs, names, fixed: dict, averages: int,
                       window_s: float | None = None):
    """u ↦ stacked FRF residuals / σ for the records in ``pairs`` (σ: model-error floor
    and the H1 random error of ``averages`` averages, :mod:`motorjax.fit.features`);
    the model seen through the hammer tests' exponential window of time constant
    ``window_s`` (:meth:`FitModel.hammer_frf`)."""

    def residual(u):
        values = dict(fixed)
        values.update(physical(names, u))
        out = []
        for rec, coh in pairs:
            h = fm.hammer_frf(rec, values, window_s)
            out.append(frf_standardised_residuals(h, rec.data, coh.data, rec.x, averages,
                                                  FRF_SIGMA_LN, fm.features.frf_band_hz))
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
    lines_hz: dict = field(default_factory=dict)   # extra named lines (their levels too)
    sensor: str = ""              # the sensor (housing node) that measured it
    feature_set: FeatureSet = ATLAS_FEATURES   # the orders and bands compared
    envelope: EnvelopeTarget | None = None     # a time record's envelope lines
    background: dict = field(default_factory=dict)  # {feature: power} added to the model's
    level_sigma_db: float = LEVEL_SIGMA_DB     # the levels' weight (a time record's: k averages)
    em: EMLines | None = None     # the EM lines' incoherent powers (fit.em_phases = "incoherent")

    @classmethod
    def from_record(cls, rec, lines_hz: dict | None = None,
                    features: FeatureSet = ATLAS_FEATURES,
                    envelope: EnvelopeTarget | None = None,
                    background: dict | None = None) -> "RunningTarget":
        """Measured features; the sideband spacing and levels only where the pair stands
        at least 10 dB above the noise floor (else the estimator would pick noise) and
        the record has no ``envelope`` (:mod:`motorjax.fit.running_records`: the
        envelope levels join the features instead); ``lines_hz``: extra lines {name:
        centre [Hz]} whose levels join the features (the diagnosis' bearing defect
        lines, :func:`defect_lines_hz`); ``background``: {feature: power} the model's
        features add (:mod:`motorjax.fit.running_records`)."""
        step = float(rec.x[1] - rec.x[0])
        if abs(rec.x[0]) > 1e-9 * step or not np.allclose(np.diff(rec.x), step, rtol=1e-9,
                                                             atol=0.0):
            raise FitError(f"record {rec.id!r}: the spectrum's frequencies must be the uniform "
                           f"grid 0, df, 2 df, … of an FFT; got {rec.x[0]:g}, {rec.x[1]:g}, …")
        shaft = rec.rpm / 60.0
        floor = noise_floor_power(rec.x, rec.data)
        try:
            spacing = measured_spacing_hz(rec.x, rec.data, shaft)
        except InputError as exc:                # no local maximum beside 2X at all
            raise FitError(f"record {rec.id!r} ({rec.rpm:g} RPM): sideband search around "
                           f"2X = {2 * shaft:g} Hz: {exc}") from None
        feats = {k: float(v) for k, v in spectrum_features(rec.x, rec.data, shaft, spacing,
                                                           floor, features).items()}
        floor_db = 10 * np.log10(floor)
        sidebands = [k for k in feats if k.startswith("sideband")]
        if envelope is not None or min(feats[k] for k in sidebands) < floor_db + 10.0:
            spacing = None
            feats = {k: v for k, v in feats.items() if k not in sidebands}
        lines = dict(lines_hz or {})
        feats.update({k: float(v) for k, v in line_levels(rec.x, rec.data, lines, floor).items()})
        feats.update(envelope.levels if envelope is not None else {})
        sigma = LEVEL_SIGMA_DB if envelope is None else \
            level_sigma_db(envelope.segments, LEVEL_SIGMA_DB)
        return cls(rec.rpm, feats, spacing, floor, rec.x.size, step, rec.id, lines,
                   rec.response[0], features, envelope,
                   {k: v for k, v in (background or {}).items() if k in feats}, sigma)

    def sigma_db(self, feature: str) -> float:
        """A level's σ [dB]: the estimate's, with the EM phases' spread in quadrature
        (:mod:`motorjax.fit.em_incoherent`)."""
        phase = 0.0 if self.em is None else self.em.sigma_db.get(feature, 0.0)
        return float(np.hypot(self.level_sigma_db, phase))

    def residual_labels(self) -> list[str]:
        """What each entry of :func:`running_residual` is: the features by name, then
        the sideband spacing if it is measured."""
        return sorted(self.features) + ([] if self.spacing_hz is None else
                                         ["sideband spacing 2X"])

    def check_grid(self, freq_hz) -> None:
        """The model's FFT grid must be the measured one over the measured band: the
        features sum the same bins on both sides (no resampling, no silent cut)."""
        f = np.asarray(freq_hz)
        if f.size < self.n_freq or abs((f[1] - f[0]) / self.step_hz - 1.0) > GRID_RTOL:
            raise FitError(
                f"record {self.record_id!r}: measured on a {self.step_hz:g} Hz grid up to "
                f"{(self.n_freq - 1) * self.step_hz:g} Hz, but the model's spectrum has a "
                f"{f[1] - f[0]:g} Hz grid up to {f[-1]:g} Hz: set simulation.record_s to "
                f"1/df = {1.0 / self.step_hz:g} s and sample fast enough for the band")


def model_features(fm: FitModel, values: dict, target: RunningTarget):
    """(features, spacing, model spectrum) of the model at the target's speed and sensor."""
    return model_features_at(fm, values, [target])[0]


def model_features_at(fm: FitModel, values: dict, targets: list) -> list:
    """:func:`model_features` of targets measured at one speed, from one integration
    that reads each target's sensor (every sensor at once where they are several:
    :meth:`~motorjax.motor.MotorModel.with_channel`)."""
    motor = fm.motor_at(values)
    for t in targets:
        if t.sensor not in motor.sensor_names:
            raise FitError(f"record {t.record_id!r}: measured at {t.sensor!r}, which is "
                           f"none of the config's [[sensors]] {list(motor.sensor_names)}")
    sensors = list(dict.fromkeys(t.sensor for t in targets))
    motor = motor.with_channel(sensors[0] if len(sensors) == 1 else None)
    incoherent = [t.em is not None for t in targets]
    if any(incoherent) != all(incoherent):
        raise FitError("targets at one speed must all have the EM lines' incoherent powers "
                       "or none")
    if all(incoherent):
        amplitudes = em_amplitudes(fm, values)
    freq = np.fft.rfftfreq(record_lengths(motor)[1], 1.0 / motor.settings.sample_hz)
    for t in targets:
        t.check_grid(freq)                                   # static: before simulating
    # the start state does not carry gradients: after the settling time the spectrum no
    # longer depends on it (and the Newton solve's implicit derivative is reverse-only)
    y0 = jax.lax.stop_gradient(static_equilibrium(motor))
    res = steady_state(motor, targets[0].rpm, y0=y0)
    shaft = targets[0].rpm / 60.0
    spacing = model_spacing_hz(motor.bearings[fm.cfg.monitored_index], shaft)
    out = []
    for t in targets:
        f = freq[:t.n_freq]
        amp = (res.amplitude if len(sensors) == 1 else
               res.amplitude[motor.sensor_names.index(t.sensor)])[:t.n_freq]
        feats = spectrum_features(f, amp, shaft, t.spacing_hz, t.floor_power, t.feature_set)
        feats.update(line_levels(f, amp, t.lines_hz, t.floor_power))
        if t.envelope is not None:
            x = res.acceleration if len(sensors) == 1 else \
                res.acceleration[motor.sensor_names.index(t.sensor)]
            fe, pe = envelope_power_spectrum(x, motor.settings.sample_hz,
                                             t.envelope.band.edges_hz)
            feats.update(envelope_levels(fe, pe, t.envelope.lines_hz, t.envelope.floor_power))
        if t.em is not None:             # the EM lines without the model's phases
            feats.update({k: 10.0 * jnp.log10(10.0 ** (feats[k] / 10.0) + t.em.line_change(
                k, f, amp, amplitudes)) + t.em.bias_db[k] for k in t.em.members if k in feats})
            feats.update({k: feats[k] + d for k, d in t.em.offset_db.items() if k in feats})
        feats.update({k: 10.0 * jnp.log10(10.0 ** (feats[k] / 10.0) + b)
                      for k, b in t.background.items()})
        out.append(({k: v for k, v in feats.items() if k in t.features}, spacing, (f, amp)))
    return out


def target_residual(target: RunningTarget, feats: dict, spacing):
    """[(L_model − L_measured)/σ per feature (1 dB; a time record's:
    :func:`motorjax.fit.running_records.level_sigma_db`), (spacing error)/0.01 Hz] of
    one target, in the order of :meth:`RunningTarget.residual_labels`."""
    levels = jnp.stack([(feats[k] - target.features[k]) / target.sigma_db(k)
                        for k in sorted(target.features)])
    if target.spacing_hz is None:
        return levels
    return jnp.concatenate([levels, jnp.atleast_1d((spacing - target.spacing_hz)
                                                   / SPACING_SIGMA_HZ)])


def running_residual(fm: FitModel, target, names, fixed: dict):
    """u ↦ the :func:`target_residual` of a target, or of targets measured at one speed
    (a list: one integration for all, their residuals end to end)."""
    targets = target if isinstance(target, list) else [target]

    def residual(u):
        values = dict(fixed)
        values.update(physical(names, u))
        parts = [target_residual(t, feats, spacing) for t, (feats, spacing, _) in
                 zip(targets, model_features_at(fm, values, targets))]
        return parts[0] if len(parts) == 1 else jnp.concatenate(parts)
    return residual


def defect_lines(rec, fm: FitModel) -> dict:
    """The defect lines {name: Hz} of the config's ``measurement.monitored_bearing`` (the
    Atlas' KT, the CWRU motor's DE) at a running record's speed: the diagnosis' extra
    running features, and those of a healthy record's background."""
    return defect_lines_hz(fm.motor.bearings[fm.cfg.monitored_index], rec.rpm / 60.0)


def running_targets(fm: FitModel, data, lines_of=None, role: str = FIT,
                    values: dict | None = None) -> list[RunningTarget]:
    """The targets of the motor's running records of ``role``
    (:func:`motorjax.fit.running_records.motor_records`; those with role fit are the
    running stage's, one residual block per speed, :func:`running_stage_residual`), on
    the motor's features; ``lines_of(rec)``: a record's extra named lines {name: Hz}
    (the diagnosis' bearing defect lines), none by default. With ``fit.em_phases =
    "incoherent"`` each target carries the EM lines' incoherent powers of the structure
    at ``values`` (:func:`motorjax.fit.em_incoherent.em_lines`; required then)."""
    bg = read_background(fm.cfg)
    targets = [RunningTarget.from_record(r, lines_of(r) if lines_of else None, fm.features,
                                         env, bg.get(r.response[0]))
               for r, env in motor_records(fm, data, role)]
    return [with_em_lines(fm, t, values) for t in targets]


def with_em_lines(fm: FitModel, target: RunningTarget, values: dict | None) -> RunningTarget:
    """The target with the EM lines' incoherent powers of the structure at ``values``
    where the config's ``fit.em_phases`` is "incoherent" (the running parameters among
    ``values`` left out: :func:`motorjax.fit.em_incoherent.em_lines`); else as it is."""
    if fm.cfg.fit.em_phases != "incoherent":
        return target
    if values is None:
        raise FitError("fit.em_phases = \"incoherent\": the running targets need the "
                       "structure's values for the EM lines' powers")
    structure = {k: v for k, v in {**fm.initial_values(), **values}.items()
                 if not RUNNING.fits(k)}
    return dataclasses.replace(target, em=em_lines(fm, structure, target))


def stage_residual(fm: FitModel, spec: Stage, data, names, fixed: dict, averages: int,
                   lines_of=None):
    """u ↦ r of one stage's fit records in the internal variables of ``names``: the one
    builder of the stage residuals of the fit and of the diagnosis (which adds its
    defect lines through ``lines_of``, :func:`running_targets`)."""
    if spec.is_running:
        return running_stage_residual(fm, running_targets(fm, data, lines_of, values=fixed),
                                      names, fixed)
    return frf_stage_residual(fm, frf_pairs(data, spec.parts, FIT), names, fixed, averages,
                              data.exponential_window_s)


def running_stage_residual(fm: FitModel, targets: list, names, fixed: dict):
    """u ↦ the :func:`running_residual` of each fitted speed's targets (its sensors' one
    integration), end to end in the targets' order: the running stage's residual."""
    speeds = list(dict.fromkeys(t.rpm for t in targets))
    groups = [[t for t in targets if t.rpm == r] for r in speeds]
    if [t for g in groups for t in g] != list(targets):
        raise FitError("the running targets must come ordered by speed (running_targets)")
    parts = [running_residual(fm, g if len(g) > 1 else g[0], names, fixed) for g in groups]
    if len(parts) == 1:
        return parts[0]
    return lambda u: jnp.concatenate([r(u) for r in parts])


def jvals(values: dict) -> dict:
    """Parameter values as float64 JAX scalars (what the residuals take)."""
    return {k: jnp.asarray(x, dtype=jnp.float64) for k, x in values.items()}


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

def metrics(fm: FitModel, values: dict, data, averages: int) -> dict:
    """Scalar measures of model–data agreement (fit and held-out records); an FRF's is
    :func:`motorjax.fit.features.frf_rms_db` at ``averages`` hammer averages."""
    out = {}
    for role in ROLES:
        for rec, coh in frf_pairs(data, hammer_parts(fm.cfg), role):
            h = fm.hammer_frf(rec, values, data.exponential_window_s)
            out[f"{role} FRF rms dB: {rec.id}"] = frf_rms_db(np.asarray(h), rec.data, coh.data,
                                                            rec.x, averages, FRF_SIGMA_LN,
                                                            fm.features.frf_band_hz)
    for target in (t for role in ROLES
                   for t in running_targets(fm, data, role=role, values=values)):
        rec = data.get(target.record_id)
        feats, spacing, _ = model_features(fm, values, target)
        errors = {k: float(feats[k]) - v for k, v in target.features.items()}
        above = [k for k, v in target.features.items() if k.startswith("order")
                 and v > 10 * np.log10(target.floor_power) + 10.0]
        tag = f"{rec.role} {rec.rpm:.0f} RPM" + ("" if len(fm.cfg.sensors) == 1
                                                 else f" {target.sensor}")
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

def frf_noise_floor(cfg, data, averages: int) -> dict:
    """record id → what its FRF metric reads for an error-free model: the records' own
    random error (:func:`motorjax.fit.features.frf_noise_rms_db`)."""
    band = feature_set(cfg).frf_band_hz
    return {rec.id: frf_noise_rms_db(coh.data, rec.x, averages, FRF_SIGMA_LN, band)
            for role in ROLES for rec, coh in frf_pairs(data, hammer_parts(cfg), role)}


def _dp_du(names, u) -> np.ndarray:
    """dp/du of each parameter's transform at u
    (:meth:`motorjax.parameters.Parameter.dp_du`)."""
    return np.asarray([PARAMETERS[n].dp_du(u[i]) for i, n in enumerate(names)])


def _covariance(j, r_cost, n_res, names, u, model_cov_u=None, calibrated: bool = False):
    """(std in physical units, correlation, std of the noise part alone) from the
    Gauss–Newton covariance s² (JᵀJ)⁺, s² = ‖r‖²/(m − n), plus the model-error covariance
    ``model_cov_u`` (internal variables; :func:`consider_covariance`,
    :func:`motorjax.fit.modal.mean_damping_error`). ``calibrated``: the residuals are
    divided by their standard errors (the FRF stages), so s² only inflates the
    covariance, s² = max(1, ‖r‖²/(m − n)): a fit below its error budget does not make
    the parameters better known than the budget says (as the Particle Data Group's scale
    factor S = max(1, √χ²_red), Review of Particle Physics, Introduction: averages)."""
    s2 = reduced_chi2(r_cost, n_res, len(names))
    if calibrated:
        s2 = max(s2, 1.0)
    cov_noise = s2 * np.linalg.pinv(j.T @ j)  # pseudo-inverse: a saturated (at-bound)
                                               # parameter has a zero column
    cov_u = cov_noise if model_cov_u is None else cov_noise + model_cov_u
    d = _dp_du(names, u)
    with np.errstate(invalid="ignore", divide="ignore"):
        cov_p = cov_u * np.outer(d, d)
        # both stds as √diag·|dp/du|, so that std ≥ std_noise holds in floating point
        # too (diag(model_cov_u) ≥ 0; √(diag·d²) rounded differently, 1 ulp below)
        std = np.sqrt(np.abs(np.diag(cov_u))) * np.abs(d)
        corr = cov_p / np.outer(std, std)
        std_noise = np.sqrt(np.abs(np.diag(cov_noise))) * np.abs(d)
    return std, corr, std_noise


def correlated_misfit_covariance(j, r, blocks) -> np.ndarray:
    """The covariance of the fitted u that a misfit correlated along each record leaves:
    the sandwich (JᵀJ)⁺ B (JᵀJ)⁺ with B = Σ_blocks Σ_|l|≤L (1 − |l|/(L+1)) Σ_i g_i g_{i+l}ᵀ,
    g_i = r_i J_i, over each block of (lines, lag L) (Newey & West, Econometrica 55,
    1987, 703). The FRF residuals' model error is smooth in frequency, not independent
    from line to line, so the Gauss–Newton covariance, which counts each line as an
    independent datum, understates it; the lag is a mode's half-power bandwidth in lines
    (:func:`misfit_lag_lines`). Blocks after the last (the priors) count with lag 0."""
    a = np.linalg.pinv(j.T @ j)
    g = j * np.asarray(r)[:, None]
    b, start = np.zeros((j.shape[1], j.shape[1])), 0
    spans = list(blocks) + [(g.shape[0] - sum(n for n, _ in blocks), 0)]
    for n, lag in spans:
        gb = g[start:start + n]
        start += n
        b += gb.T @ gb
        for lg in range(1, min(lag, n - 1) + 1):
            c = gb[lg:].T @ gb[:-lg]
            b += (1.0 - lg / (lag + 1.0)) * (c + c.T)
    return a @ b @ a


def misfit_lag_lines(measured: dict, step_hz: float) -> int:
    """The lag of :func:`correlated_misfit_covariance`: the median half-power bandwidth
    2 ζ_k f_k of the stage's measured modes ({key: [[f_Hz, ζ], ...]}) in lines of
    ``step_hz``; 0 without measured modes."""
    bw = [2.0 * z * f for ms in measured.values() for f, z in ms]
    return int(round(float(np.median(bw)) / step_hz)) if bw else 0


def consider_covariance(j, j_consider, std_consider_u) -> np.ndarray:
    """The covariance of the fitted u that parameters θ held fixed but known only to a
    std (``[fit.consider]``) leave: S C_θ Sᵀ with the sensitivity of the minimum to them
    S = ∂û/∂θ = −(JᵀJ)⁺ Jᵀ J_θ (the "consider" covariance: Bierman, Factorization Methods
    for Discrete Sequential Estimation, 1977, Ch. VIII; Tapley, Schutz & Born,
    Statistical Orbit Determination, 2004, Sec. 6.3)."""
    sens = -np.linalg.pinv(j.T @ j) @ j.T @ j_consider
    return sens @ np.diag(np.asarray(std_consider_u) ** 2) @ sens.T


@dataclass
class StageProblem:
    """One stage's least-squares problem: r(u) (with priors), the starts of its local
    fits, the number of data residuals and what the start search found."""

    name: str
    residual: object
    starts: list
    n_data: int
    can_move_modes: bool          # some free parameter is a grid (mode-setting) one
    search: dict
    jacobians: dict = field(default_factory=dict)
    consider: tuple = ()                           # names held fixed, known to a std
    consider_residual: object = None               # [u, θ] ↦ r, θ the considered ones
    consider_u: np.ndarray | None = None           # θ (internal variables)
    consider_std_u: np.ndarray | None = None       # their std (internal variables)
    noise_only: float | None = None                # E[½‖r‖²] of the noise alone (FRF stages)
    blocks: tuple = ()                             # (lines, misfit lag) per FRF record
    functions: tuple = field(init=False)           # compiled(residual), shared by the starts

    def __post_init__(self):
        self.functions = compiled(self.residual)


def _stage_problem(fm: FitModel, spec: Stage, free, state, data, settings: FitSettings,
                   search_starts: bool, progress) -> StageProblem:
    """The residual and the starts of a stage: for an FRF stage the damping start from
    the measured modes (if the damping is first fitted here) and the grid search
    (:mod:`motorjax.fit.search`)."""
    values = {k: float(v) for k, v in state.values.items()}
    search: dict = {}
    if spec.is_running:
        base = stage_residual(fm, spec, data, free, jvals(
            {k: v for k, v in values.items() if k not in free}), settings.frf_averages)
        grid_parts: dict = {}
    else:
        pairs = frf_pairs(data, spec.parts, FIT)
        fitted_before = {n for st in state.stages for n in st["free"]}
        if "damping_ratio" in free:
            search["measured_modes"] = measured_modes(fm, pairs, data.exponential_window_s)
        if search_starts and "damping_ratio" in free and "damping_ratio" not in fitted_before:
            zeta = median_damping(search["measured_modes"])
            p = PARAMETERS["damping_ratio"]
            if zeta is not None and p.lo < zeta < p.hi:
                values["damping_ratio"] = zeta
                search["start_damping_ratio"] = zeta
                progress(f"{spec.name}: damping start {zeta:.4g}, the median of "
                         f"{sum(map(len, search['measured_modes'].values()))} modes identified "
                         "(LSCF)")
        fixed = jvals({k: v for k, v in values.items() if k not in free})
        tau = data.exponential_window_s
        base = stage_residual(fm, spec, data, free, fixed, settings.frf_averages)
        grid_parts = {part: frf_stage_residual(fm, [q for q in pairs if q[0].part == part], free,
                                               fixed, settings.frf_averages, tau)
                      for part in spec.parts if any(q[0].part == part for q in pairs)}
    u0 = internal_values(free, values)
    starts = [u0]
    can_move = any(n in spec.grid for n in free)
    if can_move and search_starts:
        starts, search["grid"] = multi_starts(grid_parts, free, u0, values, spec.grid, STARTS,
                                              progress)
    n_data = int(jax.eval_shape(base, jnp.asarray(u0)).shape[0])
    problem = StageProblem(spec.name, with_prior(base, free, settings.prior), starts, n_data,
                           can_move, search)
    if not spec.is_running:
        band = fm.features.frf_band_hz
        problem.noise_only = sum(frf_noise_cost(coh.data, rec.x, settings.frf_averages,
                                                FRF_SIGMA_LN, band) for rec, coh in pairs)
        measured = search.get("measured_modes") or measured_modes(fm, pairs,
                                                                  data.exponential_window_s)
        problem.blocks = tuple(
            (int(informative_lines(coh.data, rec.x, settings.frf_averages, band).sum()),
             misfit_lag_lines(measured, float(rec.x[1] - rec.x[0]))) for rec, coh in pairs)
        problem.consider = tuple(n for n in settings.consider if n not in free)
    if problem.consider:
        names = [*free, *problem.consider]
        rest = jvals({k: v for k, v in values.items() if k not in names})
        problem.consider_residual = with_prior(
            frf_stage_residual(fm, pairs, names, rest, settings.frf_averages, tau), free,
            settings.prior)
        problem.consider_u = internal_values(problem.consider, values)
        problem.consider_std_u = np.asarray(
            [settings.consider[n] for n in problem.consider]) / np.abs(
            _dp_du(problem.consider, problem.consider_u))
    return problem


def _stage_record(fm: FitModel, stage: StageProblem, free, state, spec: Stage) -> dict:
    """The stage's entry in fit.json: the best start's result, its uncertainties and the
    noise-level test (module docstring)."""
    finals = state.finals
    k_best = int(np.argmin([f.cost for f in finals]))
    st = finals[k_best]
    u = np.asarray(st.u)
    jac = stage.jacobians.get(k_best)
    if jac is None:
        jac = np.asarray(stage.functions[1](jnp.asarray(u)))
    fitted = physical_floats(free, u)
    model_cov, model_error = np.zeros((len(free), len(free))), {}
    d = _dp_du(free, u)
    if stage.consider:
        j_full = np.asarray(jax.jit(jax.jacfwd(stage.consider_residual))(
            jnp.concatenate([jnp.asarray(u), jnp.asarray(stage.consider_u)])))
        model_cov += consider_covariance(jac, j_full[:, len(free):], stage.consider_std_u)
        model_error["consider"] = {n: float(np.sqrt(max(model_cov[i, i], 0.0)) * abs(d[i]))
                                   for i, n in enumerate(free)}
    earlier = [z for s in state.stages
               for z in distinct_damping(s["search"].get("measured_modes", {}))]
    zeta_error = None if "damping_ratio" not in free else mean_damping_error(
        distinct_damping(stage.search.get("measured_modes", {})), earlier)
    if zeta_error is not None:
        i = free.index("damping_ratio")
        model_cov[i, i] += (zeta_error / d[i]) ** 2
        model_error["damping_scatter"] = zeta_error
    if stage.blocks:
        r = np.asarray(stage.functions[0](jnp.asarray(u)))
        hac = correlated_misfit_covariance(jac, r, stage.blocks)
        model_cov += hac
        model_error["correlated_misfit"] = {n: float(np.sqrt(max(hac[i, i], 0.0)) * abs(d[i]))
                                            for i, n in enumerate(free)}
    calibrated = not spec.is_running
    std, corr, std_noise = _covariance(jac, st.cost, jac.shape[0], free, u, model_cov,
                                       calibrated=calibrated)
    at_bound = [n for n in free if PARAMETERS[n].at_bound(fitted[n])]
    # an effect's field at the lower end of a range that starts at its null value: the
    # data prefer the effect absent (a welded joint), a constrained minimum, not a failure
    at_null = [n for n in at_bound if PARAMETERS[n].null_is_lower_bound
               and fitted[n] < PARAMETERS[n].lo * 10]
    at_bound = [n for n in at_bound if n not in at_null]
    unseen = [n for i, n in enumerate(free) if not np.any(jac[:, i]) and n not in at_null]
    std = [None if n in at_bound or n in at_null or n in unseen or not np.isfinite(v)
           else float(v) for n, v in zip(free, std)]
    noise = 0.5 * stage.n_data
    ratio = st.cost / noise if calibrated else None
    return {
        "stage": stage.name, "free": free, "iterations": sum(f.iteration for f in finals),
        "converged": st.converged, "reason": st.reason, "cost_before": st.history[0]["cost"],
        "cost_after": st.cost, "evaluations": sum(f.evaluations for f in finals),
        "jacobians": sum(f.jacobians for f in finals), "at_bound": at_bound, "at_null": at_null,
        "unseen": unseen,
        "std": dict(zip(free, std)),
        "std_noise": {n: float(v) if np.isfinite(v) else None for n, v in zip(free, std_noise)},
        "model_error": model_error,
        # undefined correlations (a parameter the data do not see) stay null, not 0
        "correlation": [[float(c) if np.isfinite(c) else None for c in row] for row in corr],
        "n_residuals": stage.n_data, "noise_level": noise if calibrated else None,
        "noise_only_level": stage.noise_only,
        "noise_ratio": ratio, "diagnosis": _misfit_diagnosis(stage, finals) if calibrated else None,
        "starts": [{"cost": f.cost, "iterations": f.iteration, "converged": f.converged}
                   for f in finals], "best_start": k_best, "search": stage.search,
        "mode_pairs": mode_pairs(fm, ("housing",) if spec.is_running else spec.parts,
                                 {**state.values, **fitted}),
        "splits": determined_combinations(free, fitted, dict(zip(free, std)), [
            [float(c) if np.isfinite(c) else None for c in row] for row in corr])}


def _misfit_diagnosis(stage: StageProblem, finals) -> str:
    """What a cost above the noise level points to: a model class that cannot fit, or a
    wrong minimum (read only when the noise-level test fails)."""
    costs = sorted(f.cost for f in finals)
    if not stage.can_move_modes:
        return ("no free parameter of this stage moves the modes, so no start can pair them "
                "differently: the model class cannot fit these data (model-form error)")
    if costs[-1] <= 1.01 * costs[0]:
        return (f"all {len(costs)} starts end in the same minimum: the model class cannot fit "
                "these data (model-form error), not a wrong minimum")
    return (f"the starts end in different minima (costs {', '.join(f'{c:.4g}' for c in costs)}): "
            "a wrong minimum is possible; widen the search or check the data")


def fit(cfg, data, *, settings: FitSettings | None = None, out_dir=None, resume: bool = False,
        search: bool = True, progress=print, damping: dict | None = None) -> FitResult:
    """Update the model of ``cfg`` to the measurement set ``data`` (module docstring).

    search: False fits locally from the start values alone (no grid search, no
    multi-start, no damping start from the measured modes), e.g. to measure the
    model-form floor from a start at a known truth.
    out_dir: where ``.checkpoint.json`` is written after every iteration (None: no
    checkpoints); resume: continue from that checkpoint.
    damping: structure → :class:`ModeDamping` measured before (a refit keeps the modes
    its base fit identified); the job identifies the others' (per_mode).
    """
    t0 = time.perf_counter()
    settings = settings or cfg.fit or FitSettings()
    plan = stages_to_run(cfg, settings, data)
    fm = FitModel.from_config(cfg)
    per_mode = settings.damping == "per_mode"
    if per_mode and damping:
        fm = fm.with_damping(damping)
    initial = start_values(fm, settings)
    table = parameter_table(cfg)
    for name in settings.free:
        effect = effect_of(name)
        if name not in table:
            raise FitError(f"fit.free has {name!r} but the config does not switch the effect "
                           f"on: add an [effects.{effect}] table (its values are the start)")
        PARAMETERS[name].to_internal(initial[name])        # bounds check, clear error
    state = FitCheckpoint(dict(initial), {k: v.to_json() for k, v in fm.damping.items()
                                          if v is not None})
    if resume and out_dir is None:
        raise FitError("resume needs the output folder that holds the checkpoint")
    if resume and (Path(out_dir) / CHECKPOINT).exists():
        state = FitCheckpoint.read(out_dir)
        progress(f"resuming at stage {state.stage + 1}")
    elif resume:
        progress(f"no checkpoint {Path(out_dir) / CHECKPOINT} (stopped before its first "
                 "iteration): starting from the beginning")

    def save(**replace):
        if out_dir is not None:
            state.write(out_dir, **replace)

    fm = fm.with_damping(damping_from_json(state.damping))
    before = metrics(FitModel.from_config(cfg), jvals(initial), data, settings.frf_averages)
    for i_stage, stage_spec, free in plan:
        if i_stage < state.stage:
            continue
        if per_mode and not stage_spec.is_running:
            found = identify_stage_modes(fm, stage_spec, data, state.values,
                                         look_at_model=bool(state.stages))
            for part, md in found.items():
                progress(f"{stage_spec.name}: {len(md.modes)} measured modes of {part} (LSCF, "
                         f"paired by {md.rule}): " + ", ".join(
                             f"{m.frequency_hz:.1f} Hz ζ {m.damping_ratio:.4f}" for m in md.modes))
                state.damping[part] = md.to_json()
            fm = fm.with_damping(found)
        if per_mode and stage_spec.is_running:
            fm = with_housing_damping(fm, state.values)
            if fm.damping.get("housing") is not None:
                state.damping["housing"] = fm.damping["housing"].to_json()
        stage = _stage_problem(fm, stage_spec, free, state, data, settings, search, progress)
        stage_t0 = time.perf_counter()

        def report(st, name=stage_spec.name):
            progress(f"{name}: start {state.start + 1}/{len(stage.starts)}, iteration "
                     f"{st.iteration}, cost {st.cost:.6g}, {st.evaluations} evaluations, "
                     f"{st.jacobians} Jacobians, {time.perf_counter() - stage_t0:.1f} s")

        progress(f"{stage_spec.name}: fitting {free} from {len(stage.starts)} start(s)")
        while state.start < len(stage.starts):
            try:
                st, jac = levenberg_marquardt(stage.residual, stage.starts[state.start],
                                              max_iterations=settings.max_iterations,
                                              tol=settings.tolerance,
                                              edm_tol=settings.edm_tolerance,
                                              resume=state.lm, progress=report,
                                              checkpoint=lambda st, i=i_stage: save(
                                                  stage=i, lm=st),
                                              functions=stage.functions)
            except NonFiniteError as exc:
                names = [free[k] for k in exc.columns]
                raise FitError(f"stage {stage_spec.name}, start {state.start + 1}: {exc}"
                               f"{f' (parameters {names})' if names else ''}; the fit stops "
                               "here, its checkpoint is kept") from None
            stage.jacobians[state.start] = np.asarray(jac)
            state.finals.append(st)
            state.next_start()
            save(stage=i_stage)
        record = _stage_record(fm, stage, free, state, stage_spec)
        best = min(state.finals, key=lambda f: f.cost)
        for name in record["at_null"]:
            progress(f"{stage_spec.name}: {name} ended at its null end: refitting with it held "
                     f"at its start {initial[name]:.4g} {PARAMETERS[name].unit}")
            record.setdefault("null_evidence", {})[name] = null_evidence(
                stage, free, best.u, best.cost, name, initial[name], settings)
        state.next_stage(i_stage, record, physical_floats(free, best.u))
        save()
    final = {k: float(v) for k, v in state.values.items()}
    if per_mode and fm.damping.get("housing") is None:    # no running stage carried it
        fm = with_housing_damping(fm, final)
        if fm.damping.get("housing") is not None:
            state.damping["housing"] = fm.damping["housing"].to_json()
    after = metrics(fm, jvals(final), data, settings.frf_averages)
    std_of, noise_of = {}, {}
    for s in state.stages:
        std_of.update(s["std"])
        noise_of.update({n: s["std_noise"][n] if s["std"][n] is not None else None
                         for n in s["free"]})
    params = {n: {"value": final[n], "unit": PARAMETERS[n].unit, "initial": initial[n],
                  "std": std_of.get(n), "std_noise": noise_of.get(n)} for n in settings.free}
    msgs = []
    for s in state.stages:
        if not s["converged"]:
            msgs.append(f"stage {s['stage']} did not converge: {s['reason']}")
        if s["at_bound"]:
            msgs.append(f"stage {s['stage']}: {s['at_bound']} ended at a bound")
        for name, ev in s.get("null_evidence", {}).items():
            held = f"held at its start {ev['held_at']:.4g} the stage fits " \
                   f"{'worse' if ev['likelihood_ratio'] > 0 else 'as well'} (likelihood ratio " \
                   f"{ev['likelihood_ratio']:.3g}, 95 % level {NULL_LR_LEVEL})"
            msgs.append(f"stage {s['stage']}: {name} ended at the effect's null end of its range; "
                        + (f"the data prefer the effect absent: {held}" if ev["prefer_absent"]
                           else f"the data do not determine it: {held}"))
        for sp in s.get("splits", []):
            msgs.append(f"stage {s['stage']}: the data determine {combination_text(sp['determined'])}"
                        f" (±{100 * sp['determined']['std']:.2g} %), not "
                        f"{combination_text(sp['undetermined'])} "
                        f"(±{100 * sp['undetermined']['std']:.2g} %; ρ = {sp['correlation']:+.3f})")
        if s.get("unseen"):
            msgs.append(f"stage {s['stage']}: the data do not determine {s['unseen']} (zero "
                        "sensitivity): their std and correlations are null")
        if s["noise_ratio"] is not None and s["noise_ratio"] > NOISE_RATIO_LIMIT:
            msgs.append(f"stage {s['stage']}: cost {s['cost_after']:.4g} is {s['noise_ratio']:.1f}× "
                        f"the noise level {s['noise_level']:.4g} (limit {NOISE_RATIO_LIMIT}): "
                        f"{s['diagnosis']}")
    converged = all(s["converged"] and not s["at_bound"] and (
        s["noise_ratio"] is None or s["noise_ratio"] <= NOISE_RATIO_LIMIT) for s in state.stages)
    return FitResult(params, {k: {"before": before[k], "after": after.get(k)} for k in before},
                     converged, sum(s["iterations"] for s in state.stages),
                     time.perf_counter() - t0, state.stages, msgs, state.damping,
                     frf_noise_floor(cfg, data, settings.frf_averages))
