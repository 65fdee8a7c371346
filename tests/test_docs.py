"""Every Python example in docs/extending.md runs as written (each in a fresh namespace)."""

from __future__ import annotations

import re
import sys
import types
from pathlib import Path

import pytest

DOC = Path(__file__).resolve().parents[1] / "docs" / "extending.md"
BLOCKS = re.findall(r"```python\n(.*?)```", DOC.read_text(), flags=re.S)
TITLES = re.findall(r"^## (.+)$", DOC.read_text(), flags=re.M)


def test_each_section_has_an_example():
    assert len(BLOCKS) == len(TITLES) >= 6


@pytest.mark.slow
@pytest.mark.parametrize("code", BLOCKS, ids=TITLES)
def test_extending_example_runs(code, monkeypatch):
    # a real module, so that classes defined in the example resolve their annotations
    module = types.ModuleType("extending_example")
    monkeypatch.setitem(sys.modules, module.__name__, module)
    exec(compile(code, DOC.name, "exec"), module.__dict__)
