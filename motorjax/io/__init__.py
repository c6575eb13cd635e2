"""Measurement sets: validated UFF (datasets 58, 15, 164) plus ``manifest.toml``."""

from motorjax.io.manifest import MeasurementError, MeasurementSet, Record, read_set, write_set

__all__ = ["MeasurementError", "MeasurementSet", "Record", "read_set", "write_set"]
