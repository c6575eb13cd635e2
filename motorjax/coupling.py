"""The contract of an extra rotor–housing force element (``MotorModel.couplings``).

A coupling is a force pair between the rigid rotor and the modal housing that the
base model does not have (a misaligned seat, the EM reaction on the rotor). Each
evaluation returns the generalised force on the rotor coordinates (x, y, θx, θy) and
the modal force on the housing, both already ramped in, so that the vector field adds
them as they are (:meth:`motorjax.motor.MotorModel.vector_field`).
"""

from __future__ import annotations

import abc

import equinox as eqx


class AbstractCoupling(eqx.Module):
    """A rotor–housing force element (module docstring)."""

    @abc.abstractmethod
    def __call__(self, model, t, state, omega, ramp):
        """(rotor generalised force (4,) [N, N·m], housing modal force (n_modes,)) at
        time t [s], state (q_r, q_h, v_r, v_h), shaft speed ω [rad/s] and forcing ramp
        s(t) ∈ [0, 1]."""
