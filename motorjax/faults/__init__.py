"""Seeded faults for the reliability benchmark and tests (docs/guides/reliability.md).

===================  =================================================================
module               role
===================  =================================================================
``measurement_set``  damaged UFF files and manifests; judge ``python -m motorjax.io check``
``config``           damaged config keys and ``base`` chains; judge the loader's error
===================  =================================================================
"""
