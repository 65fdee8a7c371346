"""Numerical configuration applied when jaxentry is imported.

jaxentry works in float64 by default: the series terms are O(eps^2) ~ 1e-6 and float32
(about 7 significant digits) cannot resolve them. Set the environment variable
``JAXENTRY_FLOAT32=1`` before importing jaxentry to leave JAX's default (float32) alone;
see the README for what that costs in accuracy.
"""

import os

import jax

FLOAT64 = os.environ.get("JAXENTRY_FLOAT32", "0") not in ("1", "true", "True")
if FLOAT64:
    jax.config.update("jax_enable_x64", True)
