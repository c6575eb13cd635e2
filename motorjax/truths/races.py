"""Race faults of the rig's running twin, made otherwise than the effect library's.

**A spall** (:class:`OuterRaceSpall`, :class:`InnerRaceSpall`): material missing over an
arc of length L = 2a and depth d, flat-bottomed. A ball of radius r_b rolling over it
rests on the nearer edge until it reaches the floor, so its centre drops, at arc
position x from the spall's centre and e = a − |x| inside the nearer edge, by

    h(x) = min(d, r_b − √(r_b² − e²))   for e > 0,   0 outside,

the entry and exit of the ball's path following its radius; a spall shorter than
2√(2 r_b d) is bridged, the ball never reaching the floor (Sawalhi & Randall, MSSP 22,
2008, Part I, Sec. 3; Ahmadi, Petersen & Howard, MSSP 52–53, 2015, on the finite size of
the rolling element). The race is taken as flat over the spall (L ≪ the race radius).
The contact is not a point: its load spreads over the Hertz contact's half-width b in
the rolling direction with the semi-elliptical pressure √(1 − (s/b)²), and the
deflection the contact loses is the pressure-weighted mean of h over it (Gauss–Chebyshev
quadrature of the second kind). The spall relieves the balls: −h is added to each
ball's deflection, where the candidate's bump (:mod:`motorjax.effects.outer_race_defect`)
adds a smooth positive interference. Their ball-pass lines can still look alike, which is
what the diagnosis is judged on.

**A waviness spectrum** (:class:`WavinessSpectrum`): Σ_n a_n cos(n θ + φ_n) over many
orders n with their own phases (θ − ψ on the inner race, ψ the shaft angle), against the
candidate's single order (:mod:`motorjax.effects.race_waviness`).

**An oversized ball** (:class:`BallSizeVariation`, a cause outside the library): ball j's
diameter exceeds the others' by Δ, which adds Δ to its interference wherever it is
(both contacts together: the races' radial gap takes the whole diameter). The ball
carries more load each time the cage brings it through the load zone, a line at the
cage frequency and its harmonics, for which the library has no candidate (the balls of one
grade-G10 lot differ in diameter by about 0.5 µm, ISO 3290-1; a ball from another lot,
or wear, gives more).

Each mechanism gives both bearings the same profile structure (zero where it does not
act), so that they stay one vmapped batch.
"""

from __future__ import annotations

import math
from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from motorjax.bearing.contact import HertzBearing
from motorjax.effects.base import BOTH, bearing_index
from motorjax.errors import InputError

CONTACT_POINTS = 9           # quadrature points over the contact's width


def contact_quadrature(n: int = CONTACT_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """(ξ_i, w_i): Gauss–Chebyshev points of the second kind on [−1, 1] and their
    weights for the semi-elliptical pressure √(1 − ξ²), normalised to sum 1:
    ξ_i = cos(iπ/(n+1)), w_i ∝ sin²(iπ/(n+1))."""
    t = np.arange(1, n + 1) * np.pi / (n + 1)
    w = np.sin(t) ** 2
    return np.cos(t), w / w.sum()


def ball_drop(x, depth, half_length, ball_radius):
    """h(x) [m]: the drop of a ball's centre at arc position x [m] from a spall's centre
    (module docstring), 0 outside the spall."""
    e = half_length - jnp.abs(x)
    inside = e > 0
    e = jnp.where(inside, jnp.minimum(e, ball_radius), 0.0)
    bridged = ball_radius - jnp.sqrt(ball_radius**2 - e**2)
    return jnp.where(inside, jnp.minimum(depth, bridged), 0.0)


def wrapped(angle):
    """``angle`` wrapped into (−π, π]."""
    return jnp.arctan2(jnp.sin(angle), jnp.cos(angle))


class SpallProfile(eqx.Module):
    """−(the contact-averaged drop) [m] of each ball over a spall (module docstring):
    centre ``centre`` [rad] on the ring (turning with the shaft when ``turning``), on a
    race whose contact circle has radius ``race_radius``."""

    depth: jax.Array
    centre: jax.Array
    half_length: jax.Array
    ball_radius: jax.Array
    race_radius: jax.Array
    contact_half_width: jax.Array
    turning: bool = eqx.field(static=True, default=False)

    def __call__(self, theta, shaft_angle, cage_angle):
        angle = theta - self.centre - (shaft_angle if self.turning else 0.0)
        x = self.race_radius * wrapped(angle)
        xi, w = contact_quadrature()
        h = ball_drop(x[..., None] + self.contact_half_width * xi, self.depth,
                      self.half_length, self.ball_radius)
        return -jnp.sum(h * w, axis=-1)


class WavinessProfile(eqx.Module):
    """Σ_n a_n cos(n θ + φ_n) [m] (``turning``: of θ − ψ) over the orders ``waves``."""

    amplitudes: jax.Array
    phases: jax.Array
    waves: tuple = eqx.field(static=True)
    turning: bool = eqx.field(static=True, default=False)

    def __call__(self, theta, shaft_angle, cage_angle):
        angle = theta - shaft_angle if self.turning else theta
        n = np.asarray(self.waves, dtype=np.float64)
        return jnp.sum(self.amplitudes[:, None] * jnp.cos(n[:, None] * angle[None, :]
                                                         + self.phases[:, None]), axis=0)


class TruthRaces(eqx.Module):
    """A bearing's race profile: the config's (a
    :class:`~motorjax.bearing.contact.RaceProfile`, or None for round races) plus a
    truth mechanism's, each a function of (ball angles, shaft angle, cage angle)."""

    base: eqx.Module | None
    extra: eqx.Module

    def __call__(self, theta, shaft_angle, cage_angle):
        out = self.extra(theta, shaft_angle, cage_angle)
        return out if self.base is None else out + self.base(theta, shaft_angle, cage_angle)


def with_truth_races(model, which: str, profile_of, mechanism: str):
    """``model`` whose bearings ``which`` (a bearing name or "both") carry the profile
    ``profile_of(bearing, True)`` on top of their own, the others ``profile_of(bearing,
    False)`` (the same structure at zero amplitude)."""
    if which != BOTH and which not in model.bearing_names:
        raise InputError(f"truth mechanism {mechanism}: bearing {which!r}; expected one of "
                         f"{list(model.bearing_names)} or {BOTH!r}")
    acting = bearing_index(which, model.bearing_names)
    bearings = []
    for i, b in enumerate(model.bearings):
        if not isinstance(b, HertzBearing):
            raise InputError(f"truth mechanism {mechanism}: needs Hertz bearings; bearing "
                             f"{model.bearing_names[i]} is a {type(b).__name__}")
        races = TruthRaces(b.races, profile_of(b, i in acting))
        bearings.append(eqx.tree_at(lambda x: x.races, b, races, is_leaf=lambda x: x is None))
    return eqx.tree_at(lambda m: m.bearings, model, tuple(bearings))


def _f64(x) -> jax.Array:
    return jnp.asarray(x, dtype=jnp.float64)


def check_length(module, name: str, non_negative: bool = False):
    """An InputError naming ``module``'s field ``name`` unless it is a finite length
    [m] (and ≥ 0 if ``non_negative``)."""
    value = getattr(module, name)
    if not (isinstance(value, (int, float)) and math.isfinite(value)
            and (value >= 0 or not non_negative)):
        raise InputError(f"{type(module).__name__}.{name} = {value!r}: expected a finite "
                         f"length{' ≥ 0' if non_negative else ''} [m]")


class _Spall(eqx.Module):
    """A spall of ``depth_m`` and arc length ``length_m`` at ``angle_rad`` on one race
    of ``bearing`` (module docstring); ``contact_half_width_m``: the Hertz contact's
    half-width b in the rolling direction (0.1 mm: a 6202's ball contacts under
    50–300 N, Harris & Kotzalas, Rolling Bearing Analysis, 2007, Ch. 6)."""

    depth_m: float
    length_m: float
    angle_rad: float
    contact_half_width_m: float = 1e-4
    bearing: str = eqx.field(static=True, default="KT")

    turning: ClassVar[bool] = False     # on the inner race, turning with the shaft

    def __check_init__(self):
        for name in ("depth_m", "length_m", "contact_half_width_m"):
            check_length(self, name, non_negative=True)

    def apply(self, model):
        def profile_of(b, acting):
            circles = b.circles()
            radius = circles.inner_radius if self.turning else circles.outer_radius
            return SpallProfile(_f64(self.depth_m if acting else 0.0), _f64(self.angle_rad),
                                _f64(self.length_m / 2), _f64(b.ball_radius), _f64(radius),
                                _f64(self.contact_half_width_m), turning=self.turning)
        return with_truth_races(model, self.bearing, profile_of, type(self).__name__)


class OuterRaceSpall(_Spall):
    """A spall on the fixed outer race (default at −π/2: the bottom of the race, in the
    load zone under gravity, where the candidate's bump sits)."""

    angle_rad: float = -math.pi / 2


class InnerRaceSpall(_Spall):
    """A spall on the inner race, turning with the shaft (at ``angle_rad`` on the ring)."""

    angle_rad: float = 0.0
    turning: ClassVar[bool] = True


class WavinessSpectrum(eqx.Module):
    """Waviness of orders ``waves`` with amplitudes ``amplitudes_m`` [m] and phases
    ``phases_rad`` on the ``race`` ("outer" or "inner") of ``bearing`` (a name or
    "both"); :func:`drawn_waviness` draws one."""

    amplitudes_m: tuple
    waves: tuple
    phases_rad: tuple
    race: str = eqx.field(static=True, default="outer")
    bearing: str = eqx.field(static=True, default=BOTH)

    def __check_init__(self):
        if not len(self.amplitudes_m) == len(self.waves) == len(self.phases_rad) > 0:
            raise InputError("WavinessSpectrum: amplitudes_m, waves and phases_rad need one "
                             f"entry per order; got {len(self.amplitudes_m)}, "
                             f"{len(self.waves)} and {len(self.phases_rad)}")
        if self.race not in ("outer", "inner"):
            raise InputError(f"WavinessSpectrum.race = {self.race!r}: expected 'outer' or 'inner'")

    def apply(self, model):
        def profile_of(_b, acting):
            a = np.asarray(self.amplitudes_m, dtype=np.float64) * (1.0 if acting else 0.0)
            return WavinessProfile(_f64(a), _f64(self.phases_rad), tuple(self.waves),
                                   turning=self.race == "inner")
        return with_truth_races(model, self.bearing, profile_of, "WavinessSpectrum")


def drawn_waviness(rng: np.random.Generator, amplitude_m: float, max_order: int = 24,
                   race: str = "outer", bearing: str = BOTH) -> WavinessSpectrum:
    """A waviness spectrum of orders 2 … ``max_order`` (three times the 6202's 8 balls by
    default), a_n ∝ 1/n, phases uniform on [0, 2π), scaled to Σ a_n² = ``amplitude_m``²:
    the mean-square departure of the candidate's one order of that amplitude. The 1/n
    fall-off is this rig's declared shape, not a measured bearing's."""
    n = np.arange(2, max_order + 1)
    a = 1.0 / n
    a *= amplitude_m / np.sqrt(np.sum(a**2))
    phases = rng.uniform(0.0, 2 * np.pi, n.size)
    return WavinessSpectrum(tuple(float(x) for x in a), tuple(int(k) for k in n),
                            tuple(float(p) for p in phases), race, bearing)


class BallOffsets(eqx.Module):
    """A constant departure [m] per ball, ``offsets`` (n_balls,), in the cage's order."""

    offsets: jax.Array

    def __call__(self, theta, shaft_angle, cage_angle):
        return self.offsets + 0.0 * theta


class BallSizeVariation(eqx.Module):
    """Ball ``ball`` of ``bearing`` oversized by ``oversize_m`` [m] in diameter (module
    docstring)."""

    oversize_m: float
    ball: int = eqx.field(static=True, default=0)
    bearing: str = eqx.field(static=True, default="KT")

    def __check_init__(self):
        check_length(self, "oversize_m")

    def apply(self, model):
        def profile_of(b, acting):
            if not 0 <= self.ball < b.n_balls:
                raise InputError(f"BallSizeVariation.ball = {self.ball}: expected 0 … "
                                 f"{b.n_balls - 1} (the bearing's {b.n_balls} balls)")
            offsets = np.zeros(b.n_balls)
            offsets[self.ball] = self.oversize_m if acting else 0.0
            return BallOffsets(_f64(offsets))
        return with_truth_races(model, self.bearing, profile_of, "BallSizeVariation")
