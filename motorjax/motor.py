"""MotorModel: rotor, two bearings, modal housing and EM forcing as one vector field.

State y (one flat float64 array) = [q_r (4), q_h (n_modes), q̇_r (4), q̇_h (n_modes)]:
rotor coordinates (x, y, θx, θy) and housing modal coordinates. ``vector_field(t, y,
args)`` follows diffrax's ODETerm contract; ``args = {"omega": Ω}`` carries the shaft
speed [rad/s] so that a sweep is a vmap over args.

Forces (all SI): each bearing's force from the relative motion of the shaft station
and the housing seat; unbalance and gravity on the rotor; EM forces at the armature
centres, gravity on the housing and the constant pre-tension of the suspension. Unbalance and EM forcing are ramped in with
s(t) = (1 − cos(π t/T_r))/2 over the first T_r seconds, which lets the steady state
settle quickly from the static equilibrium.

Models are built from a config by :func:`motorjax.assemble.motor_from_config`.

Example:
    >>> import jax.numpy as jnp
    >>> from motorjax.load import atlas_example
    >>> model = atlas_example()
    >>> y0 = jnp.zeros(model.state_size)
    >>> model.vector_field(0.0, y0, {"omega": 1047.2}).shape == y0.shape
    True
"""

from __future__ import annotations

import dataclasses

import equinox as eqx
import jax
import jax.numpy as jnp

from motorjax.bearing.base import AbstractBearing
from motorjax.coupling import AbstractCoupling
from motorjax.errors import InputError
from motorjax.excitation import EMForcing
from motorjax.flexbody.modal import ModalBody
from motorjax.rotor import RigidRotor

N_ROTOR = 4


@dataclasses.dataclass(frozen=True)
class SimSettings:
    """Static integration settings (see :class:`~motorjax.config.SimulationConfig`)."""

    step_hz: float
    output_decimation: int
    settle_s: float
    ramp_s: float
    record_s: float
    band_hz: float

    @property
    def sample_hz(self) -> float:
        return self.step_hz / self.output_decimation


class MotorModel(eqx.Module):
    """The whole motor as a PyTree; arrays are parameters, structure is static."""

    rotor: RigidRotor
    housing: ModalBody
    bearings: tuple[AbstractBearing, AbstractBearing]
    bearing_z: jax.Array          # (2,) shaft stations [m], in the config's [[bearings]] order
    excitation: EMForcing
    sensor_directions: jax.Array  # (n_sensors, 3) unit vectors, in the config's [[sensors]] order
    gravity: jax.Array
    bearing_names: tuple[str, str] = eqx.field(static=True)   # the positions ("KTA", "KT")
    seat_nodes: tuple[int, int] = eqx.field(static=True)
    armature_nodes: tuple[int, ...] = eqx.field(static=True)
    sensor_nodes: tuple[int, ...] = eqx.field(static=True)
    sensor_names: tuple[str, ...] = eqx.field(static=True)
    settings: SimSettings = eqx.field(static=True)
    couplings: tuple[AbstractCoupling, ...] = ()  # extra rotor–housing force elements (effects)
    seat_compliance: bool = eqx.field(static=True, default=False)  # see bearing_forces
    # the sensor accelerometer() reads; None: every sensor, a (n_sensors,) signal
    channel: int | None = eqx.field(static=True, default=0)

    @property
    def accelerometer_node(self) -> int:
        """The housing node of the sensor :meth:`accelerometer` reads."""
        return self.sensor_nodes[self.channel]

    @property
    def accelerometer_direction(self) -> jax.Array:
        """(3,) sensing direction of the sensor :meth:`accelerometer` reads."""
        return self.sensor_directions[self.channel]

    def with_channel(self, sensor: str | None) -> "MotorModel":
        """The same model read at sensor ``sensor`` (a [[sensors]] name): every signal
        of a simulation is that sensor's. ``None``: at every sensor, in the config's
        order (a simulation's signals and spectra gain a leading sensor axis)."""
        if sensor is not None and sensor not in self.sensor_names:
            raise InputError(f"no sensor {sensor!r} on this motor; its sensors: "
                             f"{list(self.sensor_names)}")
        return dataclasses.replace(
            self, channel=None if sensor is None else self.sensor_names.index(sensor))

    @property
    def n_modes(self) -> int:
        return self.housing.n_modes

    @property
    def state_size(self) -> int:
        return 2 * (N_ROTOR + self.n_modes)

    def split(self, y):
        """(q_r, q_h, v_r, v_h) views of a state vector."""
        n = N_ROTOR + self.n_modes
        return y[:N_ROTOR], y[N_ROTOR:n], y[n:n + N_ROTOR], y[n + N_ROTOR:]

    def ramp(self, t):
        """Forcing ramp s(t) ∈ [0, 1]."""
        if self.settings.ramp_s <= 0.0:
            return jnp.ones_like(jnp.asarray(t, dtype=jnp.float64))
        x = jnp.clip(t / self.settings.ramp_s, 0.0, 1.0)
        return 0.5 * (1.0 - jnp.cos(jnp.pi * x))

    def seat_kinematics(self):
        """D (4, 4 + n_modes): the bearings' relative motion δ = x_r − Φ_s q_h of the shaft
        stations (rotor, :meth:`~motorjax.rotor.RigidRotor.station_matrix`) less the
        housing seats, rows (KTA x, KTA y, KT x, KT y), for positions or velocities.
        Its transpose maps the bearing forces f to the generalised forces, +f on the
        rotor and −f on the housing (virtual work: δᵀ f = qᵀ Dᵀ f).

        One matrix for both bodies: a step's few tiny products are separate kernels on
        the XLA CPU backend, where its cost is the count of its kernels, forward and
        reverse (bench/RESULTS.md at 6bb3e22)."""
        stations = self.rotor.station_matrix(self.bearing_z).reshape(4, N_ROTOR)
        seats = self.housing.shapes[jnp.asarray(self.seat_nodes), :2].reshape(4, self.n_modes)
        return jnp.concatenate([stations, -seats], axis=1)

    def bearing_forces(self, t, y, omega):
        """Forces f (2, 2) [N] on the inner rings (KTA, KT) at state y.

        The contact deflection is the shaft station's motion less the seat's, δ = x_r − Φ_s q
        (:meth:`seat_kinematics`, for the positions and the velocities in one product).
        With ``seat_compliance`` the seats also yield through the housing's left-out modes:
        the force −f on the housing moves them by −R₀,ss f (R₀ the residual flexibility of
        :class:`~motorjax.flexbody.modal.ModalBody`), so δ = x_r − Φ_s q + R₀,ss f(δ), the
        seats' static compliance in series with the contacts (Craig & Kurdila 2006,
        Sec. 14.6, applied at the seats). One fixed-point pass,
        f ≈ f(δ_kept + R₀,ss f(δ_kept)), leaves an error of order (k R₀)² in the support
        stiffness; for the Atlas seats k R₀ = 0.04–0.08 (44 N/µm bearings at rest,
        0.96–1.74 nm/N), i.e. under 1 %. The rate keeps the kept modes' part only.
        Both bearings are evaluated as one vmapped batch when they share a type.
        """
        kinematics, n = self.seat_kinematics(), N_ROTOR + self.n_modes
        delta = (kinematics @ y[:n]).reshape(2, 2)
        rate = (kinematics @ y[n:]).reshape(2, 2)
        force = self._contact_forces(t, delta, rate, omega)
        if self.seat_compliance:
            idx = jnp.asarray(self.seat_nodes)
            r_ss = self.housing.residual_flexibility[0][idx][:, :2][:, :, idx][:, :, :, :2]
            force = self._contact_forces(t, delta + jnp.einsum("sitj,tj->si", r_ss, force),
                                         rate, omega)
        return force

    def _contact_forces(self, t, delta, rate, omega):
        """Both bearings' forces (2, 2) [N] for deflections and rates (2, 2)."""
        a, b = self.bearings
        if jax.tree_util.tree_structure(a) == jax.tree_util.tree_structure(b):
            stacked = jax.tree_util.tree_map(lambda u, v: jnp.stack([u, v]), a, b)
            force = lambda brg, d, r: brg.force(d, r, brg.cage_ratio() * omega * t)  # noqa: E731
            return jax.vmap(force)(stacked, delta, rate)
        return jnp.stack([brg.force(delta[i], rate[i], brg.cage_ratio() * omega * t)
                          for i, brg in enumerate(self.bearings)])

    def suspension_preload(self):
        """Constant modal force [√kg·m/s²] of the pre-tensioned suspension strings.

        The strings hold the motor's weight at the reference position: on the rigid-body
        modes they cancel the housing's weight (L_y g) and the rotor's weight as carried
        by the two bearing seats (two-support statics, R_KT = m g (z_g − z_KTA)/(z_KT −
        z_KTA)). Without it a soft suspension would sag and tilt by centimetres and tenths
        of a radian, far outside small-displacement kinematics.
        """
        z_a, z_b = self.bearing_z[0], self.bearing_z[1]
        w = self.rotor.mass * self.gravity
        load_b = w * (self.rotor.cg_z - z_a) / (z_b - z_a)
        loads = jnp.stack([w - load_b, load_b])
        shapes_y = self.housing.shapes[jnp.asarray(self.seat_nodes), 1]  # (2, n_modes)
        total = self.gravity * self.housing.participation[:, 1] + loads @ shapes_y
        return jnp.where(jnp.arange(self.n_modes) < self.housing.n_rigid, total, 0.0)

    def vector_field(self, t, y, args):
        """dy/dt for diffrax: args = {"omega": shaft speed [rad/s]}."""
        omega = args["omega"]
        q_r, q_h, v_r, v_h = self.split(y)
        s = self.ramp(t)
        f_b = self.bearing_forces(t, y, omega)
        gen = f_b.reshape(4) @ self.seat_kinematics()          # +f on the rotor, −f on the seats
        gen_r = gen[:N_ROTOR] + self.rotor.generalised_force(
            s * self.rotor.unbalance_force(t, omega), self.rotor.unbalance_z)
        shapes = self.housing.shapes
        modal_f = (-self.gravity * self.housing.participation[:, 1] + self.suspension_preload()
                   + gen[N_ROTOR:])
        arm = shapes[jnp.asarray(self.armature_nodes)]
        modal_f = modal_f + s * self.excitation.modal_force(t, omega, arm)
        for coupling in self.couplings:
            g_r, g_h = coupling(self, t, (q_r, q_h, v_r, v_h), omega, s)
            gen_r, modal_f = gen_r + g_r, modal_f + g_h
        a_r = self.rotor.acceleration(v_r, gen_r, omega, self.gravity)
        a_h = self.housing.modal_acceleration(q_h, v_h, modal_f)
        return jnp.concatenate([v_r, v_h, a_r, a_h])

    def accelerometer(self, t, y, args):
        """Accelerometer acceleration [m/s²] along its sensing direction at state y (with
        ``channel`` None: every sensor's, (n_sensors,), one vector-field evaluation).

        With a truncated housing (``housing.residual_flexibility``) the EM forces' share of
        the modes left out is added, a_res = s · d·Σ_p (−1)^p R_p,acc,arm d^(2p+2)F/dt^(2p+2)
        (the mode-acceleration correction with its dynamic terms, see
        :class:`~motorjax.flexbody.modal.ModalBody`): the EM forces act at the locally
        flexible teeth, where 20 bare modes missed an order line near an antiresonance
        by 18 dB. The bearing forces get no such term (they depend on the state; their
        lines converge with the kept modes).
        """
        a_h = self.vector_field(t, y, args)[N_ROTOR + self.n_modes + N_ROTOR:]
        if self.channel is None:
            return jnp.stack([self._sensor_signal(t, args, a_h, k)
                              for k in range(len(self.sensor_nodes))])
        return self._sensor_signal(t, args, a_h, self.channel)

    def _sensor_signal(self, t, args, a_h, k: int):
        """Sensor k's acceleration [m/s²] for the housing's modal accelerations a_h."""
        node = self.sensor_nodes[k]
        acc = self.housing.shapes[node] @ a_h
        r = self.housing.residual_flexibility
        if r is not None:
            r_arm = r[:, node][:, :, jnp.asarray(self.armature_nodes)]
            ps = range(r.shape[0])
            dF = self.excitation.forces_derivatives(t, args["omega"], tuple(2 * p + 2 for p in ps))
            acc = acc + self.ramp(t) * sum((-1) ** p * jnp.einsum("dkj,kj->d", r_arm[p], dF[p])
                                           for p in ps)
        return self.sensor_directions[k] @ acc
