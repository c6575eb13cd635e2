"""``report.md`` and the overlay plots of an updating job."""

from __future__ import annotations

import numpy as np

from motorjax.parameters import PARAMETERS


def _fmt(v) -> str:
    if v is None:
        return "–"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def modal_table(curves, coherence: dict) -> list[str]:
    """Thesis-style table of the fit FRFs' resonances: half-power f_n and ζ of the measured
    and the model FRF (before/after), the same estimator on both sides, nearest pairing;
    measured peaks only where the record's coherence (``coherence[id]``) is ≥ 0.9."""
    from motorjax.fit.features import half_power_modes, nearest_modes

    lines = ["## Natural frequencies and damping (half-power peaks of the fit FRFs)", "",
             "| record | mode | measured (Hz) | ζ measured | model before (Hz) | model after (Hz) | "
             "error after (%) | ζ model after |", "|---|---|---|---|---|---|---|---|"]
    for title, f, meas, before, after in curves:
        f_m, z_m = half_power_modes(f, meas, coherence=coherence[title])
        f_b, _ = half_power_modes(f, before)
        f_a, z_a = half_power_modes(f, after)
        if not (len(f_m) and len(f_b) and len(f_a)):
            continue
        pb, pa = nearest_modes(f_b, f_m), nearest_modes(f_a, f_m)
        for k, (fm, zm) in enumerate(zip(f_m, z_m)):
            lines.append(f"| {title} | {k + 1} | {fm:.0f} | {zm:.4f} | {f_b[pb[k]]:.0f} | "
                         f"{f_a[pa[k]]:.0f} | {100 * (f_a[pa[k]] / fm - 1):+.2f} | "
                         f"{z_a[pa[k]]:.4f} |")
    return lines + [""]


def markdown(result, data_name: str, config_source: str, curves=(), coherence=None) -> str:
    """curves: [(record id, freq, measured, model before, model after)] of the fit FRFs;
    coherence: record id → its coherence (for the resonance table)."""
    r = result
    lines = [f"# Model updating report: {config_source} on {data_name}", "",
             f"Converged: **{r.converged}**, {r.iterations} iterations, {r.seconds:.0f} s.", ""]
    lines += [f"- {m}" for m in r.messages] + ([""] if r.messages else [])
    lines += ["## Parameters", "", "| parameter | unit | initial | fitted | std (1σ) | change |",
              "|---|---|---|---|---|---|"]
    for name, p in r.parameters.items():
        change = 100 * (p["value"] / p["initial"] - 1) if p["initial"] else float("nan")
        lines.append(f"| {name} | {p['unit']} | {_fmt(p['initial'])} | {_fmt(p['value'])} | "
                     f"{_fmt(p['std'])} | {change:+.1f} % |")
    lines += ["", "## Stages", "", "| stage | free | iterations | evaluations | Jacobians | "
              "cost before | cost after | stop |", "|---|---|---|---|---|---|---|---|"]
    for s in r.stages:
        lines.append(f"| {s['stage']} | {', '.join(s['free'])} | {s['iterations']} | "
                     f"{s['evaluations']} | {s['jacobians']} | {s['cost_before']:.4g} | "
                     f"{s['cost_after']:.4g} | {s['reason']} |")
    lines += ["", "## Identifiability (Gauss–Newton correlation, |ρ| > 0.95 flagged)", ""]
    for s in r.stages:
        corr = np.asarray(s["correlation"], dtype=float)
        pairs = [(s["free"][i], s["free"][j], corr[i, j]) for i in range(len(s["free"]))
                 for j in range(i + 1, len(s["free"])) if abs(corr[i, j]) > 0.95]
        undefined = [s["free"][i] for i in range(len(s["free"]))
                     if not np.all(np.isfinite(corr[i]))]
        if undefined:
            lines += [f"- {s['stage']}: correlation undefined for {', '.join(undefined)} "
                      "(zero sensitivity or at a bound: the data do not determine them)"]
        if pairs:
            lines += [f"- {s['stage']}: the data cannot separate " + "; ".join(
                f"{a} and {b} (ρ = {c:+.3f})" for a, b, c in pairs)]
        elif not undefined:
            lines += [f"- {s['stage']}: all free parameters separable (max |ρ| = "
                      f"{np.nanmax(np.abs(corr - np.eye(len(corr)))) if len(corr) > 1 else 0:.2f})"]
    lines += [""] + (modal_table(curves, coherence) if curves else [])
    lines += ["## Metrics (model vs measured)", "", "| metric | before | after |", "|---|---|---|"]
    for k, v in r.metrics.items():
        lines.append(f"| {k} | {_fmt(v['before'])} | {_fmt(v['after'])} |")
    if not any("sideband spacing" in k for k in r.metrics):
        lines += ["", "Sideband spacing at 2X: not fitted; the measured pair does not stand "
                  "10 dB above the noise floor, so its estimate would pick noise."]
    lines += ["", "Plots: `frf_overlay.png` (fit FRFs), `spectrum_overlay.png` (10000 RPM).", ""]
    return "\n".join(lines)


def frf_overlay_png(curves) -> bytes:
    """curves: [(title, freq, measured, before, after)] inertance magnitudes."""
    from motorjax.plots import png_bytes, subplots

    n = len(curves)
    fig, axes = subplots(n, 1, figsize=(9, 2.4 * n), sharex=True)
    for ax, (title, f, meas, b, a) in zip(np.atleast_1d(axes), curves):
        ax.semilogy(f, np.abs(meas), "k", lw=1.0, label="measured (H1)")
        ax.semilogy(f, np.abs(b), "C1--", lw=0.8, label="model before")
        ax.semilogy(f, np.abs(a), "C0", lw=1.0, label="model after")
        ax.set_ylabel("|inertance| [m/s²/N]")
        ax.set_title(title, fontsize=9)
    np.atleast_1d(axes)[0].legend(fontsize=8)
    np.atleast_1d(axes)[-1].set_xlabel("frequency [Hz]")
    return png_bytes(fig)


def spectrum_overlay_png(f, meas, before, after, rpm) -> bytes:
    from motorjax.plots import png_bytes, subplots

    fig, ax = subplots(figsize=(10, 4.5))
    db = lambda a: 20 * np.log10(np.maximum(np.abs(a), 1e-12))  # noqa: E731
    ax.plot(f, db(meas), "k", lw=0.8, label="measured")
    ax.plot(f, db(before), "C1", lw=0.6, alpha=0.8, label="model before")
    ax.plot(f, db(after), "C0", lw=0.8, label="model after")
    for k in range(1, 20):
        ax.axvline(k * rpm / 60, color="0.85", lw=0.5, zorder=0)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("acceleration [dB re 1 m/s², peak]")
    ax.set_title(f"Accelerometer spectrum at {rpm:.0f} RPM (grey: shaft orders)")
    ax.set_ylim(bottom=max(-140, float(np.min(db(meas))) - 10))
    ax.legend(fontsize=8)
    return png_bytes(fig)


def parameter_table(result) -> list[tuple]:
    return [(n, PARAMETERS[n].unit, p["initial"], p["value"], p["std"])
            for n, p in result.parameters.items()]
