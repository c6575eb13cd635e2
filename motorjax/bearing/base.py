"""The contract of a bearing model: what ``MotorModel`` asks of each of its two bearings.

A bearing gives the force on the inner ring (shaft) for the inner ring's displacement
Δ relative to the outer ring (housing seat) in the bearing plane, its rate, and the
cage angle; and the ratio of cage to shaft speed, which turns the shaft speed into
the cage angle. Implementations: :class:`~motorjax.bearing.contact.HertzBearing`
(per-ball Hertz contacts, the thesis' M3) and
:class:`~motorjax.bearing.bushing.BushingBearing` (its linearisation, M2).
"""

from __future__ import annotations

import abc

import equinox as eqx


class AbstractBearing(eqx.Module):
    """A rolling bearing between shaft and housing seat (module docstring)."""

    @abc.abstractmethod
    def force(self, delta, delta_rate, cage_angle):
        """Force [N] (2,) on the inner ring for Δ [m] (2,), Δ̇ [m/s] (2,) and the cage
        angle [rad]."""

    @abc.abstractmethod
    def cage_ratio(self):
        """Cage speed / shaft speed [-] (0 for a bearing without ball passage)."""
