import os
import sys
from pathlib import Path

import jax

sys.path.insert(0, str(Path(__file__).resolve().parent))

# A persistent compilation cache makes repeated local runs faster; CI starts cold.
_cache = Path(__file__).resolve().parents[1] / ".jax_cache"
if os.environ.get("JAXENTRY_TEST_CACHE", "1") == "1":
    jax.config.update("jax_compilation_cache_dir", str(_cache))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.5)
