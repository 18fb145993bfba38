"""mypy finds no error in the three packages, and the public API it checks is annotated.

The configuration is ``[tool.mypy]`` in pyproject.toml (untyped function bodies are not
checked; third-party modules without type information are ``Any``). The cache stays in
``.mypy_cache`` so a second run takes seconds.
"""
from __future__ import annotations

import inspect
import subprocess
import sys
import tomllib
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
#: the typed public API: every parameter and return of these callables is annotated
PUBLIC_API_MODULES = ("aclm_planner.planning.planner", "aclm_planner.planning.result", "aclm_airspace.compiled",
                      "aclm_airspace.scenario", "aclm_planner.glide.base", "aclm_planner.glide.model",
                      "aclm_planner.glide.reference", "aclm_planner.state")


def test_mypy_reports_no_error_in_the_three_packages():
    proc = subprocess.run([sys.executable, "-m", "mypy", "--no-error-summary", "--hide-error-context"],
                          cwd=REPO, capture_output=True, text=True, timeout=900, check=False)
    assert proc.returncode == 0, f"mypy found errors:\n{proc.stdout[-6000:]}\n{proc.stderr[-2000:]}"


def test_mypy_typing_debt_excludes_the_public_api():
    config = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))["tool"]["mypy"]
    ignored = {m for o in config.get("overrides", []) if o.get("ignore_errors") for m in o["module"]}
    assert not ignored & set(PUBLIC_API_MODULES), ignored & set(PUBLIC_API_MODULES)


def _unannotated(func) -> list[str]:
    sig = inspect.signature(func)
    missing = [name for name, p in sig.parameters.items()
               if name not in ("self", "cls") and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)
               and p.annotation is inspect.Parameter.empty]
    if sig.return_annotation is inspect.Signature.empty:
        missing.append("return")
    return missing


def test_public_api__planner_scenario_and_glide_models_are_annotated():
    from aclm_airspace.compiled import Scenario
    from aclm_airspace.scenario import load_scenario
    from aclm_planner.glide.model import GlideModel
    from aclm_planner.glide.reference import ReferenceGlideTables
    from aclm_planner.planning.planner import Planner

    callables = {"Planner.__init__": Planner.__init__, "Planner.plan": Planner.plan, "Planner.glide": Planner.glide,
                 "load_scenario": load_scenario, "Scenario.point_cost": Scenario.point_cost}
    for cls in (GlideModel, ReferenceGlideTables):
        for name, member in inspect.getmembers(cls, inspect.isfunction):
            if not name.startswith("_") or name == "__init__":
                callables[f"{cls.__name__}.{name}"] = member
    gaps = {name: missing for name, func in callables.items() if (missing := _unannotated(func))}
    assert not gaps, f"public API without annotations: {gaps}"
