"""What float32 costs: the paper's cases solved in float64 and in float32.

Each precision runs in its own subprocess (jaxentry enables float64 at import unless
``JAXENTRY_FLOAT32=1``). Reports, per precision, the largest difference from the float64
solution at rtol 1e-10 and from the printed exact columns, and the sweep throughput.

    python benchmarks/precision.py
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
from _common import write  # noqa: E402

CHILD = r"""
import json, time, sys
import numpy as np, jax, jax.numpy as jnp
import jaxentry as je
rtol = float(sys.argv[1])
out = {"x64": bool(jax.config.jax_enable_x64), "rtol": rtol, "cases": {}}
for n in je.paper.CASES:
    p, v, e, alts = je.paper.case(n)
    tr = je.solve_exact(p, v, e, altitudes=alts, rtol=rtol, atol=rtol * 1e-2)
    out["cases"][n] = {"status": int(tr.status), "theta_deg": np.asarray(tr.theta_deg).tolist(),
                       "speed": np.asarray(tr.speed).tolist()}
p, v, e, alts = je.paper.case(1)
alts = jnp.asarray(alts)
g = -jnp.deg2rad(jnp.linspace(3.0, 8.0, 2048))
one = lambda x: je.solve_exact(p, v, je.EntryState(e.altitude, e.speed, x), altitudes=alts,
                               rtol=rtol, atol=rtol * 1e-2)
f = jax.jit(lambda x: jax.lax.map(one, x, batch_size=256))
jax.block_until_ready(f(g))
t0 = time.perf_counter(); jax.block_until_ready(f(g)); dt = time.perf_counter() - t0
out["us_per_trajectory"] = dt / 2048 * 1e6
print(json.dumps(out))
"""


def run(float32: bool, rtol: float) -> dict:
    env = dict(os.environ, JAXENTRY_FLOAT32="1" if float32 else "0")
    r = subprocess.run(
        [sys.executable, "-c", CHILD, str(rtol)], env=env, capture_output=True, text=True
    )
    if r.returncode:
        raise RuntimeError(r.stderr)
    return json.loads(r.stdout.strip().splitlines()[-1])


def main() -> None:
    import jaxentry as je

    ref = run(False, 1e-10)
    rows = []
    for label, f32, rtol in [
        ("float64 rtol 1e-10", False, 1e-10),
        ("float64 rtol 1e-6", False, 1e-6),
        ("float32 rtol 1e-6", True, 1e-6),
    ]:
        res = ref if (not f32 and rtol == 1e-10) else run(f32, rtol)
        d_ref_v = d_ref_t = d_tab_v = d_tab_t = 0.0
        for n in je.paper.CASES:
            c, c0, tab = res["cases"][str(n)], ref["cases"][str(n)], je.paper.table(n)
            v, t = (c["speed"], c["theta_deg"]) if c["status"] == 0 else ([float("nan")], [0])
            v, t = np.asarray(v), np.asarray(t)
            d_ref_v = max(d_ref_v, float(np.max(np.abs(v / np.asarray(c0["speed"]) - 1))))
            d_ref_t = max(d_ref_t, float(np.max(np.abs(t - np.asarray(c0["theta_deg"])))))
            d_tab_v = max(d_tab_v, float(np.max(np.abs(v / tab.exact_speed - 1))))
            d_tab_t = max(d_tab_t, float(np.max(np.abs(t - tab.exact_theta_deg))))
        rows.append(
            {
                "setting": label,
                "max_rel_speed_vs_float64": d_ref_v,
                "max_theta_deg_vs_float64": d_ref_t,
                "max_rel_speed_vs_printed": d_tab_v,
                "max_theta_deg_vs_printed": d_tab_t,
                "us_per_trajectory": res["us_per_trajectory"],
            }
        )
    path = write("precision", {"benchmark": "precision", "rows": rows})
    print(json.dumps(rows, indent=1))
    print(f"written to {path}")


if __name__ == "__main__":
    main()
