"""Gap diagnosis (``python -m motorjax.diagnose``): where the sim-to-real gap lies, which
unmodelled effect causes it, and how far it shrinks on data the fit never saw.

=================  ===================================================================
module             role
=================  ===================================================================
``gap``            the gap as labelled standardised residuals, one block per record
``localize``       the residuals grouped into physical features, ranked by share
``screen``         the score test of a candidate effect at the fitted point (no refit)
``profile``        the nonlinear cost along a screen's step: the refit gate and start
``attribute``      refit of a candidate, ΔQBIC, held-out shrink, the verdict
``job``            the diagnosis: base fit → localisation → screen → refit → verdict
``report``         report.md, the residual map and the ranking plots
``thesis``         the same steps on the thesis' own tables and sideband levels (--thesis)
``thesis_report``  its report.md and plots (assembly modes, sideband scans)
``__main__``       the command line
=================  ===================================================================
"""

from motorjax.diagnose.job import diagnose

__all__ = ["diagnose"]
