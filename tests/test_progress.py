"""The progress report: a note from the first second, a rate and ETA after compilation."""

from __future__ import annotations

import io

import pytest

from jaxentry.studies import _progress


class _Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def test_the_eta_is_measured_after_the_first_call(monkeypatch):
    clock = _Clock()
    monkeypatch.setattr(_progress.time, "perf_counter", clock)
    out = io.StringIO()
    bar = _progress.Progress(100, True, stream=out, use_tqdm=False)
    assert "compiling" in out.getvalue()  # before any work is done
    clock.t = 100.0  # the first call: 10 items, 100 s of compilation
    bar.update(10)
    assert "first call done in 100.0 s" in out.getvalue()
    clock.t = 101.0  # then 10 items a second
    bar.update(20)
    last = out.getvalue().split("\r")[-1]
    assert "20/100" in last and "(10/s, eta 8 s)" in last
    clock.t = 109.0
    bar.update(100)
    assert out.getvalue().endswith("100/100 (10/s, eta 0 s)\n")


def test_disabled_progress_writes_nothing():
    out = io.StringIO()
    bar = _progress.Progress(10, False, stream=out)
    bar.update(5)
    bar.update(10)
    assert out.getvalue() == ""


def test_tqdm_bar_where_installed():
    pytest.importorskip("tqdm")
    out = io.StringIO()
    bar = _progress.Progress(40, True, label="sweep", stream=out)
    bar.update(10)
    bar.update(40)
    text = out.getvalue()
    assert "compiling" in text and "40/40" in text and "sweep" in text
