"""``report.md`` and the overlay plots of an updating job."""

from __future__ import annotations

import numpy as np

from motorjax.fit.modal import BAND_HZ


def _fmt(v) -> str:
    if v is None:
        return "–"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def modal_table(curves, coherence: dict, window_s=None, band_hz=BAND_HZ) -> list[str]:
    """Thesis-style table of the fit FRFs' modes: f_n and ζ identified by LSCF on the
    measured FRF (coherence ``coherence[id]``) and the model's poles before and after
    paired with them (:func:`motorjax.fit.modal.paired_modes`; unpaired: –). ζ corrected
    for the window ``window_s`` that both the data and the model curves are seen through;
    the modes in ``band_hz`` (the fit's FRF band)."""
    from motorjax.fit.modal import paired_modes

    lines = ["## Natural frequencies and damping (LSCF modes of the fit FRFs)", "",
             "| record | mode | measured (Hz) | ζ measured | model before (Hz) | model after (Hz) | "
             "error after (%) | ζ model after |", "|---|---|---|---|---|---|---|---|"]
    for title, f, meas, before, after in curves:
        m, (b, a) = paired_modes(f, meas, coherence[title], (before, after), window_s, band_hz)
        near = [x.frequency_hz for x in m]
        for k, mode in enumerate(m):
            err = "–" if a[k] is None else f"{100 * (a[k].frequency_hz / near[k] - 1):+.2f}"
            lines.append(f"| {title} | {k + 1} | {near[k]:.0f} | {mode.damping_ratio:.4f} | "
                         f"{_fmt_hz(b[k])} | {_fmt_hz(a[k])} | {err} | "
                         f"{'–' if a[k] is None else f'{a[k].damping_ratio:.4f}'} |")
    return lines + [""]


def damping_table(stages) -> list[str]:
    """The per-mode damping: each structure's measured modes (LSCF, window-corrected),
    the model mode each one pairs with at the fitted values, by which rule, the pair's
    frequency offset and MAC, and the ζ the model mode takes (motorjax.fit.mode_damping);
    nothing under ``damping = "single"``."""
    rows = [(part, row) for s in stages for part, table in s.get("mode_pairs", {}).items()
            for row in table]
    if not rows:
        return []
    lines = ["## Damping per mode (measured modes and the model modes they pair with)", "",
             "Paired model modes take the measured ζ; the others keep the fitted "
             "damping_ratio. The housing takes the assembly's by MAC at their shared nodes.", "",
             "| structure | measured (Hz) | ζ measured | rule | model mode | model (Hz) | "
             "offset (%) | MAC |", "|---|---|---|---|---|---|---|---|"]
    for part, row in rows:
        paired = row["model_mode"] is not None
        lines.append(f"| {part} | {row['measured_hz']:.1f} | {row['damping_ratio']:.4f} | "
                     f"{row['rule']} | {row['model_mode'] if paired else 'unpaired'} | "
                     f"{_fmt(row['model_hz'])} | "
                     f"{'–' if not paired else format(row['offset_percent'], '+.2f')} | "
                     f"{_fmt(row['mac'])} |")
    return lines + [""]


def _fmt_hz(mode) -> str:
    return "–" if mode is None else f"{mode.frequency_hz:.0f}"


def markdown(result, data_name: str, config_source: str, curves=(), coherence=None,
             window_s=None, band_hz=BAND_HZ, rpm: float = 10000.0) -> str:
    """curves: [(record id, freq, measured, model before, model after)] of the fit FRFs;
    coherence: record id → its coherence (for the resonance table); window_s: the
    hammer tests' exponential-window time constant; band_hz: the fit's FRF band; rpm:
    the fitted steady state's speed (the spectrum overlay's)."""
    r = result
    lines = [f"# Model updating report: {config_source} on {data_name}", "",
             f"Converged: **{r.converged}**, {r.iterations} iterations, {r.seconds:.0f} s.", ""]
    lines += [f"- {m}" for m in r.messages] + ([""] if r.messages else [])
    lines += ["## Parameters", "", "std: the noise (scaled by the reduced χ²) and the model "
              "error the noise does not show (the considered parameters, the damping's scatter "
              "between modes); noise alone in the next column.", "",
              "| parameter | unit | initial | fitted | std (1σ) | 1σ / fitted | noise alone "
              "| change |", "|---|---|---|---|---|---|---|---|"]
    for name, p in r.parameters.items():
        change = 100 * (p["value"] / p["initial"] - 1) if p["initial"] else float("nan")
        rel = f"{100 * p['std'] / abs(p['value']):.1f} %" if p["std"] and p["value"] else "–"
        lines.append(f"| {name} | {p['unit']} | {_fmt(p['initial'])} | {_fmt(p['value'])} | "
                     f"{_fmt(p['std'])} | {rel} | {_fmt(p.get('std_noise'))} | "
                     f"{change:+.1f} % |")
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
    lines += [""] + damping_table(r.stages)
    lines += modal_table(curves, coherence, window_s, band_hz) if curves else []
    lines += ["## Metrics (model vs measured)", "", "| metric | before | after |", "|---|---|---|"]
    for k, v in r.metrics.items():
        lines.append(f"| {k} | {_fmt(v['before'])} | {_fmt(v['after'])} |")
    if not any("sideband spacing" in k for k in r.metrics):
        lines += ["", "Sideband spacing at 2X: not fitted; the measured pair does not stand "
                  "10 dB above the noise floor, so its estimate would pick noise."]
    lines += ["", f"Plots: `frf_overlay.png` (fit FRFs), `spectrum_overlay.png` ({rpm:.0f} RPM).",
              ""]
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


def spectrum_overlay_png(f, meas, before, after, rpm, em_lines=()) -> bytes:
    """The measured spectrum and the model's before and after the fit; ``em_lines``:
    (Hz, level dB, σ dB) of the EM lines a running class without phases predicts
    (:mod:`motorjax.fit.em_incoherent`), drawn as markers with ±σ; the legend sits below
    the axes, clear of the lines."""
    from motorjax.plots import png_bytes, subplots

    fig, ax = subplots(figsize=(10, 4.5))
    db = lambda a: 20 * np.log10(np.maximum(np.abs(a), 1e-12))  # noqa: E731
    ax.plot(f, db(meas), "k", lw=0.8, label="measured")
    ax.plot(f, db(before), "C1", lw=0.6, alpha=0.8, label="model before")
    ax.plot(f, db(after), "C0", lw=0.8,
            label="model after" + (" (EM lines: its own phase draw)" if len(em_lines) else ""))
    if len(em_lines):
        hz, level, sigma = np.asarray(em_lines, dtype=float).T
        ax.errorbar(hz, level, yerr=sigma, fmt="o", color="C3", ms=4, capsize=3,
                    label="model after: EM line power in ±2.5 Hz, expected ± σ over phases")
    for k in range(1, 20):
        ax.axvline(k * rpm / 60, color="0.85", lw=0.5, zorder=0)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("acceleration [dB re 1 m/s², peak]")
    ax.set_title(f"Accelerometer spectrum at {rpm:.0f} RPM (grey: shaft orders)")
    ax.set_ylim(bottom=max(-140, float(np.min(db(meas))) - 10))
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)
    return png_bytes(fig)
