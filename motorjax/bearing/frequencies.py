"""Bearing defect frequencies (thesis Eqs. 2.8–2.12), outer ring fixed.

With shaft frequency f, N balls, ball diameter d, pitch diameter d_m, contact angle α:

    BPFO = (N f / 2) (1 − d/d_m cos α)
    BPFI = (N f / 2) (1 + d/d_m cos α)      (so BPFO + BPFI = N f, Eq. 2.10)
    FTF  = (f / 2) (1 − d/d_m cos α)
    BSF  = (d_m f / (2 d)) (1 − (d/d_m cos α)²)

BPFI is computed as N f − BPFO, which is Eq. 2.9 and makes Eq. 2.10 exact in floating
point.

Example (thesis Section 5.4: 511 Hz at 10000 RPM, α = 0.2 rad):
    >>> fr = bearing_frequencies(10000 / 60, 8, 6e-3, 25.296e-3, 0.2)
    >>> round(float(fr.bpfo_hz), 1)
    511.7
"""

from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp


class BearingFrequencies(NamedTuple):
    """Characteristic frequencies [Hz]."""

    bpfo_hz: jnp.ndarray
    bpfi_hz: jnp.ndarray
    ftf_hz: jnp.ndarray
    bsf_hz: jnp.ndarray


def bearing_frequencies(shaft_hz, n_balls, ball_diameter, pitch_diameter, contact_angle):
    """BPFO, BPFI, FTF and BSF [Hz] from Eqs. 2.8–2.12 (see module docstring)."""
    ratio = ball_diameter / pitch_diameter * jnp.cos(contact_angle)
    ftf = 0.5 * shaft_hz * (1.0 - ratio)
    bpfo = n_balls * ftf
    bpfi = n_balls * shaft_hz - bpfo
    bsf = pitch_diameter * shaft_hz / (2.0 * ball_diameter) * (1.0 - ratio**2)
    return BearingFrequencies(bpfo, bpfi, ftf, bsf)
