"""Studies layer: sweeps, corridors, fits, optimisation, sensitivities, Monte Carlo.

Imports the solvers and the layers below.
"""
