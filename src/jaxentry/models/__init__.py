"""Models layer: entry state, planets, vehicles, atmospheres, aerodynamics, programs, paper cases.

Imports only :mod:`jaxentry.core`.
"""
