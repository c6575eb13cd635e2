"""Model updating by gradients (``python -m motorjax.fit``).

=============  =======================================================================
module         role
=============  =======================================================================
``settings``   the ``[fit]`` table: free parameters, start values, priors, data
``model``      FitModel: parameter values (:mod:`motorjax.parameters`) → motor and parts
``features``   spectral and FRF features and residuals, alike for model and data
``modal``      the measured modes: LSCF poles (sdypy-EMA), window-corrected damping
``search``     the FRF stages' starts: vmapped grid over the mode-setting parameters
               (the LM itself: :mod:`motorjax.least_squares`)
``job``        the staged job: components → assembly → running motor
``report``     report.md and the overlay plots
``inputs``     fit.json's digests of its config and data (``diagnose --fit``)
``thesis``     the fit to the thesis' published numbers (``--thesis``)
``__main__``   the command line
=============  =======================================================================
"""

from motorjax.fit.job import FitError, FitResult, fit
from motorjax.fit.settings import FitSettings
from motorjax.parameters import PARAMETERS, Parameter

__all__ = ["FitError", "FitResult", "FitSettings", "PARAMETERS", "Parameter", "fit"]
