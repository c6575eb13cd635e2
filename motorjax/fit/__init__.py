"""Model updating by gradients (``python -m motorjax.fit``); see :mod:`motorjax.fit.job`."""

from motorjax.fit.job import FitError, FitResult, fit
from motorjax.fit.params import PARAMETERS, Parameter
from motorjax.fit.settings import FitSettings

__all__ = ["FitError", "FitResult", "FitSettings", "PARAMETERS", "Parameter", "fit"]
