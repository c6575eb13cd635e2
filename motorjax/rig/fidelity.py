"""``python -m motorjax.rig.fidelity TRUTH MODEL``: what differs between a rig's truth and
a fitted model class, and how much each difference moves the fitted features.

The baseline is the truth with every fidelity axis set back to the model's value
(the truth's effects kept, so that only the model-form differences remain). Each row
then moves one axis to the truth's value alone and reports:
- the shift of the first elastic modes of the hammer-tested assembly (max |Δf/f|, %);
- the largest change of those modes' damping ratios (%);
- the change of the order lines of the 10000 RPM spectrum (max |ΔdB| over the orders
  the fit uses, 1X to ``measurement.max_order``, and which order).
The last row moves every axis together (the truth itself).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys

import numpy as np

from motorjax.assemble import motor_from_config
from motorjax.cli import run
from motorjax.fit.features import line_power
from motorjax.load import load_config
from motorjax.rig import part_body
from motorjax.simulate import steady_state

_STEP = ("simulation", ("step_hz", "output_decimation"))
AXES = (
    ("RK4 step", (_STEP,)),
    ("retained modes (at the step they need)", (("flexbody", ("n_modes",)), _STEP)),
    ("seat compliance", (("flexbody", ("seat_compliance",)),)),
    ("modal damping scatter", (("flexbody", ("damping_scatter", "damping_seed")),)),
    ("EM amplitude scatter", (("excitation", ("amplitude_scatter",)),)),
    ("EM phases", (("excitation", ("phase_seed",)),)),
    ("lamination shear modulus", (("flexbody", ("lamination_shear_modulus_pa",)),)),
    ("screw modulus", (("flexbody", ("screw_modulus_pa",)),)),
    ("part densities", (("flexbody", ("kt_density_scale", "kta_density_scale",
                                      "stator_density_scale")),)),
    ("suspension", (("housing", ("suspension_hz",)),)),
)
"""(label, ((config section, fields), ...)): one row per fidelity axis."""
N_FIRST_MODES = 4
ELASTIC_ABOVE_HZ = 100.0        # the suspension's modes lie at ~5 Hz, the first elastic at 872 Hz


def _fields(axes):
    return [(section, f) for _, parts in axes for section, fields in parts for f in fields]


def with_axes(cfg, source, axes):
    """``cfg`` with the fields of ``axes`` taken from ``source``."""
    for section, f in _fields(axes):
        sub = dataclasses.replace(getattr(cfg, section), **{f: getattr(getattr(source, section), f)})
        cfg = dataclasses.replace(cfg, **{section: sub})
    return cfg


def differing_axes(truth, model) -> list:
    """The axes on which ``truth`` and ``model`` differ."""
    return [a for a in AXES if any(getattr(getattr(truth, s), f) != getattr(getattr(model, s), f)
                                   for s, f in _fields([a]))]


def first_modes(cfg) -> tuple[np.ndarray, np.ndarray]:
    """(f [Hz], ζ) of the first elastic modes of the hammer-tested assembly."""
    body = part_body(cfg, "assembly", "accelerometer")       # with the sensor, as tested
    f = np.asarray(body.omega) / (2 * np.pi)
    elastic = np.flatnonzero(f > ELASTIC_ABOVE_HZ)           # not the suspension's modes
    order = elastic[np.argsort(f[elastic])][:N_FIRST_MODES]
    return f[order], np.asarray(body.zeta)[order]


def order_levels(cfg, rpm: float = 10000.0) -> dict:
    """Order-line levels [dB re 1 m/s²] of the steady state at ``rpm``, 1X to the
    config's ``measurement.max_order``."""
    res = steady_state(motor_from_config(cfg), rpm)
    f, a = np.asarray(res.freq_hz), np.asarray(res.amplitude)
    return {k: 10 * np.log10(float(line_power(f, a, k * rpm / 60.0)))
            for k in range(1, cfg.measurement.max_order + 1)}


def table(truth, model, progress=print) -> list[dict]:
    """One row per differing axis (and the total): the feature changes it causes."""
    axes = differing_axes(truth, model)
    base = with_axes(truth, model, AXES)
    f0, z0 = first_modes(base)
    l0 = order_levels(base)
    rows = []
    for label, axis in [(a[0], [a]) for a in axes] + [("all together (the truth)", axes)]:
        progress(f"fidelity: {label}")
        cfg = with_axes(base, truth, axis)
        f, z = first_modes(cfg)
        levels = order_levels(cfg)
        d = {k: levels[k] - l0[k] for k in l0}
        worst = max(d, key=lambda k: abs(d[k]))
        rows.append({"axis": label, "model": _values(model, axis), "truth": _values(truth, axis),
                     "first_modes_shift_percent": float(np.max(np.abs(f / f0 - 1)) * 100),
                     "first_modes_damping_change_percent": float(np.max(np.abs(z / z0 - 1)) * 100),
                     "order_db": d, "worst_order": worst})
    return rows


def _values(cfg, axes) -> str:
    """"field=value, ..." of one axis ("" for several)."""
    if len(axes) != 1:
        return ""
    return ", ".join(f"{f}={getattr(getattr(cfg, s), f)}" for s, f in _fields(axes))


def markdown(rows) -> str:
    lines = ["| axis | model | truth | first 4 assembly modes, max shift % | their ζ, max change % "
             "| order lines at 10000 RPM, max change dB (order) |",
             "|---|---|---|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['axis']} | {r['model']} | {r['truth']} | "
                     f"{r['first_modes_shift_percent']:.2f} | "
                     f"{r['first_modes_damping_change_percent']:.1f} | "
                     f"{r['order_db'][r['worst_order']]:+.2f} ({r['worst_order']}X) |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m motorjax.rig.fidelity", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("truth_config")
    parser.add_argument("model_config")
    args = parser.parse_args(argv)
    rows = table(load_config(args.truth_config), load_config(args.model_config),
                 progress=lambda m: print(m, file=sys.stderr, flush=True))
    print(markdown(rows))
    return 0


if __name__ == "__main__":
    sys.exit(run(main))
