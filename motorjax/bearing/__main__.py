"""Bearing calculator: ``python -m motorjax.bearing CONFIG [--rpm R] [--contact-angle RAD] [--json]``.

Prints the Hertz contact stiffnesses (Eqs. 2.13–2.20), the contact circle radii
(Fig. 4.2) and the bearing frequencies. ``bpfo_hz`` … ``ftf_hz`` are Eqs. 2.8–2.12 with
the nominal ball and pitch diameters and the contact angle (the thesis' Section 5.4
check); ``model_*`` are the values the simulator uses, from the contact circles.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

from motorjax.bearing.frequencies import bearing_frequencies
from motorjax.bearing.geometry import contact_circles, nominal_circles
from motorjax.bearing.hertz import ball_stiffness, contact_stiffness
from motorjax.cli import UsageError, run
from motorjax.load import load_config

N_PER_MM15 = 1e3**1.5  # 1 N/mm^1.5 in N/m^1.5


def bearing_report(b, rpm: float, contact_angle: float | None = None) -> dict:
    """The calculator's numbers for bearing config ``b`` (one of ``cfg.bearings``) as one
    flat dict (SI, keys carry units)."""
    alpha = b.contact_angle_rad if contact_angle is None else contact_angle
    if not (0.0 <= alpha <= math.pi / 4):
        raise UsageError(f"--contact-angle: expected a value in [0, π/4] rad, got {alpha}")
    if not (math.isfinite(rpm) and rpm > 0):
        raise UsageError(f"--rpm: expected a finite speed > 0 RPM, got {rpm}")
    k_i = float(contact_stiffness(b.ball_radius_m, b.inner_groove_radius_m,
                                  b.inner_groove_curvature_radius_m, b.youngs_modulus_pa,
                                  b.poisson_ratio, inner=True))
    k_o = float(contact_stiffness(b.ball_radius_m, b.outer_groove_radius_m,
                                  b.outer_groove_curvature_radius_m, b.youngs_modulus_pa,
                                  b.poisson_ratio, inner=False))
    if b.geometry == "nominal":
        cc = nominal_circles(b.inner_groove_radius_m, b.outer_groove_radius_m)
    else:
        cc = contact_circles(b.inner_groove_radius_m, b.inner_groove_curvature_radius_m,
                             b.outer_groove_radius_m, b.outer_groove_curvature_radius_m,
                             b.ball_radius_m, alpha, b.clearance_m)
    f = rpm / 60.0
    pitch = b.inner_groove_radius_m + b.outer_groove_radius_m
    fr = bearing_frequencies(f, b.n_balls, 2 * b.ball_radius_m, pitch, alpha)
    model = bearing_frequencies(f, b.n_balls, cc.effective_ball_diameter, cc.pitch_diameter, 0.0)
    out = {
        "bearing": b.name, "rpm": rpm, "shaft_hz": f, "contact_angle_rad": alpha,
        "geometry": b.geometry,
        "k_inner_N_per_m1.5": k_i, "k_outer_N_per_m1.5": k_o,
        "k_ball_N_per_m1.5": float(ball_stiffness(k_i, k_o)),
        "inner_contact_radius_m": float(cc.inner_radius),
        "outer_contact_radius_m": float(cc.outer_radius),
        "effective_ball_diameter_m": float(cc.effective_ball_diameter),
    }
    for name, vals in (("", fr), ("model_", model)):
        for key in ("bpfo_hz", "bpfi_hz", "bsf_hz", "ftf_hz"):
            out[name + key] = float(getattr(vals, key))
    return out


def _print_table(r: dict) -> None:
    print(f"{r['bearing']}: deep-groove ball bearing at {r['rpm']:.1f} RPM (shaft {r['shaft_hz']:.3f} Hz), "
          f"contact angle {r['contact_angle_rad']:.4f} rad, geometry {r['geometry']}")
    print(f"  Hertz stiffness inner  {r['k_inner_N_per_m1.5']:.4e} N/m^1.5 "
          f"({r['k_inner_N_per_m1.5'] / N_PER_MM15:.4e} N/mm^1.5)")
    print(f"  Hertz stiffness outer  {r['k_outer_N_per_m1.5']:.4e} N/m^1.5 "
          f"({r['k_outer_N_per_m1.5'] / N_PER_MM15:.4e} N/mm^1.5)")
    print(f"  ball (series)          {r['k_ball_N_per_m1.5']:.4e} N/m^1.5")
    print(f"  contact radius inner   {r['inner_contact_radius_m'] * 1e3:.4f} mm")
    print(f"  contact radius outer   {r['outer_contact_radius_m'] * 1e3:.4f} mm")
    print(f"  effective ball dia.    {r['effective_ball_diameter_m'] * 1e3:.4f} mm")
    print("                  Eqs. 2.8-2.12 (nominal d, d_m, alpha)   model (contact circles)")
    for key, label in (("bpfo_hz", "BPFO"), ("bpfi_hz", "BPFI"), ("bsf_hz", "BSF"),
                       ("ftf_hz", "FTF")):
        print(f"  {label:<5} [Hz]    {r[key]:12.3f}                            {r['model_' + key]:12.3f}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m motorjax.bearing", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("config", help="motor config (TOML)")
    parser.add_argument("--rpm", type=float, default=10000.0, help="shaft speed [RPM], default 10000")
    parser.add_argument("--contact-angle", type=float, default=None,
                        help="contact angle [rad] overriding the config, in [0, π/4]")
    parser.add_argument("--bearing", default=None,
                        help="the [[bearings]] position to report (default: the first)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    cfg = load_config(args.config)
    b = cfg.bearings[0] if args.bearing is None else cfg.bearing(args.bearing)
    report = bearing_report(b, args.rpm, args.contact_angle)
    if args.json:
        print(json.dumps(report))
    else:
        _print_table(report)
    return 0


if __name__ == "__main__":
    sys.exit(run(main))
