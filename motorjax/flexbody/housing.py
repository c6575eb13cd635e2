"""The FE housing of a config: reduced parts at the config's moduli, as a ModalBody.

``load_part(cfg, part)`` reads ``<reduced_model_dir>/<part>.npz`` and checks the
config's moduli against the ranges the reduction was enriched for;
``fe_housing(cfg)`` gives the welded assembly with its bearing seats (``housing.npz``),
whose ``modal_body()`` is the motor's housing: the six
free-free rigid modes on the config's suspension and the first ``flexbody.n_modes``
elastic modes, all with the config's modal damping ratio.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from motorjax.errors import InputError
from motorjax.flexbody.modal import ModalBody
from motorjax.flexbody.parametric import ParametricFlexbody
from motorjax.flexbody.reduce import check_parameters, load_reduced
from motorjax.io.manifest import HAMMER_PARTS
from motorjax.parameters import config_moduli


def load_part(cfg, part: str):
    """(ReducedModel, ParametricFlexbody, E vector [Pa], ρ vector [kg/m³]) of a part."""
    path = Path(cfg.flexbody.reduced_model_dir) / f"{part}.npz"
    if not path.exists():
        raise FileNotFoundError(f"{path}: reduced model missing; build it with "
                                "python -m motorjax.flexbody.build")
    reduced = load_reduced(path)
    moduli = {m: v for m, v in config_moduli(cfg).items() if m in reduced.materials}
    check_parameters(reduced, {m: v for m, v in moduli.items() if m in reduced.modulus_range})
    body = ParametricFlexbody.from_reduced(reduced)
    e = jnp.array([moduli[m] for m in body.materials])
    rho = jnp.array([reduced.nominal_density[m] * (1.0 if cfg.is_mesh else
                                                   density_scale(cfg.flexbody, m))
                     for m in body.materials])
    return reduced, body, e, rho


def density_part(material: str) -> str | None:
    """The part whose density factor a material follows: the KT cover's plate, skirt and
    joint layer, the KTA cover's, the stator's steel and armatures (the screws: none)."""
    if material.startswith("KTA"):
        return "kta"
    if material.startswith("KT"):
        return "kt"
    if material in ("steel", "armature", "lamination shear"):
        return "stator"
    return None


def density_scale(flexbody, material: str) -> float:
    """The config's density factor of the part a material belongs to (1 for none)."""
    part = density_part(material)
    return 1.0 if part is None else getattr(flexbody, f"{part}_density_scale")


@dataclass(frozen=True)
class FEHousing:
    """The parametric welded assembly at a config: rebuilds the housing ModalBody for
    changed moduli (differentiable in JAX), as the effects and the fit need."""

    body: ParametricFlexbody
    modulus: jax.Array            # (n_materials,) [Pa], the config's moduli
    density: jax.Array            # (n_materials,) [kg/m³]
    zeta: jax.Array               # (n_modes,) elastic modal damping ratios
    positions: np.ndarray         # (n_nodes, 3) [m] interface node positions
    n_modes: int
    suspension_hz: float
    suspension_zeta: float

    def modal_body(self, modulus=None, zeta=None) -> ModalBody:
        """ModalBody at ``modulus`` (default: the config's) and damping ``zeta``."""
        return self.body.modal_body(self.modulus if modulus is None else modulus,
                                    self.density, self.zeta if zeta is None else zeta,
                                    n_modes=self.n_modes, suspension_hz=self.suspension_hz,
                                    suspension_zeta=self.suspension_zeta)

    def material_index(self, material: str) -> int:
        if material not in self.body.materials:
            raise InputError(f"material {material!r} is not in the FE housing; expected one "
                             f"of {list(self.body.materials)}")
        return self.body.materials.index(material)


def modal_damping(flexbody, n_modes: int, part: str = "housing") -> jax.Array:
    """Damping ratios (n_modes,) of a part's elastic modes: ``flexbody.damping_ratio`` on
    every mode, or with ``damping_scatter`` σ > 0 log-normally scattered per mode,
    ζ_i = ζ·exp(σ z_i), z standard normal from ``damping_seed`` and the part's name (each
    part its own stream). A real structure is not uniformly damped; the fitted model
    class keeps one ζ, so the scatter is the virtual rig's (truth configs)."""
    if flexbody.damping_scatter == 0.0:
        return jnp.full(n_modes, flexbody.damping_ratio)
    rng = np.random.default_rng([flexbody.damping_seed, zlib.crc32(part.encode())])
    z = rng.standard_normal(n_modes)
    return jnp.asarray(flexbody.damping_ratio * np.exp(flexbody.damping_scatter * z))


def housing_part(cfg) -> str:
    """The reduced model of the motor's housing: the built-in welded assembly with its
    seats (``housing``), or a mesh housing's one part."""
    return cfg.housing.part.name if cfg.is_mesh else "housing"


def hammer_parts(cfg) -> tuple[str, ...]:
    """The structures hammer-tested free-free, whose FRFs the fit's structure stages
    see: the Atlas' KT, KTA, stator and welded assembly (thesis Tables 4.2–4.5), or a
    mesh housing's part."""
    return (cfg.housing.part.name,) if cfg.is_mesh else HAMMER_PARTS


def housing_modes_from(cfg) -> str:
    """The hammer-tested structure whose measured modes the motor's housing takes: the
    welded assembly, or a mesh housing's part itself."""
    return cfg.housing.part.name if cfg.is_mesh else "assembly"


def fe_housing(cfg) -> FEHousing:
    """The motor's housing of ``cfg``: the welded assembly with its bearing seats, or the
    mesh housing's part (``[flexbody]`` damping and mode count)."""
    reduced, body, e, rho = load_part(cfg, housing_part(cfg))
    fb, hs = cfg.flexbody, cfg.housing
    return FEHousing(body, e, rho, modal_damping(fb, fb.n_modes),
                     np.asarray(reduced.node_positions), fb.n_modes, hs.suspension_hz,
                     hs.suspension_damping_ratio)
