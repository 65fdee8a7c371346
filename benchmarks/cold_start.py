"""Cold start of the command line, as a newcomer meets it (results/cold_start.json).

Each command runs in a fresh process with an empty compilation cache, then again with the
cache the first run filled:

* ``jaxentry paper``: seconds until the first table (Table 1's exact columns) is printed,
  until its series columns are, and until the last table;
* ``jaxentry sweep`` (the default 25-trajectory grid, then a 4,096-trajectory one): seconds
  until the first progress line, and until the first call (compilation included) is done.

Run: ``python benchmarks/cold_start.py``.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import threading
import time

from _common import write


def _timed_lines(cmd: list[str], env: dict) -> dict:
    """Run ``cmd``; the time of each stdout and stderr line since the start."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, bufsize=1
    )
    seen: dict[str, list] = {"stdout": [], "stderr": []}

    def read(stream, key):
        for line in stream:
            seen[key].append((time.perf_counter() - t0, line.rstrip("\n")))

    threads = [
        threading.Thread(target=read, args=(proc.stdout, "stdout")),
        threading.Thread(target=read, args=(proc.stderr, "stderr")),
    ]
    for t in threads:
        t.start()
    rc = proc.wait()
    for t in threads:
        t.join()
    seen["total_s"] = time.perf_counter() - t0
    seen["returncode"] = rc
    return seen


def _first(lines, text: str) -> float | None:
    return next((t for t, line in lines if text in line), None)


def main() -> None:
    cli = [sys.executable, "-m", "jaxentry.cli"]
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        env = {k: v for k, v in os.environ.items() if not k.startswith("JAX_")}
        env["JAXENTRY_CACHE_DIR"] = os.path.join(tmp, "cache")
        for run in ("cold", "cached"):
            r = _timed_lines([*cli, "paper", "--progress"], env)
            assert r["returncode"] == 0, r["stderr"][-5:]
            results[f"paper_{run}"] = {
                "first_table_s": _first(r["stdout"], "Table 1."),
                "first_series_table_s": _first(r["stdout"], "Table 1, series"),
                "last_table_s": _first(r["stdout"], "Table 4."),
                "total_s": r["total_s"],
            }
            print("paper", run, results[f"paper_{run}"], flush=True)
        for name, grid in (
            ("sweep", []),
            ("sweep_4096", ["--speeds", "6000", "8000", "64", "--angles", "-20", "-2", "64"]),
        ):
            for run in ("cold", "cached"):
                out = os.path.join(tmp, "sweep.csv")
                r = _timed_lines([*cli, "sweep", *grid, "--output", out, "--progress"], env)
                assert r["returncode"] == 0, r["stderr"][-5:]
                results[f"{name}_{run}"] = {
                    "first_message_s": _first(r["stderr"], "compiling"),
                    "first_call_done_s": _first(r["stderr"], "first call done"),
                    "total_s": r["total_s"],
                }
                print(name, run, results[f"{name}_{run}"], flush=True)
    path = write("cold_start", {"commands": results})
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
