"""Updating against the thesis' real numbers (the only real measurements we have).

Data (``data/atlas_reference.toml``): the measured free-free natural frequencies of
Tables 4.2–4.5 and two facts of the 10000 RPM spectrum (1X = 8.92 dB, assumed re
1 m/s² peak since the thesis does not state the reference; sideband spacing 14.5 Hz
around 2X). Stages, each by gradients:

1. each component's moduli to its table (Levenberg–Marquardt with explicit mode
   pairing: the measured modes are the first ones the test sees,
   :mod:`motorjax.flexbody.calibrate`);
2. the welded assembly as tested (empty bores) at those moduli, *predicted* against
   Table 4.5 (no freedom);
3. unbalance m·r to the 1X level and clearance to the sideband spacing.

The result is a table beside the thesis' own errors.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from motorjax.flexbody.calibration import FREE_MATERIALS, calibrate_part, pair_first_modes
from motorjax.flexbody.housing import load_part
from motorjax.fit.features import line_power, model_spacing_hz
from motorjax.fit.model import FitModel
from motorjax.least_squares import levenberg_marquardt
from motorjax.parameters import PARAMETERS, config_moduli, physical, physical_floats
from motorjax.simulate import static_equilibrium, steady_state

THESIS_ERRORS = {"KT": 0.84, "KTA": 0.95, "stator": 1.51, "assembly": 4.71}  # max |%|, Tables 4.2-4.5


def reference_path(config_source) -> Path:
    return Path(config_source).resolve().parent.parent / "data" / "atlas_reference.toml"


def load_reference(cfg, reference=None) -> tuple[Path, dict]:
    """(path, content) of the thesis figures (default: the config's data/atlas_reference.toml)."""
    ref_path = Path(reference) if reference else reference_path(cfg.source)
    with open(ref_path, "rb") as fh:
        return ref_path, tomllib.load(fh)


def calibrated_components(cfg, modal: dict, progress=print) -> tuple[dict, dict]:
    """(moduli by material [Pa], {part: table rows}) after calibrating KT, KTA and the
    stator each to its table (stage 1 of the module docstring)."""
    moduli, tables = config_moduli(cfg), {}
    for part in ("KT", "KTA", "stator"):
        _, body, e, rho = load_part(cfg, part)
        cal = calibrate_part(body, e, rho, part, modal[f"{part.lower()}_measured_hz"],
                             modal["stator_out_of_plane_hz"] if part == "stator" else None)
        moduli.update({m: cal.modulus[m] for m in FREE_MATERIALS[part]})
        measured = np.asarray(cal.sources) == "measured"
        tables[part] = _table_rows(cal.measured_hz[measured], cal.model_hz_after[measured],
                                   np.asarray(cal.pairing)[measured])
        progress(f"{part}: max error {np.max(np.abs(cal.error_percent[measured])):.2f} %")
    return moduli, tables


def fit_thesis(cfg, reference=None, progress=print) -> dict:
    ref_path, ref = load_reference(cfg, reference)
    modal, ss = ref["modal"], ref["steady_state_10000rpm"]
    moduli, components = calibrated_components(cfg, modal, progress)
    out = {"components": components, "reference": str(ref_path)}
    _, body, e, rho = load_part(cfg, "assembly")          # as tested: empty bores
    e = jnp.asarray([moduli.get(m.replace(" joint", " skirt"), float(e[i]))
                     for i, m in enumerate(body.materials)])
    meas = np.asarray(modal["assembly_measured_hz"])
    model_hz = np.asarray(body.natural_frequencies_hz(e, rho, 12))
    pairing = pair_first_modes(model_hz, meas)
    out["components"]["assembly"] = _table_rows(meas, model_hz[pairing], pairing)
    progress(f"assembly (predicted): max error "
             f"{np.max(np.abs(model_hz[pairing] / meas - 1)) * 100:.2f} %")
    out["running"] = _fit_running(cfg, ss, progress)
    return out


def _table_rows(measured, model, pairing) -> list:
    return [{"measured_hz": float(m), "model_mode": int(j) + 1, "model_hz": float(f),
             "error_percent": float(100 * (f / m - 1))}
            for m, f, j in zip(measured, model, pairing)]


def _fit_running(cfg, ss, progress) -> dict:
    fm = FitModel.from_config(cfg)
    rpm = 10000.0
    shaft = ss["shaft_hz"]
    names = ("unbalance_kg_m", "clearance_m")
    specs = [PARAMETERS[n] for n in names]
    values0 = fm.initial_values()

    def features(u):
        values = physical(names, u)
        motor = fm.motor_at(values)
        y0 = jax.lax.stop_gradient(static_equilibrium(motor))
        res = steady_state(motor, rpm, y0=y0)
        n = res.acceleration.shape[-1]
        freq = np.fft.rfftfreq(n, 1.0 / motor.settings.sample_hz)[:res.amplitude.shape[-1]]
        one_x = 10 * jnp.log10(line_power(freq, res.amplitude, rpm / 60.0))
        return one_x, model_spacing_hz(motor.bearings[fm.cfg.monitored_index], shaft)

    def residual(u):
        one_x, spacing = features(u)
        return jnp.stack([(one_x - ss["one_x_measured_db"]) / 0.1,
                          (spacing - ss["sideband_spacing_2x_hz"]) / 0.01])

    u0 = np.asarray([p.to_internal(values0[p.name]) for p in specs])
    before = [float(x) for x in features(jnp.asarray(u0))]
    st, _ = levenberg_marquardt(residual, u0, max_iterations=15,
                                progress=lambda s: progress(f"running: iteration {s.iteration}, "
                                                            f"cost {s.cost:.4g}"))
    after = [float(x) for x in features(jnp.asarray(st.u))]
    values = physical_floats(names, st.u)
    return {"parameters": values, "at_bound": [n for n in names if PARAMETERS[n].at_bound(values[n])],
            "one_x_db": {"measured": ss["one_x_measured_db"], "thesis_model": ss["one_x_thesis_model_db"],
                         "before": before[0], "after": after[0]},
            "spacing_2x_hz": {"measured": ss["sideband_spacing_2x_hz"], "before": before[1],
                              "after": after[1]},
            "converged": st.converged, "reason": st.reason}


def markdown(result: dict) -> str:
    lines = ["# Fit to the thesis' measured numbers", "",
             f"Reference: `{result['reference']}` (Tables 4.2–4.5, Section 5.2).", ""]
    for part, rows in result["components"].items():
        tag = "predicted, no free parameter" if part == "assembly" else "calibrated"
        lines += [f"## {part} ({tag})", "", "| mode | measured (Hz) | model mode | model (Hz) | "
                  "error (%) |", "|---|---|---|---|---|"]
        for k, r in enumerate(rows):
            lines.append(f"| {k + 1} | {r['measured_hz']:.0f} | {r['model_mode']} | "
                         f"{r['model_hz']:.0f} | {r['error_percent']:+.2f} |")
        worst = max(abs(r["error_percent"]) for r in rows)
        lines += ["", f"max |error| {worst:.2f} % (thesis: ≤ {THESIS_ERRORS[part]} %)", ""]
    run = result["running"]
    ox, sp = run["one_x_db"], run["spacing_2x_hz"]
    lines += ["## 10000 RPM", "", "| quantity | measured | thesis model | motorjax before | "
              "motorjax after |", "|---|---|---|---|---|",
              f"| 1X [dB re 1 m/s², assumed] | {ox['measured']} | {ox['thesis_model']} | "
              f"{ox['before']:.2f} | {ox['after']:.2f} |",
              f"| sideband spacing at 2X [Hz] | {sp['measured']} | ≈ 15 (3 %) | "
              f"{sp['before']:.2f} | {sp['after']:.2f} |", "",
              f"Fitted: unbalance {run['parameters']['unbalance_kg_m']:.3g} kg·m, clearance "
              f"{run['parameters']['clearance_m'] * 1e6:.2f} µm; at a bound: "
              f"{run['at_bound'] or 'none'}; {run['reason']}.", ""]
    if math.isfinite(ox["after"]) and abs(ox["after"] - ox["measured"]) > 0.3:
        lines += ["The 1X level is not reached within the parameter bounds: see docs/results/updating.md "
                  "(the thesis' dB reference is not stated).", ""]
    return "\n".join(lines)
