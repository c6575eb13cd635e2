"""Measurement sets: validated UFF (datasets 58/58b, 15, 18, 164) plus ``manifest.toml``.

==============  ====================================================================
module          role
==============  ====================================================================
``uff``         UFF datasets 58/15/164 through pyuff: abscissae, SI ordinates, units
``uff_layout``  the fixed-width layout of UFF, ASCII and binary 58b, checked (and 58b
                data decoded) before pyuff reads a file
``frames``      dataset 18 coordinate systems: node positions and signed global axes
``manifest``    the manifest: records, their kinds, parts, nodes and roles; read/write
``__main__``    ``python -m motorjax.io check DIR``
==============  ====================================================================
"""

from motorjax.io.manifest import COHERENCE, FIT, FRF, HAMMER_PARTS, HELDOUT, KINDS, MOTOR, \
    ROLES, RUNUP, SPECTRUM, TIME, MeasurementError, MeasurementSet, Record, read_set, write_set

__all__ = ["COHERENCE", "FIT", "FRF", "HAMMER_PARTS", "HELDOUT", "KINDS", "MOTOR", "ROLES",
           "RUNUP", "SPECTRUM", "TIME", "MeasurementError", "MeasurementSet", "Record",
           "read_set", "write_set"]
