"""Parametric reduced flexbody in JAX: θ → natural frequencies, mass-normalised modes.

From the reduced unit-material matrices (:mod:`motorjax.flexbody.reduce`)

    K(θ) = Σ_m E_m K_m,   M(θ) = Σ_m ρ_m M_m,

the modes solve K φ = ω² M φ. The free-free body has six rigid-body modes R (exact in
the reduced basis). They are M-orthonormalised, R̂ = R C⁻ᵀ with C Cᵀ = Rᵀ M R, and given
the suspension stiffness through a modally diagonal spring (the soft strings),

    K_s = K + M R̂ diag(ω_s,i²) R̂ᵀ M,

so that the lowest six eigenpairs are (ω_s,i², r̂_i) and the elastic pairs are those of
K; ω_s,i are spread by 1 % so no eigenvalue is repeated. With M = L Lᵀ the symmetric
problem L⁻¹ K_s L⁻ᵀ v = ω² v is solved by :func:`eigh_broadened`, whose derivative
stays finite for the degenerate pairs of axisymmetric parts.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from motorjax.flexbody.modal import ModalBody

BROADENING = 1e-9   # relative to the largest eigenvalue magnitude


@jax.custom_jvp
def eigh_broadened(a):
    """Symmetric eigen-decomposition (ascending) with a Lorentzian-broadened derivative.

    dV = V (F ∘ (Vᵀ dA V)), F_ij = Δ_ij / (Δ_ij² + ε²), Δ_ij = λ_j − λ_i, so a degenerate
    pair (Δ → 0) gets a zero, not an infinite, rotation inside its own subspace (the FRF
    and the pair's eigenvalues do not depend on that rotation); ε = 1e-9·max|λ|.
    Eigenvalue derivatives are exact: dλ_i = (Vᵀ dA V)_ii.
    """
    w, v = jnp.linalg.eigh(a)
    return w, v


@eigh_broadened.defjvp
def _eigh_jvp(primals, tangents):
    (a,), (da,) = primals, tangents
    w, v = jnp.linalg.eigh(a)
    vdv = v.T @ da @ v
    delta = w[None, :] - w[:, None]
    eps = BROADENING * jnp.max(jnp.abs(w))
    f = delta / (delta**2 + eps**2)
    dw = jnp.diagonal(vdv)
    dv = v @ (f * vdv)
    return (w, v), (dw, dv)


RESIDUAL_TERMS = 2
"""Terms of 1/(ω_i² − ω²) = Σ_p ω^(2p)/ω_i^(2p+2) kept for the left-out modes (see
:class:`~motorjax.flexbody.modal.ModalBody`): the error is (ω/ω_i)^(2·RESIDUAL_TERMS)."""


class ParametricFlexbody(eqx.Module):
    """Reduced housing: unit-material matrices, rigid vectors and the node map."""

    stiffness: jax.Array          # (n_materials, n, n) for E = 1 Pa
    mass: jax.Array               # (n_materials, n, n) for ρ = 1 kg/m³
    rigid: jax.Array              # (n, 6) translations, rotations about the origin
    node_dofs: tuple[tuple[int, int, int], ...] = eqx.field(static=True)
    node_names: tuple[str, ...] = eqx.field(static=True)
    materials: tuple[str, ...] = eqx.field(static=True)

    @classmethod
    def from_reduced(cls, reduced) -> "ParametricFlexbody":
        mats = tuple(reduced.materials)
        return cls(jnp.asarray(np.stack([reduced.stiffness[m] for m in mats])),
                   jnp.asarray(np.stack([reduced.mass[m] for m in mats])),
                   jnp.asarray(reduced.rigid),
                   tuple(tuple(int(i) for i in row) for row in reduced.node_dofs),
                   tuple(reduced.node_names), mats)

    def matrices(self, modulus, density):
        """K(θ), M(θ) for E (n_materials,) [Pa] and ρ (n_materials,) [kg/m³]."""
        return (jnp.einsum("m,mij->ij", modulus, self.stiffness),
                jnp.einsum("m,mij->ij", density, self.mass))

    def modes(self, modulus, density, suspension_hz: float = 5.0):
        """(ω² (n,), Φ (n, n)) ascending; the first six are the suspended rigid modes."""
        k, m = self.matrices(modulus, density)
        k = 0.5 * (k + k.T)
        m = 0.5 * (m + m.T)
        c = jnp.linalg.cholesky(self.rigid.T @ m @ self.rigid)
        r_hat = jax.scipy.linalg.solve_triangular(c, self.rigid.T, lower=True).T
        sigma = (2 * jnp.pi * suspension_hz) ** 2 * (1.0 + 0.01 * jnp.arange(6))
        mr = m @ r_hat
        k_s = k + (mr * sigma) @ mr.T
        low = jnp.linalg.cholesky(m)
        linv_k = jax.scipy.linalg.solve_triangular(low, k_s, lower=True)
        a = jax.scipy.linalg.solve_triangular(low, linv_k.T, lower=True)
        w2, v = eigh_broadened(0.5 * (a + a.T))
        phi = jax.scipy.linalg.solve_triangular(low.T, v, lower=False)
        return w2, phi

    def natural_frequencies_hz(self, modulus, density, n_modes: int):
        """The first ``n_modes`` elastic natural frequencies [Hz]."""
        w2, _ = self.modes(modulus, density)
        return jnp.sqrt(jnp.abs(w2[6:6 + n_modes])) / (2 * jnp.pi)

    def energy_shares(self, modulus, density, n_modes: int):
        """Strain and kinetic energy shares of each material in the first ``n_modes``
        elastic modes: two (n_modes, n_materials) arrays whose rows sum to one.

        With K = Σ_m E_m K_m and M = Σ_m ρ_m M_m, mode φ_i stores the strain energy
        ½ Σ_m E_m φ_iᵀ K_m φ_i and the kinetic energy ½ ω_i² Σ_m ρ_m φ_iᵀ M_m φ_i, so

            s_im = E_m φ_iᵀ K_m φ_i / φ_iᵀ K φ_i,   t_im = ρ_m φ_iᵀ M_m φ_i / φ_iᵀ M φ_i,

        the modal strain energy distribution that FE codes print per element group. By
        the Rayleigh quotient, s_im = 2 ∂ln f_i / ∂ln E_m: the share is also the mode's
        sensitivity to that modulus. A stiffness-only material (the lamination shear)
        has t_im = 0.
        """
        _, phi = self.modes(modulus, density)
        phi = phi[:, 6:6 + n_modes]
        strain = modulus[:, None] * jnp.einsum("ik,mij,jk->mk", phi, self.stiffness, phi)
        kinetic = density[:, None] * jnp.einsum("ik,mij,jk->mk", phi, self.mass, phi)
        return (strain / strain.sum(0)).T, (kinetic / kinetic.sum(0)).T

    def modal_body(self, modulus, density, zeta, *, n_modes: int,
                   suspension_hz: float = 5.0, suspension_zeta: float = 0.05) -> ModalBody:
        """A :class:`ModalBody` with the 6 rigid and the first ``n_modes`` elastic modes,
        and the residual flexibility R_p = Σ φ_i φ_iᵀ/ω_i^(2p+2), p < RESIDUAL_TERMS, of the
        reduced model's other modes at the nodes (None when every mode is kept).

        zeta: (n_modes,) modal damping ratios of the elastic modes.
        """
        w2, phi_all = self.modes(modulus, density, suspension_hz)
        keep = 6 + n_modes
        phi = phi_all[:, :keep]
        _, m = self.matrices(modulus, density)
        at_nodes = phi_all[jnp.asarray(self.node_dofs)]       # (n_nodes, 3, all modes)
        shapes = at_nodes[..., :keep]                          # (n_nodes, 3, keep)
        residual = None
        if keep < w2.shape[0]:
            rest = at_nodes[..., keep:]                        # (n_nodes, 3, n_rest)
            residual = jnp.stack([jnp.einsum("adi,bei->adbe", rest / w2[keep:] ** (p + 1), rest)
                                  for p in range(RESIDUAL_TERMS)])
        participation = phi.T @ (m @ self.rigid[:, :3])        # (keep, 3)
        omega = jnp.sqrt(jnp.abs(w2[:keep]))
        z = jnp.concatenate([jnp.full(6, suspension_zeta), jnp.asarray(zeta)])
        names = tuple(f"rigid {i}" for i in range(6)) + tuple(f"elastic {i + 1}"
                                                              for i in range(n_modes))
        return ModalBody(omega, z, shapes, participation, self.node_names, names,
                         residual_flexibility=residual)
