"""Map updating parameters onto the model: the motor and the free-free parts.

:class:`FitModel` holds the config's base motor, its FE assembly and the FE parts,
and builds, for a dict of parameter values (JAX scalars, SI), a differentiable
``MotorModel`` and the parts' ``ModalBody`` for the FRFs. Where each parameter lives
is declared once, in :mod:`motorjax.parameters`: moduli and modal damping re-solve the
housing, as do the part density factors; the others replace a model leaf.

Effects switched on in the config are part of the model class; their parameters
("EFFECT.FIELD") may be free. The structural ones
(:data:`motorjax.effects.STRUCTURAL`) act through the housing and the parts; the
others are re-applied to the motor at every evaluation, after the model's own
parameters, in the order of :data:`motorjax.effects.NAMES`.

``damping`` holds the measured modes per structure (``[fit] damping = "per_mode"``,
:mod:`motorjax.fit.mode_damping`): a structure's paired modes take their measured ζ,
the others the fitted ``damping_ratio`` (plus the effects' added damping). The motor's
housing takes the assembly's (``"housing"``: the assembly's paired modes carried over
by MAC, :func:`motorjax.fit.mode_damping.housing_damping`).
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import equinox as eqx
import jax.numpy as jnp

from motorjax.assemble import motor_from_config
from motorjax.effects import NAMES, STRUCTURAL, EffectContext, apply_effects, on_structure, \
    part_moduli
from motorjax.errors import InputError
from motorjax.fit.features import feature_set
from motorjax.fit.mode_damping import with_measured_damping
from motorjax.flexbody.housing import FEHousing, density_part, fe_housing, hammer_parts, \
    load_part
from motorjax.motor import MotorModel
from motorjax.parameters import PARAMETERS, config_values


@dataclass(frozen=True)
class FitModel:
    cfg: object
    motor: MotorModel        # the config's motor without its non-structural effects
    fe: FEHousing
    parts: dict              # part → (ParametricFlexbody, E, ρ)
    damping: dict = dataclasses.field(default_factory=dict)   # structure → ModeDamping

    @functools.cached_property
    def features(self):
        """What the fit compares (:func:`motorjax.fit.features.feature_set`)."""
        return feature_set(self.cfg)

    def with_damping(self, damping: dict) -> "FitModel":
        """The same model with these structures' measured modes (``damping``) added."""
        return dataclasses.replace(self, damping={**self.damping, **damping})

    @classmethod
    def from_config(cls, cfg) -> "FitModel":
        if cfg.housing.model == "modes":
            raise InputError(f"{cfg.source}: the updating job needs an FE housing "
                             "(housing.model = \"fe\" or \"mesh\")")
        parts = {p: load_part(cfg, p)[1:] for p in hammer_parts(cfg)}
        structural = {k: v for k, v in cfg.effects.items() if k in STRUCTURAL}
        motor = motor_from_config(dataclasses.replace(cfg, effects=structural))
        return cls(cfg, motor, fe_housing(cfg), parts)

    def initial_values(self) -> dict:
        """Every parameter's value in the config (SI)."""
        return config_values(self.cfg)

    def effects_at(self, values: dict) -> dict:
        """The config's effects (name → Params) with the fields in ``values`` replaced."""
        out = dict(self.cfg.effects)
        for name, v in values.items():
            effect = PARAMETERS[name].effect
            if effect is not None:
                out[effect] = dataclasses.replace(out[effect], **{name.split(".", 1)[1]: v})
        return out

    def moduli(self, body, e0, values: dict):
        """The moduli vector of ``body`` with the materials of the parameters in ``values``."""
        e = e0
        for name, v in values.items():
            for m in PARAMETERS[name].materials:
                if m in body.materials:
                    e = e.at[body.materials.index(m)].set(v)
        return e

    def densities(self, body, rho0, values: dict):
        """The densities of ``body`` with the part density factors in ``values``: ρ_m =
        ρ_m,config · s / s_config for the materials of the factor's part."""
        rho = rho0
        for name, v in values.items():
            p = PARAMETERS[name]
            if p.density_of is None:
                continue
            for i, m in enumerate(body.materials):
                if density_part(m) == p.density_of:
                    rho = rho.at[i].multiply(v / p.read(self.cfg))
        return rho

    def part_body(self, part: str, values: dict, response_node: str | None = None,
                  n_modes: int | None = None):
        """Free-free ModalBody of a part (the hammer-tested "assembly" too; "housing":
        the motor's, with its seats) at the parameter values, with the config's
        structural effects (a known sensor mass at ``response_node``...)."""
        zeta = values.get("damping_ratio", self.cfg.flexbody.damping_ratio)
        if part == "housing":
            body, e0, rho = self.fe.body, self.fe.modulus, self.fe.density
        else:
            body, e0, rho = self.parts[part]
        # FRFs use every mode of the reduced model (a truncated sum misses the residual
        # flexibility and biased the stator moduli by 8 %); the motor uses flexbody.n_modes
        n = n_modes or body.stiffness.shape[1] - 6
        effects = self.effects_at(values)
        e = part_moduli(effects, body.materials, self.moduli(body, e0, values))
        mb = body.modal_body(e, self.densities(body, rho, values), jnp.full(n, zeta), n_modes=n,
                             suspension_hz=self.fe.suspension_hz,
                             suspension_zeta=self.fe.suspension_zeta)
        if response_node is not None:
            mb = on_structure(mb, effects, response_node)
        return with_measured_damping(mb, self.damping.get(part))

    def motor_at(self, values: dict) -> MotorModel:
        """The motor with the given parameters replaced (the others as configured)."""
        m = self.motor
        if any(PARAMETERS[k].rebuilds_housing for k in values):
            sensor = self.cfg.effects.get("sensor_mass")
            node = sensor.node if sensor is not None else self.cfg.sensors[0].name
            m = eqx.tree_at(lambda x: x.housing, m, self.part_body(
                "housing", values, node, n_modes=self.cfg.flexbody.n_modes))
        for name, v in values.items():
            if PARAMETERS[name].write is not None:
                m = PARAMETERS[name].write(m, v)
        ctx = EffectContext(self.cfg, self.fe, self.fe.positions)
        return apply_effects(m, self.effects_at(values), ctx,
                             tuple(n for n in NAMES if n not in STRUCTURAL))

    def hammer_frf(self, rec, values: dict, window_s: float | None = None):
        """The inertance [m/s²/N] of FRF record ``rec`` as the hammer test measures it:
        through an exponential window exp(−t/τ), each mode's decay rate grows by 1/τ,
        ζ_i → ζ_i + 1/(ω_i τ) (the windowed impulse response Σ A_i e^{(s_i − 1/τ) t};
        Ewins, Modal Testing, 2000, Sec. 3.10), so the model sees what the data saw."""
        body = self.part_body(rec.part, values, rec.response[0])
        if window_s is not None:
            body = eqx.tree_at(lambda b: b.zeta, body,
                               body.zeta + 1.0 / (jnp.maximum(body.omega, 1e-9) * window_s))
        return body.frf(2 * jnp.pi * jnp.asarray(rec.x), rec.response[0], rec.response[1],
                        rec.reference[0], rec.reference[1], kind="inertance")
