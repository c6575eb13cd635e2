"""``report.md`` and the plot of the diagnosis on the thesis' numbers
(:mod:`motorjax.diagnose.thesis`): where the gap is, what explains it, what does not."""

from __future__ import annotations

import numpy as np

from motorjax.diagnose.report import optional
from motorjax.plots import png_bytes, subplots


def _assembly(d: dict) -> list[dict]:
    return [r for r in d["localization"] if r["feature"].startswith("assembly")]


def summary(d: dict) -> str:
    """The verdict in plain words."""
    rows = sorted(_assembly(d), key=lambda r: r["feature"])
    errors = "/".join(f"{r['error_percent']:+.0f}" for r in rows)
    top = d["localization"][0]
    v = d["verdict"]
    text = (f"The welded assembly, predicted from the calibrated components, misses Table 4.5 "
            f"by {errors} % (modes 1–4; the thesis' own FE: ≤ "
            f"{d['thesis_errors_percent']['assembly']} %). The largest share of the misfit "
            f"is {top['feature']} ({100 * top['share']:.0f} %). ")
    refitted = [r for r in d["ranking"] if r["delta_qbic"] is not None]
    if refitted:
        b = refitted[0]
        bound = " at the bound of its range" if b.get("at_bound") else ""
        text += (f"The best candidate, {b['effect']}, fitted to modes 1–2{bound}, brings them to "
                 f"{b['gap_after']:.3g}× the 2 % floor (from {b['gap_before']:.3g}×, "
                 f"ΔBIC {b['delta_qbic']:.1f}); the held-out modes 3–4 go from "
                 f"{b['heldout_before']:.3g}× to {b['heldout_after']:.3g}×. ")
    if v in ("none", "unexplained"):
        text += ("Verdict: **unexplained**: no candidate of the library closes the modes "
                 "it was not fitted to, so the cause lies outside the library (the covers' "
                 "geometry and the joint's real shape)." if v == "unexplained" else
                 "Verdict: **none**: the assembly is within the floor.")
    else:
        text += f"Verdict: **{v}**, confirmed on the held-out modes."
    return text


def markdown(d: dict) -> str:
    lines = ["# Gap diagnosis on the thesis' measured numbers", "",
             f"Reference: `{d['reference']}` (Tables 4.2–4.5, Figs. 3.14 and 5.4).", "",
             summary(d), "", "## Where the gap lies (share of ½‖r‖², r = error / 2 %)", "",
             "| feature | measured Hz | model Hz | error % | role | share |",
             "|---|---|---|---|---|---|"]
    lines += [f"| {r['feature']} | {r['band_hz'][0]:.0f} | {r['model_hz']:.0f} | "
              f"{r['error_percent']:+.2f} | {r['role']} | {100 * r['share']:.1f} % |"
              for r in d["localization"]]
    lines += ["", "## Candidates on the assembly (best first)", "",
              "| effect | screen score (modes 1–2) | ΔBIC | modes 1–2 gap before → after | "
              "held-out modes 3–4 before → after | fitted | modes after (Hz) |",
              "|---|---|---|---|---|---|---|"]
    for r in d["ranking"]:
        params = ", ".join(f"{k.split('.', 1)[-1]} = {x:.3g}"
                           + (" (at its bound)" if k in r.get("at_bound", ()) else "")
                           for k, x in r["parameters"].items()) or "–"
        modes = "/".join(f"{x:.0f}" for x in r.get("modes_after_hz", [])) or "–"
        lines.append(f"| {r['effect']} | {r['screen_score']:.4g} | "
                     f"{optional(r['delta_qbic'], '.1f')} | {optional(r['gap_before'])} → "
                     f"{optional(r['gap_after'])} | {optional(r['heldout_before'])} → "
                     f"{optional(r['heldout_after'])} | {params} | {modes} |")
    lines += ["", "A score of 0: the effect does not move natural frequencies, or only the "
              "wrong way (the one-sided test).", "",
              "Screen scores on the calibrated components (their own moduli projected out):", ""]
    for effect, scores in d["component_scores"].items():
        lines.append(f"- {effect}: " + ", ".join(f"{p} {s:.3g}" for p, s in scores.items()))
    run = d["running"]
    lines += ["", f"## Sidebands at {run['rpm']:.0f} RPM (target {run['target_db']:.0f} dB re "
              f"carrier ± {run['sigma_db']:.0f} dB, Fig. 5.4)", "",
              "| model | parameter | value | at bound | " + " | ".join(run["labels"]) +
              " [dB re carrier] | closes |", "|---|---|---|---|" + "---|" * len(run["labels"])
              + "---|",
              "| the config's (preloaded) | – | – | – | " + " | ".join(
                  f"{x:.1f}" for x in run["model"]["levels_db"]) + " | no |"]
    for c in run["candidates"]:
        lines.append(f"| {c['candidate']} | {c['parameter']} | {c['value']:.3g} {c['unit']} | "
                     f"{'yes' if c['at_bound'] else 'no'} | " + " | ".join(
                         f"{x:.1f}" for x in c["levels_db"]) + f" | "
                     f"{'yes' if c['closes'] else 'no'} |")
    kt = d["unexplained"]["KT"]
    band = d["unexplained"]["band_900_1000_hz_model_modes"]
    lines += ["", f"Levels read {run['floor_db']:.0f} dB re carrier at most: the floor the "
              "feature adds.", "", "## What stays unexplained", "",
              f"- **KT's geometry.** After its calibration the KT cover still misses its table "
              f"by up to {max(abs(r['error_percent']) for r in kt):.2f} % (the thesis' FE: ≤ "
              f"{d['thesis_errors_percent']['KT']} %); no candidate acts on the lone cover "
              "but the sensor's mass, whose score is given above.",
              "- **The 900–1000 Hz region** measured in the run-ups and at 10000 RPM "
              "(Section 5.2) is missing from the thesis' simulation. The motor model has "
              f"{len(band)} housing mode(s) in 850–1050 Hz"
              + (f" ({', '.join(f'{x:.0f}' for x in band)} Hz)" if band else "")
              + "; no candidate of the library adds one.", ""]
    return "\n".join(lines)


def modes_png(d: dict) -> bytes:
    """Assembly modes: measured, predicted, and after each candidate's refit."""
    rows = sorted(_assembly(d), key=lambda r: r["feature"])
    meas = np.asarray([r["band_hz"][0] for r in rows])
    fig, ax = subplots(1, 1, figsize=(8, 4))
    k = np.arange(1, meas.size + 1)
    ax.axhspan(-2, 2, color="0.9", label="±2 % floor")
    ax.plot(k, [r["error_percent"] for r in rows], "o-", color="C7", label="predicted (welded)")
    for i, r in enumerate(x for x in d["ranking"] if x.get("modes_after_hz")):
        ax.plot(k, 100 * (np.asarray(r["modes_after_hz"]) / meas - 1), "s--", color=f"C{i}",
                label=f"+ {r['effect']} (fitted to modes 1–2)")
    ax.axvline(2.5, color="k", lw=0.8)
    ax.text(2.6, ax.get_ylim()[1] * 0.9, "held out →", fontsize=8)
    ax.set_xticks(k)
    ax.set_xlabel("assembly mode (Table 4.5)")
    ax.set_ylabel("model / measured − 1 [%]")
    ax.set_title(f"Welded assembly against Table 4.5; verdict: {d['verdict']}", fontsize=9)
    ax.legend(fontsize=8)
    return png_bytes(fig)


def sidebands_png(d: dict) -> bytes:
    """Each running candidate's sideband levels over its scan, against the target."""
    run = d["running"]
    cands = run["candidates"]
    fig, axes = subplots(1, max(len(cands), 1), figsize=(4.2 * max(len(cands), 1), 3.8))
    axes = np.atleast_1d(axes)
    for ax, c in zip(axes, cands):
        ok = [s for s in c["scan"] if "levels_db" in s]
        x = np.asarray([s["value"] for s in ok]) * 1e6
        levels = np.asarray([s["levels_db"] for s in ok])
        for j, label in enumerate(run["labels"]):
            ax.plot(x, levels[:, j], "o-", ms=3, label=label)
        ax.axhspan(run["target_db"] - 2 * run["sigma_db"], run["target_db"] + 2 * run["sigma_db"],
                   color="0.9", label="Fig. 5.4 ± 2σ")
        ax.axvline(c["value"] * 1e6, color="k", lw=0.8, ls="--")
        ax.set_xscale("log")
        ax.set_xlabel(f"{c['parameter'].split('.')[-1]} [µm]")
        ax.set_ylabel("sideband − carrier [dB]")
        ax.set_title(c["candidate"], fontsize=9)
    axes[0].legend(fontsize=7)
    fig.suptitle(f"Sidebands at {run['rpm']:.0f} RPM: the model's "
                 f"{'/'.join(f'{x:.0f}' for x in run['model']['levels_db'])} dB", fontsize=10)
    return png_bytes(fig)
