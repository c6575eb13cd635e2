"""Smooth per-ball Hertz contact force of a deep-groove ball bearing (model M3).

Balls are massless and quasi-static (their own modes lie far above 3.2 kHz, thesis
Section 4.1.1). Ball j sits at the cage angle θ_j = θ_cage + 2π(j + ½)/N, the cage turning
at ω_cage = Ω·r_i/(r_i + r_o) from the contact circles (Fig. 4.2). With Δ the
inner-ring (shaft) displacement relative to the outer ring (housing seat) in the
bearing plane, the deflection along the ball's line of contact is

    δ_j = cos α · (Δ · e_j) − g,      e_j = (cos θ_j, sin θ_j),

and the contact load (Hertz, Eq. 2.20, inner and outer contacts in series) is

    Q_j = K p(δ_j)^1.5 + τ_d · dQ_el/dδ · δ̇_j,     p(δ) = w · softplus(δ / w).

The radial gap g is the clearance c for a free bearing. With an axial preload F_a
(a wave spring, usual in small motors) the axial shift takes up the clearance and
presses every ball by δ_p = (F_a / (N K sin α))^(2/3), so g = −δ_p; the preload is
taken as constant (spring far softer than the bearing axially). This is also what
gives a deep-groove bearing its contact angle: cos α = 1 − P_d/(2 B D) with
B = f_i + f_o − 1 (Harris, Rolling Bearing Analysis, Ch. 2), which for the 6202
(B = 0.083, D = 6 mm) gives α = 0.3 rad at P_d ≈ 45 µm diametral play, i.e. the
thesis' contact angle and clearance are those of a preloaded bearing. Either way the
clearance also enlarges the outer contact circle (Fig. 4.2) and so sets the cage
speed. p is a smooth positive part of width w (the config's ``smoothing_width_m``; 10 nm by
default, 0.06 % of the 18 µm clearance). The damping is stiffness-proportional with
time constant τ_d (``damping_time_s``): a contact of current tangent stiffness k_t
gets a dashpot τ_d·k_t, so it fades out smoothly as the ball leaves the load zone and
adds modal damping ζ ≈ τ_d ω / 2 (Krämer, Dynamics of Rotors and Foundations, 1993:
bearing damping c ≈ (0.25…2.5)·10⁻⁵ s × stiffness). The axial component Q_j sin α is taken as reacted
by the groove shoulders: the rotor model has no axial degree of freedom. The force on
the inner ring is −Σ_j Q_j cos α e_j.

Example:
    >>> import jax.numpy as jnp
    >>> f = ball_contact_force(jnp.array(1e-6), 0.0, 6.3e9, 0.0, 1e-8)
    >>> round(float(f), 3)
    6.3
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from motorjax.bearing.base import AbstractBearing
from motorjax.bearing.geometry import ContactCircles, contact_circles, nominal_circles
from motorjax.bearing.hertz import ball_stiffness, contact_stiffness

# p is floored at this fraction of w so that sqrt(p) keeps a finite derivative when the
# softplus underflows far outside the contact (the force there is < 1e-20 N).
_FLOOR = 1e-12


@jax.custom_jvp
def _softplus_and_sigmoid(z):
    """(softplus z, sigmoid z) from one exponential e = exp(−|z|):
    softplus z = max(z, 0) + ln(1 + e), sigmoid z = (1 if z ≥ 0 else e) / (1 + e).
    The per-ball transcendental functions are most of a batched step's cost
    (bench/RESULTS.md at 6bb3e22). Derivatives by their closed forms, softplus' = sigmoid and
    sigmoid' = sigmoid (1 − sigmoid): through |z| the sigmoid's would be 0 at z = 0."""
    e = jnp.exp(-jnp.abs(z))
    return jnp.maximum(z, 0.0) + jnp.log1p(e), jnp.where(z >= 0.0, 1.0, e) / (1.0 + e)


@_softplus_and_sigmoid.defjvp
def _softplus_and_sigmoid_jvp(primals, tangents):
    (z,), (dz,) = primals, tangents
    softplus, sigmoid = _softplus_and_sigmoid(z)
    return (softplus, sigmoid), (sigmoid * dz, sigmoid * (1.0 - sigmoid) * dz)


def _positive_part_and_slope(x, width):
    """(p, p') = (max(w·softplus(x/w), w·1e-12), sigmoid(x/w)) from one exponential."""
    softplus, sigmoid = _softplus_and_sigmoid(x / width)
    return jnp.maximum(width * softplus, width * _FLOOR), sigmoid


def smooth_positive(x, width):
    """Smooth positive part p(x) = w·softplus(x/w) ≥ w·1e-12 [m];
    |p − max(x,0)| ≤ w ln 2."""
    return _positive_part_and_slope(x, width)[0]


def ball_contact_force(deflection, rate, stiffness, damping_time, width):
    """Contact load Q [N] of one ball from deflection δ [m] and its rate δ̇ [m/s].

    Q = K p^1.5 + τ_d (1.5 K p^0.5 p') δ̇, with p = smooth_positive(δ, w) and
    p' = sigmoid(δ/w) (see the module docstring).
    """
    p, slope = _positive_part_and_slope(deflection, width)
    sqrt_p = jnp.sqrt(p)
    tangent = 1.5 * stiffness * sqrt_p * slope
    return stiffness * p * sqrt_p + damping_time * tangent * rate


class RaceProfile(eqx.Module):
    """Departures of the raceways and balls from round [m], added to each ball's
    deflection.

    Outer race (fixed in the housing), at ball angle θ_j:

        d_o · b(θ_j − θ_o, w_o)  +  a_o cos(n_o θ_j + φ_o),

    a localized bump of depth d_o and angular half-width ≈ w_o at θ_o (the thesis'
    0.001/0.002 mm bump on the outer contact circle), b(x, w) = exp((cos x − 1)/w²), and
    waviness with n_o waves. Inner race (turning with the shaft angle ψ):

        d_i · b(θ_j − ψ − θ_i, w_i)  +  a_i cos(n_i (θ_j − ψ) + φ_i),

    a bump at θ_i on the ring, which passes each ball at BPFI and the load zone once a
    revolution. Ball 0, spinning by φ = s (ψ − θ_cage) relative to the cage (s = r_i/r_b,
    rolling without slip on the inner contact circle), with a bump at its spin angle
    0: d_b [b(φ, w_b) + b(φ − π, w_b)], which meets the inner race and, half a spin later,
    the outer race: twice the ball-spin frequency. A positive value raises the contact
    interference. The von Mises-shaped bumps are smooth and periodic, so gradients stay
    finite at any angle. Every amplitude zero is the round bearing exactly.
    """

    defect_depth: jax.Array
    defect_angle: jax.Array
    defect_width: jax.Array
    outer_amplitude: jax.Array
    outer_phase: jax.Array
    inner_amplitude: jax.Array
    inner_phase: jax.Array
    inner_defect_depth: jax.Array
    inner_defect_angle: jax.Array
    inner_defect_width: jax.Array
    ball_defect_depth: jax.Array
    ball_defect_width: jax.Array
    spin_ratio: jax.Array
    outer_waves: int = eqx.field(static=True, default=1)
    inner_waves: int = eqx.field(static=True, default=1)

    def __call__(self, theta, shaft_angle, cage_angle):
        spin = self.spin_ratio * (shaft_angle - cage_angle)
        ball0 = (np.arange(theta.shape[-1]) == 0).astype(np.float64)
        return (self.defect_depth * bump(theta - self.defect_angle, self.defect_width)
                + self.outer_amplitude * jnp.cos(self.outer_waves * theta + self.outer_phase)
                + self.inner_amplitude * jnp.cos(self.inner_waves * (theta - shaft_angle)
                                                 + self.inner_phase)
                + self.inner_defect_depth * bump(theta - shaft_angle - self.inner_defect_angle,
                                                 self.inner_defect_width)
                + self.ball_defect_depth * ball0 * (bump(spin, self.ball_defect_width)
                                                    + bump(spin - jnp.pi,
                                                           self.ball_defect_width)))


def bump(x, width):
    """exp((cos x − 1)/w²): 1 at x = 0, a half-width of about w, periodic in x."""
    return jnp.exp((jnp.cos(x) - 1.0) / width**2)


def round_races(outer_waves: int = 1, inner_waves: int = 1) -> RaceProfile:
    """A :class:`RaceProfile` with every amplitude zero (round races)."""
    z, one = jnp.zeros((), dtype=jnp.float64), jnp.ones((), dtype=jnp.float64)
    return RaceProfile(z, z, one, z, z, z, z, z, z, one, z, one, one, outer_waves,
                       inner_waves)


class HertzBearing(AbstractBearing):
    """One ball bearing, outer ring in the housing, inner ring on the shaft (model M3).

    Fields are SI arrays (differentiable); ``n_balls``, ``width`` and ``nominal`` are
    static. ``nominal=True`` is the thesis' previous model: nominal raceway radii,
    α = 0 and no clearance, whatever the geometry fields say. ``preloaded=True``: an
    axial preload F_a (wave spring) keeps the radial clearance closed. ``races``: an
    optional :class:`RaceProfile` (None: round races, the base model).
    """

    inner_race_radius: jax.Array
    inner_groove_radius: jax.Array
    outer_race_radius: jax.Array
    outer_groove_radius: jax.Array
    ball_radius: jax.Array
    contact_angle: jax.Array
    clearance: jax.Array
    axial_preload: jax.Array
    stiffness: jax.Array
    damping_time: jax.Array
    n_balls: int = eqx.field(static=True)
    width: float = eqx.field(static=True)
    nominal: bool = eqx.field(static=True, default=False)
    preloaded: bool = eqx.field(static=True, default=False)
    races: RaceProfile | None = None

    def circles(self) -> ContactCircles:
        """Contact circles (Fig. 4.2), or the nominal ones for the previous model."""
        if self.nominal:
            return nominal_circles(self.inner_race_radius, self.outer_race_radius)
        return contact_circles(self.inner_race_radius, self.inner_groove_radius,
                               self.outer_race_radius, self.outer_groove_radius,
                               self.ball_radius, self.contact_angle, self.clearance)

    def cage_ratio(self):
        """ω_cage/Ω from rolling without slip on the contact circles."""
        return self.circles().cage_ratio

    def effective_angle_and_clearance(self):
        """(α, radial gap g) of the force law δ_j = cos α (Δ·e_j) − g.

        Nominal (previous model): α = 0, g = 0. Free bearing (no preload): g = c.
        Preloaded: the axial shift has closed the clearance and pressed each ball by
        δ_p = (F_a / (N K sin α))^(2/3) along its line of contact, so g = −δ_p.
        """
        if self.nominal:
            return jnp.zeros(()), jnp.zeros(())
        if self.preloaded:
            per_ball = self.axial_preload / (self.n_balls * jnp.sin(self.contact_angle))
            return self.contact_angle, -((per_ball / self.stiffness) ** (2.0 / 3.0))
        return self.contact_angle, self.clearance

    def pitch_angles(self) -> np.ndarray:
        """β_j = 2π(j + ½)/N [rad], the balls' angles from the cage's (static).

        The half-pitch offset makes two balls straddle the vertical load line at
        θ_cage = 0, so the shaft at rest has lateral stiffness (one ball right under
        the load would leave it neutral sideways).
        """
        return 2.0 * np.pi * (np.arange(self.n_balls) + 0.5) / self.n_balls

    def ball_angles(self, cage_angle):
        """Angular positions θ_j = θ_cage + β_j of the balls [rad]."""
        return cage_angle + self.pitch_angles()

    def force(self, delta, delta_rate, cage_angle):
        """Force [N] (2,) on the inner ring for relative motion Δ, Δ̇ of inner vs outer.

        cos θ_j and sin θ_j by angle addition from θ_cage and the static β_j: two
        transcendental functions per bearing instead of 2N (as the Numba baseline,
        bench/numba_motor.py; bench/RESULTS.md at 6bb3e22 for what it saves).
        """
        alpha, clearance = self.effective_angle_and_clearance()
        beta = self.pitch_angles()
        c_cage, s_cage = jnp.cos(cage_angle), jnp.sin(cage_angle)
        cos_t = c_cage * np.cos(beta) - s_cage * np.sin(beta)
        sin_t = s_cage * np.cos(beta) + c_cage * np.sin(beta)
        cos_a = jnp.cos(alpha)
        defl = cos_a * (delta[0] * cos_t + delta[1] * sin_t) - clearance
        if self.races is not None:
            defl = defl + self.races(self.ball_angles(cage_angle),
                                     cage_angle / self.cage_ratio(), cage_angle)
        rate = cos_a * (delta_rate[0] * cos_t + delta_rate[1] * sin_t)
        q = ball_contact_force(defl, rate, self.stiffness, self.damping_time, self.width)
        return -cos_a * jnp.stack([jnp.sum(q * cos_t), jnp.sum(q * sin_t)])


def hertz_bearing_from_config(cfg) -> HertzBearing:
    """Build a :class:`HertzBearing` from a :class:`~motorjax.config.BearingConfig`.

    The ball's stiffness combines the inner and outer Hertz contacts (Eq. 2.20) of the
    nominal Table 4.1 geometry in series.
    """
    k_i = contact_stiffness(cfg.ball_radius_m, cfg.inner_groove_radius_m,
                            cfg.inner_groove_curvature_radius_m, cfg.youngs_modulus_pa,
                            cfg.poisson_ratio, inner=True)
    k_o = contact_stiffness(cfg.ball_radius_m, cfg.outer_groove_radius_m,
                            cfg.outer_groove_curvature_radius_m, cfg.youngs_modulus_pa,
                            cfg.poisson_ratio, inner=False)
    f = lambda v: jnp.asarray(v, dtype=jnp.float64)  # noqa: E731
    return HertzBearing(
        inner_race_radius=f(cfg.inner_groove_radius_m),
        inner_groove_radius=f(cfg.inner_groove_curvature_radius_m),
        outer_race_radius=f(cfg.outer_groove_radius_m),
        outer_groove_radius=f(cfg.outer_groove_curvature_radius_m),
        ball_radius=f(cfg.ball_radius_m),
        contact_angle=f(cfg.contact_angle_rad),
        clearance=f(cfg.clearance_m),
        axial_preload=f(cfg.axial_preload_n),
        stiffness=f(ball_stiffness(k_i, k_o)),
        damping_time=f(cfg.damping_time_s),
        n_balls=int(cfg.n_balls),
        width=float(cfg.smoothing_width_m),
        nominal=cfg.geometry == "nominal",
        preloaded=cfg.axial_preload_n > 0.0,
    )
