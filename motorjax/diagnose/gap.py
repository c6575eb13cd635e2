"""The gap between a model and a measurement set, as labelled standardised residuals.

The diagnosis works on the residuals the updating job minimises, one block per record:

* an FRF record: the ln-magnitude residual of each line 100–3200 Hz with coherent
  signal divided by its standard error (model-error floor and H1 random error,
  :mod:`motorjax.fit.features`),
  the model seen through the hammer test's exponential window;
* a spectrum record: each feature's level error over the 1 dB level weight (orders
  1X–19X, sidebands, resonance bands, the overall level, **and the bearing defect lines**
  k·BPFO, k·BPFI, k = 1–3, which the updating job does not fit but a defect would move),
  and the sideband-spacing error; of a time record (``measurement.running_records =
  "time"``, :mod:`motorjax.fit.running_records`) its spectrum's features and its
  envelope lines, with no sideband spacing.

So ½‖r‖² ≈ m/2 for a block whose model is right up to the noise (FRFs) or the level
floor (spectra): the noise-level test of the updating job (:data:`motorjax.fit.job.NOISE_RATIO_LIMIT`).

The stages of the score test and of the refits are the job's (components, assembly,
running, :data:`motorjax.fit.job.STAGES`); :func:`stage_residual` builds a stage's
residual with the diagnosis' running features.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from motorjax.fit.features import informative_lines
from motorjax.fit.job import SPACING_SIGMA_HZ, defect_lines, frf_pairs, frf_stage_residual, \
    running_residual, running_targets, stage_named
from motorjax.fit.job import stage_residual as fit_stage_residual
from motorjax.flexbody.housing import hammer_parts
from motorjax.io import MOTOR


@dataclass(frozen=True)
class Block:
    """The standardised residuals of one record: ``labels[i]`` says what ``residual[i]``
    is (the line's frequency [Hz] for an FRF, the feature's name for a spectrum)."""

    record: str
    role: str
    kind: str              # "frf" | "spectrum"
    part: str
    rpm: float | None
    labels: tuple
    residual: np.ndarray   # standardised
    error: np.ndarray      # model − measured: dB (FRF lines, levels), Hz (the spacing)
    centres_hz: dict = field(default_factory=dict)   # the named extra lines [Hz]

    @property
    def cost(self) -> float:
        return 0.5 * float(self.residual @ self.residual)


def blocks(fm, data, values: dict, role: str, averages: int) -> list[Block]:
    """Every FRF and spectrum record of ``role`` as a :class:`Block` at ``values``."""
    out = []
    for rec, coh in frf_pairs(data, hammer_parts(fm.cfg), role):
        r = np.asarray(frf_stage_residual(fm, [(rec, coh)], [], values, averages,
                                          data.exponential_window_s)(np.zeros(0)))
        f = np.asarray(rec.x)
        band = informative_lines(coh.data, f, averages, fm.features.frf_band_hz)  # r's lines
        h = np.asarray(fm.hammer_frf(rec, values, data.exponential_window_s))
        err = 20 * np.log10(np.abs(h[band]) / np.abs(np.asarray(rec.data)[band]))
        out.append(Block(rec.id, role, "frf", rec.part, None, tuple(map(float, f[band])), r,
                         err))
    for target in running_targets(fm, data, lambda rec: defect_lines(rec, fm), role, values):
        r = np.asarray(running_residual(fm, target, [], values)(np.zeros(0)))
        labels = target.residual_labels()
        scale = np.asarray([SPACING_SIGMA_HZ if k.startswith("sideband spacing")
                            else target.sigma_db(k) for k in labels])
        lines = dict(target.lines_hz) | (target.envelope.lines_hz if target.envelope else {})
        out.append(Block(target.record_id, role, "spectrum", MOTOR, target.rpm,
                         tuple(labels), r, r * scale, lines))
    return out


def noise_ratio(bs: list[Block]) -> float | None:
    """½‖r‖² over the blocks / (m/2): 1 when the model is right up to the noise."""
    m = sum(b.residual.size for b in bs)
    return sum(b.cost for b in bs) / (0.5 * m) if m else None


def stage_residual(fm, stage: str, data, names, fixed: dict, averages: int):
    """u ↦ r of the fit's stage ``stage`` (:func:`motorjax.fit.job.stage_residual`), the
    running stage with the defect lines among its features."""
    return fit_stage_residual(fm, stage_named(fm.cfg, stage), data, names, fixed, averages,
                              lambda rec: defect_lines(rec, fm))
