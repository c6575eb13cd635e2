"""Where the gap lies: standardised residuals grouped into physical features.

Each record's block (:mod:`motorjax.diagnose.gap`) is cut into features:

* an FRF record: 200 Hz bands over the motor's FRF lines (the Atlas' 100–3200 Hz; gap:
  rms model − measured, dB);
* a spectrum record: each order line kX at its speed, the sideband pair at 2X and its
  spacing, the bearing defect lines k·BPFO and k·BPFI, the resonance-band levels and
  the overall level (gap: level error, dB; the spacing in Hz);

and each feature's **share** is its part of ½‖r‖² over the records of its role, so the
shares of the fit records add up to 1 and so do those of the held-out ones. The list
comes ranked by share. Paired modes (:func:`mode_features`: LSCF frequency and damping,
measured and model) are reported beside them with their errors; they are a view of the
same FRF residuals, so they carry no share of their own.

The residual map (:func:`residual_map`) is the FRF bands' gap as a records × bands
matrix and the order lines' level error as an orders × speeds one.
"""

from __future__ import annotations

import numpy as np

from motorjax.fit.features import ATLAS_FEATURES, FeatureSet

BAND_WIDTH_HZ = 200.0


def frf_bands(band_hz: tuple[float, float]) -> tuple[tuple[float, float], ...]:
    """The 200 Hz bands an FRF record's gap is cut into over ``band_hz``."""
    lo, hi = band_hz
    return tuple((a, min(a + BAND_WIDTH_HZ, hi)) for a in np.arange(lo, hi, BAND_WIDTH_HZ))


def _spectrum_feature(label: str, rpm: float, centres_hz: dict) -> dict:
    """The descriptor of a spectrum residual: its feature name with an order or band."""
    shaft = rpm / 60.0
    if label.startswith("order "):
        return {"feature": label, "order": int(label.split()[1][:-1])}
    if label.startswith("band "):
        lo, hi = label.split()[1].split("-")
        return {"feature": "resonance band level", "band_hz": [float(lo), float(hi)]}
    if label.startswith("overall "):
        lo, hi = label.split()[1].split("-")
        return {"feature": "overall level", "band_hz": [float(lo), float(hi)]}
    if label.startswith("sideband"):
        return {"feature": "sideband pair 2X", "order": 2}
    if label in centres_hz:                    # a bearing defect line, "BPFO 2"
        return {"feature": label, "order": centres_hz[label] / shaft}
    raise ValueError(f"unknown spectrum feature {label!r}")


def localize(bs, features: FeatureSet = ATLAS_FEATURES) -> list[dict]:
    """The features of the blocks ``bs`` (one role), ranked by share (module docstring)."""
    total = sum(float(b.residual @ b.residual) for b in bs) or 1.0
    top = features.frf_band_hz[1]
    out = []
    for b in bs:
        if b.kind == "frf":
            f = np.asarray(b.labels)
            for lo, hi in frf_bands(features.frf_band_hz):
                m = (f >= lo) & ((f < hi) if hi < top else (f <= hi))
                out.append({"feature": "FRF band", "record": b.record, "part": b.part,
                            "role": b.role, "band_hz": [float(lo), float(hi)],
                            "gap": float(np.sqrt(np.mean(b.error[m] ** 2))), "unit": "dB rms",
                            "share": float(b.residual[m] @ b.residual[m]) / total})
            continue
        groups: dict = {}
        for label, r, e in zip(b.labels, b.residual, b.error):
            d = _spectrum_feature(label, b.rpm, b.centres_hz)
            key = "sideband pair 2X" if label.startswith("sideband") else label
            g = groups.setdefault(key, {**d, "record": b.record, "part": b.part,
                                        "role": b.role, "rpm": b.rpm, "r2": 0.0, "e": []})
            g["r2"] += float(r * r)
            if not label.startswith("sideband spacing"):
                g["e"].append(float(e))
        for g in groups.values():
            e = np.asarray(g.pop("e"))
            g["gap"] = float(np.sqrt(np.mean(e ** 2))) if len(e) > 1 else float(e[0])
            g["unit"] = "dB rms" if len(e) > 1 else "dB"
            g["share"] = g.pop("r2") / total
            out.append(g)
    return sorted(out, key=lambda d: -d["share"])


def mode_features(fm, data, values: dict, pairs) -> list[dict]:
    """Paired modes of the FRF records ``pairs`` [(FRF, coherence)]: LSCF natural
    frequency and damping, measured and model (:func:`motorjax.fit.modal.paired_modes`)."""
    from motorjax.fit.modal import paired_modes

    out = []
    for rec, coh in pairs:
        h = np.asarray(fm.hammer_frf(rec, values, data.exponential_window_s))
        measured, (model,) = paired_modes(rec.x, rec.data, coh.data, (h,),
                                          data.exponential_window_s, fm.features.frf_band_hz)
        for k, (m, p) in enumerate(zip(measured, model)):
            out.append({"feature": "mode", "record": rec.id, "part": rec.part, "role": rec.role,
                        "mode": k + 1, "band_hz": [m.frequency_hz, m.frequency_hz],
                        "measured_hz": m.frequency_hz, "measured_damping": m.damping_ratio,
                        "model_hz": None if p is None else p.frequency_hz,
                        "model_damping": None if p is None else p.damping_ratio,
                        "gap": None if p is None else 100 * (p.frequency_hz / m.frequency_hz - 1),
                        "unit": "% in frequency", "share": None})
    return out


def residual_map(bs, features: FeatureSet = ATLAS_FEATURES) -> dict:
    """{"frf": (record ids, bands, gap dB [records × bands]), "orders": (orders, rpms,
    level error dB [orders × speeds])} of the blocks ``bs``."""
    frf = [b for b in bs if b.kind == "frf"]
    spectra = sorted((b for b in bs if b.kind == "spectrum"), key=lambda b: b.rpm)
    feats = [f for f in localize(frf, features) if f["feature"] == "FRF band"]
    ids = [b.record for b in frf]
    bands = frf_bands(features.frf_band_hz)
    gap = np.full((len(ids), len(bands)), np.nan)
    for f in feats:
        gap[ids.index(f["record"]), [list(x) for x in bands].index(f["band_hz"])] = f["gap"]
    orders = features.orders
    level = np.full((len(orders), len(spectra)), np.nan)
    for j, b in enumerate(spectra):
        for label, e in zip(b.labels, b.error):
            if label.startswith("order "):
                level[orders.index(int(label.split()[1][:-1])), j] = e
    return {"frf": (ids, bands, gap),
            "orders": (orders, [b.rpm for b in spectra], level)}
