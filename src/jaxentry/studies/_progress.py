"""Progress of a long batched study on stderr: a note while the first call compiles, then
a bar whose rate and ETA are measured after compilation (tqdm's bar where tqdm is
installed, a plain one otherwise)."""

from __future__ import annotations

import sys
import time

__all__ = ["Progress"]


class Progress:
    """A progress report for ``total`` items done in calls of several items each.

    Arguments:
        total: number of items (trajectories).
        enabled: False: report nothing.
        label: what is done (``"sweep"``).
        stream: where to write (stderr by default).
        use_tqdm: tqdm's bar if it is importable (default), else the plain bar.

    The first :meth:`update` ends the first call, which includes compilation: the bar's
    rate and ETA count only the items after it, so that the first ETA is not inflated by
    the compile time.
    """

    def __init__(self, total: int, enabled: bool, label: str = "sweep", stream=None, use_tqdm=True):
        self.total, self.enabled, self.label = total, enabled, label
        self.stream = sys.stderr if stream is None else stream
        self.t0 = time.perf_counter()
        self.first: tuple[int, float] | None = None
        self._tqdm = None
        self._use_tqdm = use_tqdm
        if enabled:
            self.stream.write(f"{label}: compiling and running the first call ...\n")
            self.stream.flush()

    def update(self, done: int) -> None:
        """``done`` items are finished (cumulative)."""
        if not self.enabled:
            return
        now = time.perf_counter()
        if self.first is None:
            self.first = (done, now)
            self.stream.write(
                f"{self.label}: first call done in {now - self.t0:.1f} s (compilation included)\n"
            )
            self._tqdm = self._make_tqdm(done)
        if self._tqdm is not None:
            self._tqdm.update(done - self._tqdm.n)
            if done >= self.total:
                self._tqdm.close()
            return
        d0, t_first = self.first
        rate = (done - d0) / (now - t_first) if done > d0 and now > t_first else 0.0
        eta = f"{(self.total - done) / rate:,.0f} s" if rate > 0 else "?"
        bar = "#" * int(30 * done / max(self.total, 1))
        self.stream.write(
            f"\r{self.label} [{bar:<30}] {done}/{self.total} ({rate:,.0f}/s, eta {eta})"
        )
        if done >= self.total:
            self.stream.write("\n")
        self.stream.flush()

    def _make_tqdm(self, done: int):
        if not self._use_tqdm:
            return None
        try:
            from tqdm import tqdm
        except ImportError:
            return None
        # initial=done: tqdm's rate and ETA count from here, after the compilation
        return tqdm(total=self.total, initial=done, desc=self.label, file=self.stream, unit="traj")
