"""The housing as a modal body: free-free rigid-body modes on soft springs + elastic modes.

In modal coordinates q (mass-normalised shapes Φ, so Φᵀ M Φ = I) each mode obeys

    q̈_r + 2 ζ_r ω_r q̇_r + ω_r² q_r = φ_rᵀ F,

where the six rigid-body modes get the suspension frequency (the soft strings of the
free-free tests, < 10 % of the first elastic mode) and the suspension is assumed
modally diagonal. Node motion is u_node = Φ_node q. Gravity enters through the modal
participation factors L = Φᵀ M r (r a unit rigid translation): the modal force is L·g.

FRFs between nodes (Eq. 2.24 of the thesis, modal superposition):

    H_ab(ω) = Σ_r φ_a,r φ_b,r / (ω_r² − ω² + 2i ζ_r ω_r ω)   (receptance, m/N);

mobility is iω H and inertance −ω² H.

``housing_from_config`` builds the rigid-body modes from the housing mass and inertia
and takes assumed elastic modes from the config; the FE flexbody
(:mod:`motorjax.flexbody.housing`) produces the same :class:`ModalBody` from a
parametric Craig–Bampton model.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from motorjax.errors import InputError
from motorjax.flexbody.nodes import ACCELEROMETER, armature_node, is_seat, seat_node

DIRECTIONS = {"x": 0, "y": 1, "z": 2}


class ModalBody(eqx.Module):
    """Modal model of a flexible body at named nodes.

    omega: (n_modes,) natural frequencies [rad/s]; zeta: (n_modes,) damping ratios;
    shapes: (n_nodes, 3, n_modes) mass-normalised translations [m/√kg · ...];
    participation: (n_modes, 3) modal participation factors Φᵀ M r [√kg].
    The first ``n_rigid`` modes are the rigid-body modes on the suspension.
    residual_flexibility: (P, n_nodes, 3, n_nodes, 3), the modes the body leaves out
    (None: nothing truncated): R_p = Σ_{i>n} φ_i φ_iᵀ / ω_i^(2p+2) [m/N·s^(2p)], so that
    their receptance Σ φ_i φ_iᵀ / (ω_i² − ω²) ≈ Σ_p ω^(2p) R_p, to order (ω/ω_i)^(2P)
    (damping neglected far below them). Responses add it quasi-statically: the
    mode-acceleration / residual-flexibility correction (Craig & Kurdila, Fundamentals
    of Structural Dynamics, 2006, Sec. 14.6) with its dynamic terms,
    x = Φ q + Σ_p (−1)^p R_p d^(2p)F/dt^(2p), so an acceleration gains
    Σ_p (−1)^p R_p d^(2p+2)F/dt^(2p+2).
    """

    omega: jax.Array
    zeta: jax.Array
    shapes: jax.Array
    participation: jax.Array
    node_names: tuple[str, ...] = eqx.field(static=True)
    mode_names: tuple[str, ...] = eqx.field(static=True)
    n_rigid: int = eqx.field(static=True, default=6)
    residual_flexibility: jax.Array | None = None

    def __check_init__(self):
        n_nodes, three, n_modes = self.shapes.shape
        if three != 3 or n_nodes != len(self.node_names):
            raise ValueError(f"shapes must be (n_nodes={len(self.node_names)}, 3, n_modes), "
                             f"got {self.shapes.shape}")
        if self.omega.shape != (n_modes,) or self.zeta.shape != (n_modes,):
            raise ValueError("omega and zeta must have one entry per mode")
        if len(self.mode_names) != n_modes:
            raise ValueError("mode_names must name every mode")

    @property
    def n_modes(self) -> int:
        return self.omega.shape[0]

    def node_index(self, name: str) -> int:
        """Index of a named node; a clear error for unknown names."""
        try:
            return self.node_names.index(name)
        except ValueError:
            raise InputError(f"unknown node {name!r}; known nodes: {list(self.node_names)}") from None

    def modal_acceleration(self, q, q_dot, modal_force):
        """q̈ = Φᵀ F − 2ζω q̇ − ω² q for the given modal force Φᵀ F [√kg·m/s²]."""
        return modal_force - 2.0 * self.zeta * self.omega * q_dot - self.omega**2 * q

    def frf(self, omega, node_a: str, dir_a: str, node_b: str, dir_b: str,
            kind: str = "inertance"):
        """FRF from a force at (node_b, dir_b) to the response at (node_a, dir_a).

        kind: "receptance" [m/N], "mobility" [m/s/N], "inertance" [m/s²/N] or
        "apparent_mass" [N/(m/s²)], the reciprocal of the driving-point inertance.
        """
        phi_a = self.shapes[self.node_index(node_a), DIRECTIONS[dir_a]]
        phi_b = self.shapes[self.node_index(node_b), DIRECTIONS[dir_b]]
        w = jnp.asarray(omega)[..., None]
        den = self.omega**2 - w**2 + 2j * self.zeta * self.omega * w
        h = jnp.sum(phi_a * phi_b / den, axis=-1)
        w = w[..., 0]
        if self.residual_flexibility is not None:
            r = self.residual_flexibility[:, self.node_index(node_a), DIRECTIONS[dir_a],
                                          self.node_index(node_b), DIRECTIONS[dir_b]]
            h = h + sum(w ** (2 * p) * r[p] for p in range(r.shape[0]))
        if kind == "receptance":
            return h
        if kind == "mobility":
            return 1j * w * h
        if kind == "inertance":
            return -(w**2) * h
        if kind == "apparent_mass":
            return 1.0 / (-(w**2) * h)
        raise InputError(f"unknown FRF kind {kind!r}; expected receptance, mobility, "
                         "inertance or apparent_mass")


def housing_node_positions(cfg, bearings) -> tuple[tuple[str, ...], np.ndarray]:
    """Names and positions [m] (n, 3) of the housing's interface nodes: the seats of
    ``bearings`` (the config's ``[[bearings]]``) on the axis, the armature centres and
    the accelerometer."""
    names = [seat_node(b.name) for b in bearings]
    pos = [[0.0, 0.0, b.z_m] for b in bearings]
    for k in range(cfg.n_armatures):
        th = 2.0 * np.pi * k / cfg.n_armatures
        names.append(armature_node(k))
        pos.append([cfg.armature_radius_m * np.cos(th), cfg.armature_radius_m * np.sin(th),
                    cfg.stator_z_m])
    th = cfg.accelerometer_angle_rad
    names.append(ACCELEROMETER)
    pos.append([cfg.stator_outer_radius_m * np.cos(th), cfg.stator_outer_radius_m * np.sin(th),
                cfg.stator_z_m])
    return tuple(names), np.asarray(pos)


def _rigid_body_shapes(pos, mass, inertia_diag, cg):
    """Six mass-normalised rigid modes: translations e/√m, rotations (e × (r−c))/√I."""
    shapes = np.zeros((pos.shape[0], 3, 6))
    eye = np.eye(3)
    for i in range(3):
        shapes[:, :, i] = eye[i] / np.sqrt(mass)
        shapes[:, :, 3 + i] = np.cross(eye[i], pos - cg) / np.sqrt(inertia_diag[i])
    participation = np.zeros((6, 3))
    participation[:3, :3] = np.sqrt(mass) * eye
    return shapes, participation


def _elastic_shape(mode, names, pos):
    shape = np.zeros((len(names), 3))
    radial_nodes = [i for i, n in enumerate(names) if not is_seat(n)]
    if mode.kind == "ring":
        n = mode.order
        for i in radial_nodes:
            th = np.arctan2(pos[i, 1], pos[i, 0])
            e_r = np.array([np.cos(th), np.sin(th), 0.0])
            e_t = np.array([-np.sin(th), np.cos(th), 0.0])
            shape[i] = np.cos(n * (th - mode.angle_rad)) * e_r \
                + np.sin(n * (th - mode.angle_rad)) / n * e_t
    else:
        direction = np.array([np.cos(mode.angle_rad), np.sin(mode.angle_rad), 0.0])
        shape[names.index(seat_node(mode.part))] = direction
        for i in radial_nodes:
            shape[i] = mode.ring_participation * direction
    return shape / np.sqrt(mode.modal_mass_kg)


def housing_from_config(cfg, bearings) -> ModalBody:
    """Modal housing from a :class:`~motorjax.config.HousingConfig` (assumed modes).

    Rigid-body modes come from the housing mass and principal inertias about its
    centre of mass; elastic modes are the config's assumed ring and seat modes,
    taken as mass-orthogonal to the rigid modes (zero participation).
    """
    for mode in cfg.modes:
        if mode.kind == "ring" and mode.order < 2:
            raise InputError(f"housing mode {mode.name!r}: a ring mode needs order >= 2")
        if mode.kind == "seat" and mode.part == "none":
            raise InputError(f"housing mode {mode.name!r}: a seat mode needs part KT or KTA")
    names, pos = housing_node_positions(cfg, bearings)
    cg = np.array([0.0, 0.0, cfg.cg_z_m])
    inertia = np.array([cfg.inertia_xx_kg_m2, cfg.inertia_yy_kg_m2, cfg.inertia_zz_kg_m2])
    rigid, part_rigid = _rigid_body_shapes(pos, cfg.mass_kg, inertia, cg)
    elastic = [_elastic_shape(m, names, pos) for m in cfg.modes]
    shapes = np.concatenate([rigid] + [e[:, :, None] for e in elastic], axis=2)
    participation = np.concatenate([part_rigid, np.zeros((len(elastic), 3))], axis=0)
    w_s = 2.0 * np.pi * cfg.suspension_hz
    omega = np.array([w_s] * 6 + [2.0 * np.pi * m.frequency_hz for m in cfg.modes])
    zeta = np.array([cfg.suspension_damping_ratio] * 6 + [m.damping_ratio for m in cfg.modes])
    mode_names = ("rigid x", "rigid y", "rigid z", "rigid rx", "rigid ry", "rigid rz") + \
        tuple(m.name for m in cfg.modes)
    return ModalBody(jnp.asarray(omega), jnp.asarray(zeta), jnp.asarray(shapes),
                     jnp.asarray(participation), names, mode_names)


def add_point_mass(body: ModalBody, node: str, mass) -> ModalBody:
    """The modal body with a point mass m [kg] (three translations) at ``node``.

    In the body's modal coordinates the added mass gives M̃ = I + m S_aᵀ S_a (S_a the
    (3, n) mode shapes at the node) with K̃ = diag(ω²): the generalized eigenproblem
    K̃ x = λ M̃ x is solved by Cholesky of M̃ and a symmetric eigh, the new shapes are
    Φ X, the participation (rigid-body momentum) gains m S_aᵀ, and the damping ratios
    are the diagonal of Xᵀ C̃ X / (2ω). For one isolated mode this is Rayleigh's
    quotient ω̃² = ω² / (1 + m |s_a|²) (Ewins, Modal Testing, 2000, Sec. 4.2: mass
    loading by the transducer). At m = 0 it returns the body to rounding (eigenvector
    signs may flip, which no response sees). The residual flexibility of the modes
    left out is kept as it is (a sensor's grams barely move modes above the kept band).
    """
    i = body.node_index(node)
    s_a = body.shapes[i]                                       # (3, n)
    m_t = jnp.eye(body.n_modes) + mass * s_a.T @ s_a
    low = jnp.linalg.cholesky(m_t)
    k_t = jnp.diag(body.omega**2)
    a = jax.scipy.linalg.solve_triangular(low, k_t, lower=True)
    a = jax.scipy.linalg.solve_triangular(low, a.T, lower=True)
    w2, v = jnp.linalg.eigh(0.5 * (a + a.T))
    x = jax.scipy.linalg.solve_triangular(low.T, v, lower=False)
    omega = jnp.sqrt(jnp.abs(w2))
    c = x.T @ jnp.diag(2.0 * body.zeta * body.omega) @ x
    zeta = jnp.diag(c) / (2.0 * omega)
    return ModalBody(omega, zeta, jnp.einsum("kdm,mn->kdn", body.shapes, x),
                     x.T @ (body.participation + mass * s_a.T), body.node_names,
                     body.mode_names, body.n_rigid, body.residual_flexibility)
