"""Execute the notebooks and store their outputs (figures inline as image/png).

    python notebooks/refresh.py          # every notebook in notebooks/
    python notebooks/refresh.py 01 04    # those whose file name starts with 01 or 04

Each notebook runs top to bottom in a fresh ``python3`` kernel with matplotlib's inline
backend (``MPLBACKEND`` is unset here, so the kernel picks it), and is written back in
place with its outputs. A notebook with a failing cell is not written. notebooks/make_01.py
writes notebook 01 without outputs: run this after it.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import nbclient
import nbformat

HERE = Path(__file__).resolve().parent


def refresh(path: Path, timeout: int = 1200) -> float:
    """Execute ``path`` and write it back with its outputs; the seconds it took."""
    nb = nbformat.read(path, as_version=4)
    client = nbclient.NotebookClient(
        nb,
        timeout=timeout,
        kernel_name="python3",
        record_timing=False,  # no per-cell timestamps: the stored diff stays the outputs
        resources={"metadata": {"path": str(path.parent)}},
    )
    start = time.perf_counter()
    client.execute()  # raises CellExecutionError on a failing cell: nothing is written
    seconds = time.perf_counter() - start
    nbformat.write(nb, path)
    return seconds


def main(argv: list[str]) -> int:
    os.environ.pop("MPLBACKEND", None)  # the kernel's own default: the inline backend
    paths = sorted(HERE.glob("*.ipynb"))
    if argv:
        paths = [p for p in paths if any(p.name.startswith(a) for a in argv)]
        if not paths:
            print(f"no notebook in {HERE} starts with {' or '.join(argv)}", file=sys.stderr)
            return 2
    for path in paths:
        print(f"{path.name}: running ...", flush=True)
        print(f"{path.name}: stored its outputs ({refresh(path):.0f} s)", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
