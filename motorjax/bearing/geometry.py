"""Contact circles of a ball bearing with contact angle and clearance (thesis Fig. 4.2).

The thesis' construction (Section 4.1.1), in the bearing's axial cross-section:
the ball centre sits at the nominal pitch radius r_p = R_i + r_b. The line of contact
through the ball centre is the radial line rotated by the contact angle α. Its
intersections with the inner and outer groove circles (radius r_g, centred at
R_i + r_gi and R_o − r_go) give the actual contact radii

    r_i = r_p − s_i cos α,   s_i = a_i cos α + sqrt(r_gi² − a_i² sin² α),  a_i = r_b − r_gi
    r_o = r_p + s_o cos α,   s_o = −a_o cos α + sqrt(r_go² − a_o² sin² α), a_o = r_go − r_b

and finally the outer contact radius is enlarged by the (average radial) clearance c:
r_o ← r_o + c. The "contact effective ball diameter" is r_o − r_i. With α = 0 and c = 0
(the "previous model", thesis ref. [25]) the nominal raceway radii are returned.

Rolling without slip on these circles with the outer ring fixed turns the cage at
ω_cage = Ω r_i / (r_i + r_o), which is Eq. 2.11 with d = r_o − r_i, d_m = r_i + r_o
and α = 0 (the contact angle is already inside the radii).

Example:
    >>> cc = contact_circles(9.648e-3, 3.25e-3, 15.648e-3, 3.25e-3, 3e-3, 0.3, 18e-6)
    >>> round(float(cc.inner_radius) * 1e3, 4), round(float(cc.outer_radius) * 1e3, 4)
    (9.7721, 15.5419)
"""

from __future__ import annotations

import jax.numpy as jnp
from typing import NamedTuple


class ContactCircles(NamedTuple):
    """Radii of the contact circles [m] and the cage speed ratio ω_cage/Ω [-]."""

    inner_radius: jnp.ndarray
    outer_radius: jnp.ndarray
    effective_ball_diameter: jnp.ndarray
    pitch_diameter: jnp.ndarray
    cage_ratio: jnp.ndarray


def contact_circles(inner_race_radius, inner_groove_radius, outer_race_radius,
                    outer_groove_radius, ball_radius, contact_angle, clearance):
    """Contact circle radii by the Fig. 4.2 construction (see module docstring)."""
    r_p = inner_race_radius + ball_radius
    cos_a, sin_a = jnp.cos(contact_angle), jnp.sin(contact_angle)
    a_i = ball_radius - inner_groove_radius
    s_i = a_i * cos_a + jnp.sqrt(inner_groove_radius**2 - (a_i * sin_a) ** 2)
    a_o = outer_groove_radius - ball_radius
    s_o = -a_o * cos_a + jnp.sqrt(outer_groove_radius**2 - (a_o * sin_a) ** 2)
    r_i = r_p - s_i * cos_a
    r_o = r_p + s_o * cos_a + clearance
    return ContactCircles(r_i, r_o, r_o - r_i, r_i + r_o, r_i / (r_i + r_o))


def nominal_circles(inner_race_radius, outer_race_radius):
    """The previous model's circles: nominal raceway radii, α = 0, no clearance."""
    r_i, r_o = jnp.asarray(inner_race_radius), jnp.asarray(outer_race_radius)
    return ContactCircles(r_i, r_o, r_o - r_i, r_i + r_o, r_i / (r_i + r_o))
