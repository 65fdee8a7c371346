"""Writing rows of results as a readable table, CSV or JSON (used by the CLI)."""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Sequence

FORMATS = ("table", "csv", "json")


def render(rows: Sequence[dict], fmt: str = "table", *, title: str | None = None) -> str:
    """Render ``rows`` (dicts with the same keys) as ``table``, ``csv`` or ``json`` text.

    The table rounds for reading; CSV and JSON keep every float exactly.
    """
    if fmt not in FORMATS:
        raise ValueError(f"format must be one of {FORMATS}; got {fmt!r}")
    if fmt == "json":
        return json.dumps([{k: _jsonable(v) for k, v in r.items()} for r in rows], indent=1)
    if not rows:
        return ""
    keys = list(rows[0])
    if fmt == "csv":
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=keys, lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({k: _exact(r[k]) for k in keys})
        return buf.getvalue()
    cells = [[_fmt(r[k]) for k in keys] for r in rows]
    widths = [max(len(k), *(len(c[i]) for c in cells)) for i, k in enumerate(keys)]
    lines = [] if title is None else [title]
    lines.append("  ".join(k.rjust(w) for k, w in zip(keys, widths, strict=True)))
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(c.rjust(w) for c, w in zip(row, widths, strict=True)) for row in cells]
    return "\n".join(lines) + "\n"


def _exact(v) -> str:
    """CSV cells at full precision: ``repr`` of a float reads back to the same float."""
    if isinstance(v, float):
        return repr(v)
    return str(v)


def _fmt(v) -> str:
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if abs(v) >= 1000:
            return f"{v:.1f}"
        return f"{v:.4f}"
    return str(v)


def _jsonable(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v
