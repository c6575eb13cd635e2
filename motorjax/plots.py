"""Plots an NVH engineer looks at: Campbell diagrams, rendered to PNG bytes.

Figures are bare :class:`matplotlib.figure.Figure` objects, never pyplot's: importing
motorjax changes no matplotlib backend or state (a notebook keeps its inline plots).
"""

from __future__ import annotations

import io

import numpy as np
from matplotlib.figure import Figure

LABELLED_ORDERS = (1, 2, 3, 6, 8, 12, 16, 18)


def campbell_png(rpm, freq_hz, amplitude_db, *, title="Campbell diagram",
                 orders=LABELLED_ORDERS, dynamic_range_db=140.0) -> bytes:
    """Speed (y) against frequency (x), colour in dB re 1 m/s², labelled order lines.

    The colour scale spans ``dynamic_range_db`` below the strongest line: simulated
    spectra have no sensor noise, so the weak harmonics sit 100 dB under the EM lines.
    """
    rpm, freq, amp = np.asarray(rpm), np.asarray(freq_hz), np.asarray(amplitude_db)
    fig, ax = subplots(figsize=(10, 6))
    vmax = float(np.max(amp))
    if rpm.size > 1:
        mesh = ax.pcolormesh(freq, rpm, amp, shading="nearest", cmap="viridis",
                             vmin=vmax - dynamic_range_db, vmax=vmax)
        ylim = (rpm.min(), rpm.max())
    else:
        half = 50.0
        mesh = ax.pcolormesh(freq, np.array([rpm[0] - half, rpm[0] + half]),
                             np.vstack([amp[0], amp[0]]), shading="nearest", cmap="viridis",
                             vmin=vmax - dynamic_range_db, vmax=vmax)
        ylim = (rpm[0] - half, rpm[0] + half)
    speeds = np.linspace(ylim[0], ylim[1], 2)
    for k in orders:
        f_line = k * speeds / 60.0
        ax.plot(f_line, speeds, color="w", lw=0.6, ls="--", alpha=0.8)
        if f_line[-1] < freq.max():
            ax.text(f_line[-1], ylim[1], f"{k}X", color="k", fontsize=8, ha="center",
                    va="bottom", clip_on=False)
    ax.set_xlim(freq.min(), freq.max())
    ax.set_ylim(*ylim)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("shaft speed [RPM]")
    ax.set_title(title, pad=18)
    fig.colorbar(mesh, ax=ax, label="acceleration [dB re 1 m/s², peak]")
    return png_bytes(fig)


def subplots(nrows: int = 1, ncols: int = 1, *, figsize, sharex=False):
    """(figure, axes) of a new constrained-layout figure outside pyplot."""
    fig = Figure(figsize=figsize, layout="constrained")
    return fig, fig.subplots(nrows, ncols, sharex=sharex)


def png_bytes(fig) -> bytes:
    """The figure as PNG bytes (110 dpi)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    return buf.getvalue()
