"""The one table of updatable parameters: name, unit, bounds, transform, where it lives.

Every parameter that model updating, the reports or the diagnosis may touch is a
:class:`Parameter` in :data:`PARAMETERS`, declared once here with

* its unit and its bounds [lo, hi] (with the source of the range);
* its transform to an unbounded variable u ∈ ℝ, with σ the logistic function:

      log (positive quantities):  p = exp(ln lo + (ln hi − ln lo) σ(u))
      linear:                     p = lo + (hi − lo) σ(u)

  so every iterate stays inside the bounds and a fit that runs into one shows |u|
  growing (reported as "at bound");
* where it lives: its value in a config (``read``), and in the model either the FE
  materials it sets (``materials``; the housing is re-solved), a part's densities
  (``density_of``; re-solved too), the housing's modal damping, an effect's field (``effect``; the effect is re-applied), or a leaf of the
  :class:`~motorjax.motor.MotorModel` (``write``).

An effect's numeric fields join the table as ``"EFFECT.FIELD"`` (e.g.
``"joint_compliance.kt_compliance_m3_per_n"``); :func:`parameter_table` gives the
model's own parameters plus those of the effects a config switches on. An effect field
whose admissible range starts at its null value 0 is a positive quantity: log
transform over [10⁻⁶·hi, hi]; other fields are linear over their range.

Example:
    >>> p = PARAMETERS["damping_ratio"]
    >>> round(float(p.to_physical(p.to_internal(0.02))), 12)
    0.02
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from motorjax.effects import EFFECTS, STRUCTURAL, numeric_fields
from motorjax.config import ORDER_NAME
from motorjax.errors import InputError
from motorjax.schema import spec_fields


@dataclass(frozen=True)
class Parameter:
    """One updatable parameter (module docstring)."""

    name: str
    unit: str
    lo: float
    hi: float
    transform: str = "log"           # log | linear
    doc: str = ""
    source: str = ""                 # where the bounds come from
    read: Callable | None = None     # MotorConfig → value [unit]
    materials: tuple[str, ...] = ()  # FE materials whose modulus it is
    write: Callable | None = None    # (MotorModel, value) → MotorModel
    effect: str | None = None        # the effect whose field it is
    density_of: str | None = None    # the part whose densities it scales (kt, kta, stator)

    def __post_init__(self):
        if not self.lo < self.hi or (self.transform == "log" and self.lo <= 0):
            raise ValueError(f"parameter {self.name}: bounds ({self.lo}, {self.hi}) do not "
                             f"suit the {self.transform} transform")
        if self.transform not in ("log", "linear"):
            raise ValueError(f"parameter {self.name}: unknown transform {self.transform!r}")

    @property
    def null_is_lower_bound(self) -> bool:
        """True for an effect's field on a log range: the range starts at the effect's
        null (a welded joint, no defect, no sensor), and its lower bound stands for the
        effect absent."""
        return self.effect is not None and self.transform == "log"

    @property
    def rebuilds_housing(self) -> bool:
        """True when a new value re-solves the housing's modes (moduli, damping,
        structural effects) rather than replacing one model leaf."""
        return self.write is None and (self.effect is None or self.effect in STRUCTURAL)

    def to_physical(self, u):
        s = jax.nn.sigmoid(u)
        if self.transform == "log":
            p = jnp.exp(math.log(self.lo) + (math.log(self.hi) - math.log(self.lo)) * s)
            return jnp.clip(p, self.lo, self.hi)        # exp(log hi) may round above hi
        return self.lo + (self.hi - self.lo) * s

    def dp_du(self, u) -> float:
        """dp/du of :meth:`to_physical` at u, exact (``jax.grad``): the factor that takes
        a std or a covariance from the internal variable to the physical value."""
        return float(jax.grad(self.to_physical)(jnp.asarray(u, dtype=jnp.float64)))

    def to_internal(self, p: float, closed: bool = False) -> float:
        """u with to_physical(u) = p; ``closed``: p may sit on a bound (a fitted value,
        which to_physical clips there), else it must lie strictly inside (a start)."""
        if not (self.lo <= p <= self.hi if closed else self.lo < p < self.hi):
            raise InputError(f"parameter {self.name}: initial value {p:g} {self.unit} is not "
                             f"inside its bounds ({self.lo:g}, {self.hi:g})")
        if self.transform == "log":
            s = (math.log(p) - math.log(self.lo)) / (math.log(self.hi) - math.log(self.lo))
        else:
            s = (p - self.lo) / (self.hi - self.lo)
        # p on a bound or within rounding of one (a fit that ended there): s is 0 or 1
        # (or just past it) and u = ±34.5 maps back to p to rounding
        s = min(max(s, ROUNDING), 1.0 - ROUNDING)
        return math.log(s / (1.0 - s))

    def at_bound(self, p: float, rel: float = 1e-3) -> bool:
        if self.transform == "log":
            span = math.log(self.hi) - math.log(self.lo)
            return min(math.log(p) - math.log(self.lo), math.log(self.hi) - math.log(p)) < rel * span
        return min(p - self.lo, self.hi - p) < rel * (self.hi - self.lo)


# ---------------------------------------------------------------- where values live

ROUNDING = 1e-15           # the internal variable's s stays this far inside (0, 1)


def _flexbody(field_name: str) -> Callable:
    return lambda cfg: getattr(cfg.flexbody, field_name)


def _amplitude(order: str) -> Callable:
    def write(model, value):
        i = model.excitation.names.index(order)
        amps = model.excitation.amplitudes
        return eqx.tree_at(lambda m: m.excitation.amplitudes, model,
                           amps.at[i].set(jnp.asarray(value, dtype=jnp.float64)))
    return write


def _order_amplitude(order: str) -> Callable:
    def read(cfg):
        found = [o.amplitude_n for o in cfg.excitation.orders if o.name == order]
        if not found:
            raise InputError(f"parameter {order}_n: the config has no [[excitation.orders]] "
                             f"named {order!r}; its orders: "
                             f"{[o.name for o in cfg.excitation.orders]}")
        return found[0]
    return read


def em_amplitude(order: str) -> Parameter:
    """The amplitude parameter ``<order>_n`` of an EM order (:mod:`motorjax.excitation`):
    the force per armature centre [N], the same bounds for every order."""
    return Parameter(f"{order}_n", "N", 1e-3, 1e3, doc=f"EM order {order}: force per armature",
                     source="assumed: 1 mN to 1 kN per armature", read=_order_amplitude(order),
                     write=_amplitude(order))


def _write_unbalance(model, value):
    """m·r [kg·m] → the flywheel's unbalance mass at its configured radius."""
    return eqx.tree_at(lambda m: m.rotor.unbalance_mass, model,
                       value / model.rotor.unbalance_radius)


def _write_phase(model, value):
    return eqx.tree_at(lambda m: m.rotor.unbalance_phase, model, jnp.asarray(value))


def _write_clearance(model, value):
    c = jnp.asarray(value, dtype=jnp.float64)
    return eqx.tree_at(lambda m: tuple(b.clearance for b in m.bearings), model,
                       tuple(c for _ in model.bearings))


def _modulus(name, lo, hi, materials, doc, source):
    return Parameter(name, "Pa", lo, hi, doc=doc, source=source, read=_flexbody(name),
                     materials=materials)


_ALLOY = "assumed: wide about cast aluminium (~70 GPa), down to a soft effective layer"
_STEEL = "assumed: steels 190–210 GPa, widened"
MODEL_PARAMETERS = (
    _modulus("armature_modulus_pa", 2e9, 150e9, ("armature",), "stator teeth + windings E",
             "assumed: a copper/insulation composite (a few GPa) up to steel"),
    _modulus("steel_modulus_pa", 150e9, 230e9, ("steel",), "lamination steel E", _STEEL),
    _modulus("lamination_shear_modulus_pa", 5e9, 90e9, ("lamination shear",),
             "stator stack transverse shear modulus G_t",
             "assumed: a loose stack (a few GPa) up to solid steel (G = 81 GPa)"),
    _modulus("kt_modulus_pa", 2e9, 105e9, ("KT",), "KT cover plate E", _ALLOY),
    _modulus("kt_skirt_modulus_pa", 2e9, 105e9, ("KT skirt", "KT joint"),
             "KT cover skirt E (welded: its joint layer follows it)", _ALLOY),
    _modulus("kta_modulus_pa", 2e9, 105e9, ("KTA",), "KTA cover plate E", _ALLOY),
    _modulus("kta_skirt_modulus_pa", 2e9, 105e9, ("KTA skirt", "KTA joint"),
             "KTA cover skirt E (welded: its joint layer follows it)", _ALLOY),
    _modulus("screw_modulus_pa", 150e9, 230e9, ("screw",), "cover screws' E (M5 beams)",
             _STEEL),
    *(Parameter(f"{part}_density_scale", "-", 0.8, 1.2, "linear",
                doc=f"{part.upper()} density factor (its weighed mass over the model's)",
                source="the config's admissible range (a part weighed to far better than 20 %)",
                read=_flexbody(f"{part}_density_scale"), density_of=part)
      for part in ("kt", "kta", "stator")),
    Parameter("damping_ratio", "-", 1e-3, 0.2,
              doc="modal damping ratio of the housing's elastic modes",
              source="assumed: lightly damped castings (0.1 %) to heavily damped joints (20 %)",
              read=_flexbody("damping_ratio")),
    Parameter("unbalance_kg_m", "kg·m", 1e-7, 1e-3, doc="unbalance mass × radius",
              source="assumed: spans ISO 21940-11 G0.4 (1e-6) to G40 (1e-4 kg·m) for 2.5 kg at "
                     "10000 RPM, widened",
              read=lambda cfg: cfg.unbalance.mass_kg * cfg.unbalance.radius_m,
              write=_write_unbalance),
    Parameter("unbalance_phase_rad", "rad", -math.pi, math.pi, "linear",
              doc="unbalance angle", source="the full circle",
              read=lambda cfg: cfg.unbalance.phase_rad, write=_write_phase),
    Parameter("clearance_m", "m", 0.0, 5e-5, "linear",
              doc="radial clearance of every bearing (one value; read from the first)",
              source="assumed: closed gap up to past the C4 clearance class of a 6202",
              read=lambda cfg: cfg.bearings[0].clearance_m, write=_write_clearance),
)


MODULI = tuple(p.name for p in MODEL_PARAMETERS if p.materials)
"""The FE material moduli among the model's parameters."""
DENSITY_SCALES = tuple(p.name for p in MODEL_PARAMETERS if p.density_of)
"""The parts' density factors (the weighed masses over the config's) among them."""

_UNIT_SUFFIXES = (("_m3_per_n", "m³/N"), ("_n_per_m", "N/m"), ("_kg", "kg"), ("_rad", "rad"),
                  ("_m", "m"), ("_n", "N"))


def _unit(field_name: str) -> str:
    return next((u for suffix, u in _UNIT_SUFFIXES if field_name.endswith(suffix)), "-")


def _effect_parameters(effect: str) -> tuple[Parameter, ...]:
    """The numeric fields of ``effect`` as parameters (module docstring)."""
    cls = EFFECTS[effect]
    meta = {f.name: f.metadata for f in spec_fields(cls)}
    out = []
    for field_name in numeric_fields(cls):
        lo, hi = meta[field_name]["lo"], meta[field_name]["hi"]
        out.append(Parameter(
            f"{effect}.{field_name}", _unit(field_name), 1e-6 * hi if lo == 0.0 else lo, hi,
            "log" if lo == 0.0 else "linear", doc=f"effect {effect}: {field_name}",
            source=f"admissible range of effects.{effect}.{field_name}",
            read=lambda cfg, e=effect, f=field_name: getattr(cfg.effects[e], f), effect=effect))
    return tuple(out)


class ParameterTable(dict):
    """The fixed parameters by name, and every EM order's amplitude ``<order>_n`` on
    lookup (:func:`em_amplitude`): the orders are the config's, so their parameters are
    made from the name. Iterating gives the fixed ones and the mesh housings' material
    moduli registered so far (:meth:`register`); :func:`parameter_table` gives a
    config's own."""

    def register(self, params, file: str) -> None:
        """Add a mesh housing's modulus parameters (:func:`mesh_moduli`), whose bounds are
        its config's; the same name with other bounds is refused (two configs in one
        process that give one material two ranges)."""
        for p in params:
            old = dict.get(self, p.name)
            if old is not None and (old.lo, old.hi, old.materials) != (p.lo, p.hi, p.materials):
                raise InputError(f"{file}: parameter {p.name} is already declared with range "
                                 f"[{old.lo:g}, {old.hi:g}] by another config; got "
                                 f"[{p.lo:g}, {p.hi:g}]: give the part or material another "
                                 "name")
            self[p.name] = p

    def __missing__(self, name: str) -> Parameter:
        if not is_em_amplitude(name):
            raise KeyError(name)
        return em_amplitude(name[:-2])

    def __contains__(self, name) -> bool:
        return dict.__contains__(self, name) or is_em_amplitude(name)


def is_em_amplitude(name) -> bool:
    """True for a name of the EM-amplitude form ``<order>_n`` that no fixed parameter
    has (``<order>`` a lower-case identifier, :data:`motorjax.config.ORDER_NAME`)."""
    return (isinstance(name, str) and name.endswith("_n") and "." not in name
            and ORDER_NAME.fullmatch(name[:-2]) is not None
            and not dict.__contains__(PARAMETERS, name))


PARAMETERS: ParameterTable = ParameterTable({p.name: p for p in (
    *MODEL_PARAMETERS, *(p for effect in EFFECTS for p in _effect_parameters(effect)))})
"""Every parameter of the model and of the effect library by name, and the EM orders'
amplitudes ``<order>_n``."""


def physical(names, u) -> dict:
    """{name: p}: the physical values of the parameters ``names`` at their internal
    variables ``u`` (:meth:`Parameter.to_physical`; traceable, JAX scalars)."""
    return {n: PARAMETERS[n].to_physical(u[i]) for i, n in enumerate(names)}


def physical_floats(names, u) -> dict:
    """:func:`physical` as Python floats, for records and reports."""
    return {n: float(v) for n, v in physical(names, u).items()}


def internal_values(names, values: dict) -> np.ndarray:
    """u: the internal variables of the parameters ``names`` at their physical ``values``,
    fitted ones, which may sit on a bound (:meth:`Parameter.to_internal`)."""
    return np.asarray([PARAMETERS[n].to_internal(values[n], closed=True) for n in names])


EM_AFTER = "unbalance_phase_rad"    # the EM amplitudes' place among the model's parameters


def modulus_name(part: str, material: str) -> str:
    """The modulus parameter of a mesh housing's material: ``housing.<part>.<material>.
    modulus_pa`` (the names of the config's ``[[housing.parts]]`` tables)."""
    return f"housing.{part}.{material}.modulus_pa"


def _mesh_modulus(material: str) -> Callable:
    def read(cfg):
        return next(m.modulus_pa for m in cfg.housing.part.materials if m.name == material)
    return read


def mesh_moduli(parts) -> tuple[Parameter, ...]:
    """The modulus parameters of a mesh housing's ``[[housing.parts]]``: one per material
    with a ``modulus_range_pa`` (the range the reduced basis is enriched over, and so
    the bounds; a material without one is held at its modulus_pa)."""
    return tuple(Parameter(modulus_name(part.name, m.name), "Pa", *m.modulus_range_pa,
                           doc=f"{part.name} {m.name} E",
                           source=f"housing.parts {part.name!r} material {m.name!r}: "
                                  "modulus_range_pa",
                           read=_mesh_modulus(m.name), materials=(m.name,))
                 for part in parts for m in part.materials if m.modulus_range_pa)


BUILTIN_ONLY = frozenset((*MODULI, *DENSITY_SCALES))
"""The built-in Atlas housing's material moduli and part density factors, which a mesh
housing has not (its moduli are :func:`mesh_moduli`)."""


def parameter_table(cfg) -> dict[str, Parameter]:
    """A config's parameters: the model's own (the built-in housing's moduli and
    density factors, or a mesh housing's material moduli first), its EM orders'
    amplitudes and those of the effects it switches on."""
    out = {p.name: p for p in mesh_moduli(cfg.housing.parts)} if cfg.is_mesh else {}
    for n, p in PARAMETERS.items():
        if n.startswith("housing.") or (cfg.is_mesh and n in BUILTIN_ONLY):
            continue                     # registered mesh moduli: only the config's own
        if p.effect is None or p.effect in cfg.effects:
            out[n] = p
        if n == EM_AFTER:
            out.update({f"{o.name}_n": em_amplitude(o.name) for o in cfg.excitation.orders})
    return out


def config_values(cfg) -> dict[str, float]:
    """Every parameter's value in config ``cfg`` (SI), effects switched on included."""
    return {n: p.read(cfg) for n, p in parameter_table(cfg).items()}


def config_moduli(cfg) -> dict[str, float]:
    """{FE material: E [Pa]} of a config, in the reduced models' material names (a mesh
    housing's: every material's modulus_pa)."""
    if cfg.is_mesh:
        return {m.name: m.modulus_pa for m in cfg.housing.part.materials}
    return {m: p.read(cfg) for p in MODEL_PARAMETERS for m in p.materials}


def moduli_names(cfg) -> tuple[str, ...]:
    """The config's FE modulus parameters (:data:`MODULI` for the built-in housing)."""
    return tuple(n for n, p in parameter_table(cfg).items() if p.materials)


def effect_of(name: str) -> str | None:
    """The effect an updating parameter belongs to, None for the model's own."""
    return PARAMETERS[name].effect if name in PARAMETERS else None
