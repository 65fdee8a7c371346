"""Equations layer: the dimensionless problem, the equations of motion, the formulas beside them.

Imports the models and core layers.
"""
