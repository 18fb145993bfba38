"""Every ``>>>`` example in the three packages runs, and gives what it says.

Modules are found by their source (any ``>>>`` in it), so a new example is covered without
listing it here. Examples that cannot run quickly belong in prose (a ``::`` block), not
behind ``# doctest: +SKIP``.
"""
from __future__ import annotations

import doctest
import importlib
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("aclm_msgs_json", "aclm_airspace", "aclm_planner")


def _modules_with_examples() -> list[str]:
    found = []
    for pkg in PACKAGES:
        for path in sorted((REPO / pkg / pkg).rglob("*.py")):
            if ">>>" in path.read_text(encoding="utf-8"):
                parts = list(path.relative_to(REPO / pkg).with_suffix("").parts)
                found.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return found


MODULES = _modules_with_examples()


def test_examples_are_found():
    assert "aclm_planner.glide.model" in MODULES and len(MODULES) >= 8


@pytest.mark.parametrize("name", MODULES)
def test_module_examples_run(name):
    module = importlib.import_module(name)
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    tests = finder.find(module, name)
    assert sum(len(t.examples) for t in tests), f"{name}: '>>>' in the source but no example found"
    for test in tests:
        runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{name}: {result.failed} of {result.attempted} examples failed (output above)"
