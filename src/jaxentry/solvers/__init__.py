"""Solvers layer: the exact (diffrax) and series solutions, trajectory metrics, events, options.

Imports the equations, models and core layers.
"""
