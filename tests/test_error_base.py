"""Every ACLM domain error sits under ``AclmError`` and carries a ``PlanErrorCode``.

The class check is static (``ast`` over the three packages): an exception class defined
there must derive, directly or through other first-party classes, from ``AclmError``, so a
node can catch one type and publish ``exc.error_code`` with ``exc.message``.
"""
from __future__ import annotations

import ast
import builtins
import pickle
from pathlib import Path

import pytest

from aclm_msgs_json.error_codes import AclmError, PlanErrorCode

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("aclm_msgs_json", "aclm_airspace", "aclm_planner")
BUILTIN_EXCEPTIONS = {n for n, v in vars(builtins).items() if isinstance(v, type) and issubclass(v, BaseException)}
#: exceptions that are not domain errors: a tooling lookup with no plan to report
NOT_DOMAIN_ERRORS = {"ExecutableNotFound",
                     # the coverage runner's compute cluster failing (start-up, a dead actor): infrastructure
                     "RayStartError", "RayRunError"}


def _exception_classes() -> dict[str, tuple[list[str], str]]:
    """Class name -> (base names, where) for every first-party class deriving from an exception."""
    classes: dict[str, tuple[list[str], str]] = {}
    for pkg in PACKAGES:
        for path in sorted((REPO / pkg / pkg).rglob("*.py")):
            tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
            for node in ast.walk(tree):
                if isinstance(node, ast.ClassDef):
                    bases = [b.id if isinstance(b, ast.Name) else ast.unparse(b) for b in node.bases]
                    classes[node.name] = (bases, f"{path.relative_to(REPO)}:{node.lineno}")
    exceptions: dict[str, tuple[list[str], str]] = {}

    def is_exception(name: str, seen: frozenset = frozenset()) -> bool:
        if name in seen:
            return False
        if name in classes:
            return any(is_exception(b, seen | {name}) for b in classes[name][0])
        return name in BUILTIN_EXCEPTIONS and not name.endswith("Warning")

    for name, info in classes.items():
        if is_exception(name) and not any(b.endswith("Warning") for b in info[0]):
            exceptions[name] = info
    return exceptions


def _derives_from_aclm_error(name: str, classes: dict[str, tuple[list[str], str]]) -> bool:
    if name == "AclmError":
        return True
    return any(_derives_from_aclm_error(b, classes) for b in classes.get(name, ([], ""))[0])


def test_every_domain_error_derives_from_aclm_error():
    classes = _exception_classes()
    assert {"ScenarioError", "MessageError", "StateInputError", "GlideModelError"} <= set(classes)
    outside = [f"{name} ({where}, bases {bases})" for name, (bases, where) in sorted(classes.items())
               if name not in NOT_DOMAIN_ERRORS and not _derives_from_aclm_error(name, classes)]
    assert not outside, "exceptions outside AclmError:\n" + "\n".join(outside)


def test_aclm_error__default_code_per_class_and_override_per_instance():
    from aclm_airspace.compiled import ScenarioError
    from aclm_msgs_json.codec import MessageError
    from aclm_planner.glide.base import WindOutOfRange
    from aclm_planner.nodes.inputs import StateInputError

    assert ScenarioError("bad manifest").error_code is PlanErrorCode.SCENARIO_NOT_LOADED
    assert MessageError("$.state", "required", "missing").error_code is PlanErrorCode.INVALID_MESSAGE
    assert WindOutOfRange("wind 80 kt").error_code is PlanErrorCode.WIND_OUT_OF_RANGE
    exc = StateInputError(PlanErrorCode.STALE_STATE, "state is 9 s old")
    assert (exc.error_code, exc.message) == (PlanErrorCode.STALE_STATE, "state is 9 s old")
    assert AclmError("x").error_code is PlanErrorCode.UNKNOWN  # the instance override did not leak into the class


def test_aclm_error__is_a_value_error_and_survives_pickling():
    exc = AclmError("no runway", error_code=PlanErrorCode.NO_REACHABLE_SITE)
    with pytest.raises(ValueError, match="no runway"):
        raise exc
    again = pickle.loads(pickle.dumps(exc))  # bench workers hand errors back across processes
    assert (type(again), again.error_code, again.message) == (AclmError, PlanErrorCode.NO_REACHABLE_SITE, "no runway")
