"""EM order lines that do not depend on the motor's unknown force phases.

The armature forces of EM order n reach a sensor as the sum of the armatures' own
transfer paths, R_n = A_n Σ_k e^{iφ_{n,k}} H_k(ω_n). The phases φ_{n,k} are a real
motor's own (winding, air gap, magnet placement) and one accelerometer cannot measure
them: on the Atlas model, three phase draws move the 6X–18X lines at 10000 RPM by up to
14 dB at fixed amplitudes (docs/theory/updating.md). A model that uses its own draw fits A_n to
its draw's interference, not to the motor's.

With the phases uniform and independent (the thesis' assumption, Section 4.3.1), the
line's expected power is the incoherent sum, and its spread is known from the same
paths (a sum of random phasors; Goodman, Statistical Optics, 2nd ed., 2015, Sec. 3.10):

    E|R_n|² = A_n² S_n,   S_n = Σ_k |H_k(ω_n)|²,
    Var|R_n|² = A_n⁴ (S_n² − Σ_k |H_k(ω_n)|⁴).

:func:`em_lines` measures |H_k|² as the line power of one simulation per armature
(armature k alone, every order at 1 N, no unbalance; the estimator of
:mod:`motorjax.fit.features`), at a target's speed and sensor, with the structure
of the values it is given. A feature's EM power C_{f,n} = Σ_k |H_k|² sums the orders
whose line falls in the feature's window (an order line, a resonance band, the overall
level). The model's feature is then

    L_f = 10 log10(P_f⁰ + Σ_n A_n² C_{f,n} + P_floor) + b_f,

P_f⁰ the feature's simulated power with each EM line's window taken from the motor
simulated once with the EM amplitudes at zero (:meth:`EMLines.line_change`): the rest of
the feature keeps the lines the EM orders make with the shaft's through the bearings
(6X ± 1X, …), which a motor without EM forces would lose. b_f ≤ 0 is the mean of the
level below the level of the mean power: a measured dB level is one draw of L_f, and
for many equal paths it lies 2.51 dB under 10 log10 E[P] on average (Goodman 2015), so
an amplitude fitted to 10 log10 E[P] alone would come out 25 % low. The level's spread over
the phases, σ_f [dB], is the standard deviation of L_f over 2000 phase draws at the
values given (:func:`phase_spread_db`); the fit adds it to the feature's σ in
quadrature, so that an order whose interference the data cannot know weighs as little
as it should, and the fitted amplitudes' std carry it.

The other features, the lines the EM orders make with the shaft's and with each other
through the bearings (9X = 8X + 1X, 14X = 8X + 6X, …), move with the phases too. They
take the model's own draw shifted to the mean level over :data:`SPREAD_DRAWS`
simulated draws, d_f = mean_i L_f(φ_i) − L_f(φ_own), and the draws' spread as their σ
(:func:`draw_statistics_db`, the mean's own error in quadrature). The own draw alone
would pull the amplitudes to its interference: on the Atlas model it lies 2.9σ and
3.0σ under the mean at 9X and 14X at 10000 RPM (bench/em_phases.py), a fade the 8X
amplitude, which feeds both, would make up
(docs/decisions/0014-intermodulation-lines-at-the-draws-mean.md).

Superposition holds where the bearings are linear about their loaded state: two
armatures simulated alone and together, in and out of phase, give |H₁ + H₂|² +
|H₁ − H₂|² = 2(|H₁|² + |H₂|²) to 0.1 % at 10000 RPM (tests/test_em_incoherent.py).
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from motorjax.fit.features import LINE_HALF_WIDTH_HZ, line_levels, line_power, \
    spectrum_features
from motorjax.effects import is_null
from motorjax.parameters import PARAMETERS
from motorjax.simulate import record_lengths, static_equilibrium, steady_state

PHASE_DRAWS = 2000     # phase draws of the line spread (closed-form paths: cheap)
SPREAD_DRAWS = 8       # simulated phase draws of the other features' spread
PHASE_SEED = 2026


@dataclass(frozen=True)
class EMLines:
    """The armatures' line powers of each EM order at one speed and sensor: ``powers``
    {order name: (n_armatures,) |H_k|² [(m/s²)²/N²]}, ``members`` {feature: order
    names whose line it holds}, ``sigma_db`` {feature: σ_f [dB]}, ``bias_db`` {feature:
    b_f [dB]}, ``freq_hz`` {order name: f_n [Hz]}, ``unforced`` {order name: the
    line's power without EM forces [(m/s²)²]} and ``offset_db`` {feature that holds no
    EM line: d_f [dB]} (module docstring)."""

    powers: dict
    members: dict
    sigma_db: dict
    bias_db: dict
    freq_hz: dict
    unforced: dict
    offset_db: dict = field(default_factory=dict)

    def power(self, feature: str, amplitudes: dict):
        """Σ_n A_n² C_{f,n} [(m/s²)²] of ``feature``; ``amplitudes`` {order name: A_n}."""
        return sum(amplitudes[n] ** 2 * float(np.sum(self.powers[n]))
                   for n in self.members.get(feature, ()))

    def line_change(self, feature: str, f, amp, amplitudes: dict):
        """ΔP_f [(m/s²)²]: in each EM line window of ``feature``, the model's own phase
        draw's power (spectrum ``amp``) replaced by the phase-free one, the line
        without EM forces plus A_n² S_n. The rest of the feature, the EM orders'
        intermodulation lines with the shaft's among them, stays the simulated one."""
        return sum(self.unforced[n] + amplitudes[n] ** 2 * float(np.sum(self.powers[n]))
                   - line_power(f, amp, self.freq_hz[n])
                   for n in self.members.get(feature, ()))


def order_frequencies_hz(forcing, rpm: float) -> dict:
    """{order name: f_n [Hz]} of an EM forcing at a speed."""
    w = np.asarray(forcing.angular_frequencies(2 * np.pi * rpm / 60.0))
    return {n: float(wi / (2 * np.pi)) for n, wi in zip(forcing.names, w)}


def feature_windows(target, shaft_hz: float) -> dict:
    """{feature: (lo, hi) [Hz]} of a target's line and band features."""
    out = {}
    for k in target.feature_set.orders:
        c = k * shaft_hz
        out[f"order {k}X"] = (c - LINE_HALF_WIDTH_HZ, c + LINE_HALF_WIDTH_HZ)
    for lo, hi in target.feature_set.resonance_bands_hz:
        out[f"band {lo:.0f}-{hi:.0f} Hz"] = (lo, hi)
    lo, hi = target.feature_set.overall_hz
    out[f"overall {lo:.0f}-{hi:.0f} Hz"] = (lo, hi)
    for name, c in target.lines_hz.items():
        out[name] = (c - LINE_HALF_WIDTH_HZ, c + LINE_HALF_WIDTH_HZ)
    return {k: v for k, v in out.items() if k in target.features}


def simulate_spectrum(motor, target):
    """(f, A) [Hz, m/s² peak] of the motor at the target's speed and sensor, on the
    target's grid (:func:`motorjax.fit.job.model_features_at`'s integration)."""
    motor = motor.with_channel(target.sensor)
    freq = np.fft.rfftfreq(record_lengths(motor)[1], 1.0 / motor.settings.sample_hz)
    y0 = jax.lax.stop_gradient(static_equilibrium(motor))
    res = steady_state(motor, target.rpm, y0=y0)
    return freq[:target.n_freq], np.asarray(res.amplitude)[:target.n_freq]


_LEAVES = {"armature_factors": lambda m: m.excitation.armature_factors,
           "excitation": lambda m: m.excitation}


def simulate_spectra(motor, target, leaf: str, batch):
    """(f, A (n, n_freq)): :func:`simulate_spectrum` of the motor with its excitation's
    ``leaf`` ("armature_factors", or the whole "excitation") set to each of ``batch``
    (n, …: a pytree of stacked leaves for the excitation), in one
    vmapped integration from the motor's static equilibrium (the EM forces, all that a
    batch changes, do not enter it)."""
    motor = motor.with_channel(target.sensor)
    freq = np.fft.rfftfreq(record_lengths(motor)[1], 1.0 / motor.settings.sample_hz)
    amps = _batched_amplitudes(motor, jnp.asarray(target.rpm, jnp.float64),
                               static_equilibrium(motor), batch, leaf)
    return freq[:target.n_freq], np.asarray(amps)[:, :target.n_freq]


@eqx.filter_jit
def _batched_amplitudes(motor, rpm, y0, batch, leaf: str):
    def one(value):
        m = eqx.tree_at(_LEAVES[leaf], motor, value, is_leaf=lambda x: x is None)
        return steady_state(m, rpm, y0=y0).amplitude
    return jax.vmap(one)(batch)


def armature_line_powers(fm, values: dict, target) -> dict:
    """{order name: (n_armatures,) |H_k(ω_n)|²}: one simulation per armature k (it
    alone, every order at 1 N, the unbalance at zero) at the target's speed and
    sensor, each line's power by :func:`motorjax.fit.features.line_power`."""
    motor = PARAMETERS["unbalance_kg_m"].write(fm.motor_at(values), 0.0)
    ex = motor.excitation
    n_orders, n_arm = ex.phases.shape
    motor = eqx.tree_at(lambda m: m.excitation.amplitudes, motor, jnp.ones(n_orders))
    motor = eqx.tree_at(lambda m: m.excitation.phases, motor, jnp.zeros((n_orders, n_arm)))
    freq_hz = order_frequencies_hz(ex, target.rpm)
    alone = jnp.stack([jnp.zeros((n_orders, n_arm)).at[:, k].set(1.0) for k in range(n_arm)])
    f, amps = simulate_spectra(motor, target, "armature_factors", alone)
    return {n: np.array([float(line_power(f, a, freq_hz[n])) for a in amps])
            for n in ex.names}


_CACHE: dict = {}


def em_lines(fm, values: dict, target) -> EMLines:
    """The :class:`EMLines` of a target for the structure of ``values`` (parameters
    that set the running forces have no place in them: the EM amplitudes and the
    unbalance are the config's, at which the spreads and the unforced lines are
    taken), kept per model (:func:`model_key`), values, speed and sensor, since a fit's
    metrics and a diagnosis ask for the same ones many times: its every candidate's
    refit is a model of its own with the same EM lines."""
    key = (*model_key(fm, values), target.rpm, target.sensor, target.n_freq,
           tuple(sorted(target.features)))
    if key not in _CACHE:
        _CACHE[key] = _em_lines(fm, values, target)
    return _CACHE[key]


def model_key(fm, values: dict) -> tuple:
    """(config, measured damping, values) as text and numbers that fix the motor
    ``fm.motor_at(values)``: the config without the effects at their null (every null
    field a concrete zero in ``values`` or, where ``values`` lacks it, in the config),
    which leave the model untouched bit for bit (:func:`motorjax.effects.is_null`), and
    ``values`` without those effects' fields. A diagnosis' candidate, switched on at
    its null, so keeps the model class's key."""
    null = {n for n, e in fm.cfg.effects.items()
            if is_null(*(values.get(f"{n}.{f}", getattr(e, f)) for f in e.null_fields))}
    cfg = dataclasses.replace(fm.cfg, effects={n: e for n, e in fm.cfg.effects.items()
                                               if n not in null})
    damping = json.dumps({part: d.to_json() for part, d in sorted(fm.damping.items())
                          if d is not None}, sort_keys=True, default=float)
    kept = tuple(sorted((k, float(v)) for k, v in values.items()
                        if k.split(".", 1)[0] not in null))
    text = json.dumps(dataclasses.asdict(cfg), sort_keys=True,
                      default=lambda o: o.tolist() if hasattr(o, "tolist") else str(o))
    return text, damping, kept


def _em_lines(fm, values: dict, target) -> EMLines:
    powers = armature_line_powers(fm, values, target)
    freq_hz = order_frequencies_hz(fm.motor.excitation, target.rpm)
    windows = feature_windows(target, target.rpm / 60.0)
    members = {f: tuple(n for n, c in freq_hz.items() if lo - 1e-9 <= c <= hi + 1e-9)
               for f, (lo, hi) in windows.items()}
    members = {f: m for f, m in members.items() if m}
    motor = fm.motor_at(values)
    ex = motor.excitation
    draws = [eqx.tree_at(lambda e: e.phases, ex, jax.random.uniform(
        jax.random.PRNGKey(PHASE_SEED + i), ex.phases.shape, jnp.float64, 0.0, 2 * jnp.pi))
        for i in range(SPREAD_DRAWS)]
    unforced_ex = eqx.tree_at(lambda e: e.amplitudes, ex, jnp.zeros_like(ex.amplitudes))
    f, amps = simulate_spectra(motor, target, "excitation",
                               jax.tree.map(lambda *x: jnp.stack(x), ex, unforced_ex, *draws))
    amp = amps[0]
    unforced = {n: float(line_power(f, amps[1], c)) for n, c in freq_hz.items()}
    lines = EMLines(powers, members, {}, {}, freq_hz, unforced)
    sigma, offset = draw_statistics_db(f, amp, amps[2:], target)
    spread = phase_spread_db(lines, f, amp, em_amplitudes(fm, values), target)
    sigma.update({k: s for k, (s, _) in spread.items()})
    return EMLines(powers, members, sigma, {k: b for k, (_, b) in spread.items()}, freq_hz,
                   unforced, {k: d for k, d in offset.items() if k not in members})


def draw_statistics_db(f, own, spectra, target) -> tuple[dict, dict]:
    """({feature: σ [dB]}, {feature: d [dB]}) of every spectrum feature over ``spectra``
    simulated with phases drawn anew (uniform per armature and order,
    :data:`SPREAD_DRAWS` of them): σ the draws' standard deviation with the error of
    their mean in quadrature, σ_draws·√(1 + 1/draws), and d = mean_i L_i − L_own the
    shift from the model's own draw (spectrum ``own``) to the draws' mean level (module
    docstring). The unbalance's lines do not move (σ = d = 0)."""
    shaft = target.rpm / 60.0

    def levels(amp):
        feats = spectrum_features(f, amp, shaft, target.spacing_hz, target.floor_power,
                                  target.feature_set)
        feats.update(line_levels(f, amp, target.lines_hz, target.floor_power))
        return {k: float(v) for k, v in feats.items() if k in target.features}

    mine = levels(own)
    names = sorted(mine)
    drawn = np.asarray([[d[k] for k in names] for d in map(levels, spectra)])
    sigma = np.std(drawn, axis=0, ddof=1) * np.sqrt(1.0 + 1.0 / len(spectra))
    shift = drawn.mean(axis=0) - np.asarray([mine[k] for k in names])
    return dict(zip(names, map(float, sigma))), dict(zip(names, map(float, shift)))


def phase_spread_db(lines: EMLines, f, amp, amplitudes: dict, target) -> dict:
    """{feature: (σ_f, b_f) [dB]} of each EM line feature over uniform phase draws
    (:func:`level_spread_db`) at the EM ``amplitudes``; P_f⁰ is the feature's power in
    the simulated spectrum ``amp`` without its EM lines (:meth:`EMLines.line_change`
    with every A_n at zero)."""
    windows = feature_windows(target, target.rpm / 60.0)
    amps = {n: float(a) for n, a in amplitudes.items()}
    zero = dict.fromkeys(amps, 0.0)
    out = {}
    for feat, orders in lines.members.items():
        lo, hi = windows[feat]
        p0 = float(np.sum(amp[(f >= lo - 1e-9) & (f <= hi + 1e-9)] ** 2)
                   + lines.line_change(feat, f, amp, zero))
        out[feat] = level_spread_db(max(p0, 0.0) + target.floor_power,
                                    [amps[n] ** 2 * lines.powers[n] for n in orders])
    return out


def level_spread_db(fixed_power: float, powers: list) -> tuple[float, float]:
    """(σ, b) [dB] of L = 10 log10(P₀ + Σ_n |Σ_k a_{n,k} e^{iφ_{n,k}}|²) over independent
    uniform phases φ (:data:`PHASE_DRAWS` draws, seeded): P₀ the phase-free power,
    ``powers`` one array a²_{n,k} per line; σ its standard deviation and b = E[L] −
    10 log10 E[P] the level's mean below the mean power's, E[P] = P₀ + Σ a². Many equal
    phasors give the exponential law of a speckle intensity: σ = (10/ln 10)·π/√6 =
    5.57 dB and b = −(10/ln 10)·γ = −2.51 dB, γ Euler's constant (Goodman 2015,
    Sec. 3.10)."""
    rng = np.random.default_rng(PHASE_SEED)
    total = np.full(PHASE_DRAWS, float(fixed_power))
    mean = float(fixed_power)
    for p in powers:
        a = np.sqrt(np.asarray(p, dtype=float))
        total += np.abs(np.exp(2j * np.pi * rng.random((PHASE_DRAWS, a.size))) @ a) ** 2
        mean += float(np.sum(a ** 2))
    level = 10 * np.log10(total)
    return float(np.std(level)), float(np.mean(level) - 10 * np.log10(mean))


def em_amplitudes(fm, values: dict) -> dict:
    """{order name: A_n} at ``values`` (the configured amplitude where not given)."""
    ex = fm.motor.excitation
    return {n: values.get(f"{n}_n", a) for n, a in zip(ex.names, jnp.asarray(ex.amplitudes))}

