"""``report.md`` and the plots of a diagnosis: where the gap is, what causes it, how far
it shrank on data the fit never saw."""

from __future__ import annotations

import numpy as np

from motorjax.diagnose.attribute import EVIDENCE, JOB_START, heldout_agrees
from motorjax.fit.job import NOISE_RATIO_LIMIT
from motorjax.plots import png_bytes, subplots

TOP_FEATURES = 10             # features listed per role in the report


def optional(v, spec=".3g") -> str:
    """``v`` formatted, or "–" for None (a value a row does not have)."""
    return "–" if v is None else format(v, spec)


def _where(f: dict) -> str:
    if f["feature"] == "FRF band":
        return f"{f['record']}, {f['band_hz'][0]:.0f}–{f['band_hz'][1]:.0f} Hz"
    if f["feature"] == "mode":
        return f"{f['record']}, mode {f['mode']} at {f['measured_hz']:.0f} Hz"
    at = f" at {f['rpm']:.0f} RPM" if f.get("rpm") else ""
    if "band_hz" in f:
        return f"{f['feature']} {f['band_hz'][0]:.0f}–{f['band_hz'][1]:.0f} Hz{at}"
    return f"{f['feature']}{at}"


def summary(d: dict) -> str:
    """The verdict in plain words: where, what, and how far it shrank held out."""
    fit_feats = [f for f in d["localization"] if f["role"] == "fit" and f["share"]]
    where = "; ".join(f"{_where(f)} ({100 * f['share']:.0f} % of the misfit)"
                      for f in fit_feats[:3])
    g = d["gap"]
    level = (f"The fit records end at {g['fit_noise_ratio']:.2f}× the noise level and the "
             f"held-out ones at {optional(g['heldout_noise_ratio'], '.2f')}× (1 = noise alone).")
    v = d["verdict"]
    if v == "none":
        return (f"{level} The gap is at the noise level: no candidate effect is needed. "
                f"Largest residual features: {where}.{rejected_by_heldout(d)}")
    if v == "unexplained":
        return (f"{level} The gap is real and lies mostly at: {where}. No candidate of the "
                "library shrinks it on held-out data: an effect outside the library (a "
                f"geometry error, say) is the likelier cause.{rejected_by_heldout(d)}")
    best = next(r for r in d["ranking"] if r["effect"] == v)
    params = ", ".join(f"{k} = {x:.4g}" for k, x in best["parameters"].items())
    return (f"{level} The gap lies mostly at: {where}. It is caused by **{v}** ({params}): "
            f"adding it lowers the fit records to {best['gap_after']:.2f}× the noise level "
            f"(ΔQBIC {best['delta_qbic']:.1f}){heldout_words(best)}{compensation_words(best)}"
            f"{stand_in_words(d.get('stand_in'))}")


def stand_in_words(remainder: dict | None) -> str:
    """The warning when the named effects leave a gap above the noise level
    (:func:`motorjax.diagnose.job.stand_in`), or ""."""
    if remainder is None:
        return ""
    names = ", ".join(remainder["effects"])
    return (f" **Possibly a stand-in:** with {names} the fit records stay at "
            f"{optional(remainder['fit_noise_ratio'], '.2f')}× and the held-out ones at "
            f"{optional(remainder['heldout_noise_ratio'], '.2f')}× the noise level (above "
            f"{NOISE_RATIO_LIMIT:g}×). What remains is unexplained, and {names} may stand in "
            "for a cause outside the library; read the localisation for where it lies.")


def compensation_words(row: dict) -> str:
    """A sentence when the named effect's refit kept the updating job's start
    (:data:`motorjax.diagnose.attribute.JOB_START`), or "": the base fit had taken part
    of the effect up in the class's own parameters, so the class's fitted values there
    are not to be trusted (on the benchmark's large contact angle, an unbalance 3.7× the
    true one)."""
    if row.get("refit_from") != JOB_START:
        return ""
    return (" Its refit had to start where the updating job starts, not at the base fit:"
            " without it the model class had taken part of the effect up in its own"
            " parameters, so its fitted values are not to be trusted until the effect is"
            " added.")


def heldout_words(row: dict) -> str:
    """The end of the summary's sentence on a named effect: what the held-out records
    said about it (:func:`motorjax.diagnose.attribute.heldout_agrees`)."""
    before, after = row["heldout_before"], row["heldout_after"]
    if before is None or after is None:
        return "; there are no held-out records to check it on."
    if after < before:
        return (f" and the held-out records from {before:.2f}× to {after:.2f}×, "
                f"{100 * row['heldout_shrink']:.0f} % of their excess over the noise.")
    return (f". The held-out records cannot confirm it: their gap is at the noise level "
            f"before and after ({before:.2f}× → {after:.2f}×, both under "
            f"{NOISE_RATIO_LIMIT:g}×): they do not see the effect, and the refit opens no "
            "gap there. Only the fit records support it.")


def rejected_by_heldout(d: dict) -> str:
    """A sentence on the refitted candidates that the fit records support (ΔQBIC <
    EVIDENCE) but the held-out records do not (:func:`heldout_agrees`: it raises their
    gap, from above the noise level or from under it to over it), or "".

    Such a refit has found a point that fits the fit records better and predicts the
    records it never saw worse: the fit records alone cannot tell the effect's
    parameters from the model class's (in the benchmark's rotor_em_forces-typical-1 the
    contact angle's refit reached ΔQBIC −333.6 and raised the held-out gap, shrink
    −96 %, bench/RESULTS.md at 6bb3e22)."""
    rows = [r for r in d["ranking"] if r.get("delta_qbic") is not None
            and r["delta_qbic"] < EVIDENCE and not heldout_agrees(r)]
    return "".join(
        f" **{r['effect']}** fits the fit records better (ΔQBIC {r['delta_qbic']:.1f}) but "
        f"raises the held-out gap from {r['heldout_before']:.2f}× to "
        f"{r['heldout_after']:.2f}×, so it is not named: the fit records alone do not tell "
        "its parameters from the model class's (fitting records at other speeds too "
        "could)." for r in rows)


def markdown(d: dict) -> str:
    lines = [f"# Gap diagnosis: {d['config']} on {d['data']}", "",
             f"Verdict: **{d['verdict']}**", "", summary(d), "",
             f"Model class: effects {d['model_class'] or 'none'}; base fit converged: "
             f"{d['base_fit']['converged']}. Candidates: {', '.join(d['candidates'])}.", ""]
    moved = d.get("base_point")
    if moved:
        lines += [f"Base point: the {moved['stage']} stage re-minimised on the diagnosis' "
                  f"features (the defect lines added), cost {moved['cost_at_fit']:.6g} → "
                  f"{moved['cost']:.6g} in {moved['iterations']} iterations; the candidates "
                  "are judged against it.", ""]
    for role, title in (("fit", "Fit records"), ("heldout", "Held-out records")):
        feats = [f for f in d["localization"] if f["role"] == role and f["share"] is not None]
        lines += [f"## Where the gap lies: {title.lower()} (share of ½‖r‖²)", "",
                  "| feature | gap | share |", "|---|---|---|"]
        lines += [f"| {_where(f)} | {f['gap']:+.2f} {f['unit']} | {100 * f['share']:.1f} % |"
                  for f in feats[:TOP_FEATURES]]
        lines.append("")
    modes = [f for f in d["localization"] if f["feature"] == "mode"]
    if modes:
        lines += ["## Paired modes (LSCF, fit FRFs)", "",
                  "| record | mode | measured Hz | model Hz | error % | ζ measured | ζ model |",
                  "|---|---|---|---|---|---|---|"]
        lines += [f"| {m['record']} | {m['mode']} | {m['measured_hz']:.0f} | "
                  f"{optional(m['model_hz'], '.0f')} | {optional(m['gap'], '+.2f')} | "
                  f"{m['measured_damping']:.4f} | {optional(m['model_damping'], '.4f')} |"
                  for m in modes]
        lines.append("")
    if len(d.get("steps", ())) > 1 or len(d.get("selected", ())) > 1:
        lines += ["## Forward selection: one effect at a time", "",
                  "| step | model class | verdict | fit gap | held-out gap |", "|---|---|---|---|---|"]
        lines += [f"| {k} | {', '.join(st['model_class']) or 'none'} | {st['verdict']} | "
                  f"{optional(st['gap']['fit_noise_ratio'], '.2f')} | "
                  f"{optional(st['gap']['heldout_noise_ratio'], '.2f')} |"
                  for k, st in enumerate(d["steps"], start=1)]
        lines += ["", f"Effects added, in order: {', '.join(d['selected']) or 'none'}. Each "
                  "step's gaps are its base fit's, with the effects of the steps before it.",
                  ""]
    lines += ["## Candidates (best first)", "",
              "| effect | screen score | p | ΔQBIC | fit gap before → after | held-out before → "
              "after | held-out shrink | fitted parameters |", "|---|---|---|---|---|---|---|---|"]
    for r in d["ranking"]:
        params = "–" if not r["parameters"] else ", ".join(
            f"{k.split('.', 1)[1]} = {x:.3g}" for k, x in r["parameters"].items())
        shrink = "–" if r["heldout_shrink"] is None else f"{100 * r['heldout_shrink']:.0f} %"
        lines.append(f"| {r['effect']} | {r['screen_score']:.4g} | {r['p_value']:.2g} | "
                     f"{optional(r['delta_qbic'], '.1f')} | {optional(r['gap_before'], '.2f')} → "
                     f"{optional(r['gap_after'], '.2f')} | {optional(r['heldout_before'], '.2f')} → "
                     f"{optional(r['heldout_after'], '.2f')} | {shrink} | {params} |")
    lines += ["", "Gaps are ½‖r‖²/(m/2) of the standardised residuals (1 = the noise level; "
              "spectral levels against a 1 dB level floor). Plots: `residual_map.png`, "
              "`ranking.png`.", ""]
    return "\n".join(lines)


def residual_map_png(rmap: dict, title: str) -> bytes:
    """The FRF bands' gap (records × bands, dB rms) and the order lines' level error
    (orders × speeds, dB): diagnosis.json's ``residual_map``."""
    as_array = lambda m: np.asarray([[np.nan if x is None else x for x in row] for row in m],
                                    dtype=float)  # noqa: E731
    ids, bands, gap = rmap["frf"]["records"], rmap["frf"]["bands_hz"], as_array(
        rmap["frf"]["gap_db"])
    orders, rpms, err = rmap["orders"]["orders"], rmap["orders"]["rpm"], as_array(
        rmap["orders"]["error_db"])
    fig, (a, b) = subplots(1, 2, figsize=(13, 0.5 * max(len(ids), 6) + 2.5))
    if len(ids):
        m = a.imshow(gap, aspect="auto", cmap="magma_r", vmin=0.0)
        a.set_yticks(range(len(ids)), [i.replace("frf/", "") for i in ids], fontsize=7)
        a.set_xticks(range(len(bands)), [f"{lo:.0f}" for lo, _ in bands], rotation=90, fontsize=7)
        a.set_xlabel("FRF band from [Hz] (200 Hz wide)")
        fig.colorbar(m, ax=a, label="|model − measured| rms [dB]")
    a.set_title("FRF gap per record and band", fontsize=9)
    if len(rpms):
        lim = float(np.nanmax(np.abs(err))) if np.isfinite(err).any() else 1.0
        m = b.imshow(err, aspect="auto", cmap="RdBu_r", vmin=-lim, vmax=lim, origin="lower")
        b.set_yticks(range(len(orders)), [f"{k}X" for k in orders], fontsize=7)
        b.set_xticks(range(len(rpms)), [f"{r:.0f}" for r in rpms])
        b.set_xlabel("speed [RPM]")
        fig.colorbar(m, ax=b, label="order level, model − measured [dB]")
    b.set_title("Order lines per speed", fontsize=9)
    fig.suptitle(title, fontsize=10)
    return png_bytes(fig)


def ranking_png(d: dict) -> bytes:
    """Screen score (log) and held-out gap before/after per candidate."""
    rows = d["ranking"]
    fig, (a, b) = subplots(1, 2, figsize=(12, 0.45 * max(len(rows), 4) + 1.5))
    y = np.arange(len(rows))[::-1]
    a.barh(y, [max(r["screen_score"], 1e-3) for r in rows], color="C0")
    a.set_xscale("log")
    a.set_yticks(y, [r["effect"] for r in rows])
    a.set_xlabel("screen score (predicted χ² decrease)")
    a.set_title("Screening at the fitted point", fontsize=9)
    before = [r["heldout_before"] or np.nan for r in rows]
    after = [np.nan if r["heldout_after"] is None else r["heldout_after"] for r in rows]
    b.barh(y + 0.2, before, height=0.4, color="C7", label="before")
    b.barh(y - 0.2, after, height=0.4, color="C2", label="after refit")
    b.axvline(1.0, color="k", lw=0.8, ls="--")
    b.set_yticks(y, [r["effect"] for r in rows])
    b.set_xlabel("held-out gap (× noise level)")
    b.set_title(f"Held-out gap; verdict: {d['verdict']}", fontsize=9)
    b.legend(fontsize=8)
    return png_bytes(fig)
