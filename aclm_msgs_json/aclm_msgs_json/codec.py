"""Build, encode and decode ACLM JSON messages, validating against the shipped schemas.

>>> msg = make("emergency", stamp_s=1.0, emergency_id="e1", kind="engine_out", state={...})
>>> payload = decode(encode(msg), expect="emergency")

:func:`decode` accepts a ``std_msgs/String`` (anything with a ``data`` attribute) or a
``str``/``bytes``; it raises :class:`MessageError` naming the field (as a JSON path) and the
rule broken, and never anything else. Validators are compiled once, at import.
"""
from __future__ import annotations

import json
import math
from functools import lru_cache
from importlib import resources
from typing import Any

import jsonschema
from referencing import Registry, Resource
from referencing.jsonschema import DRAFT202012

#: Largest payload accepted, in bytes. A landing plan with 20 000 waypoints is ~3 MB.
MAX_PAYLOAD_BYTES = 4_000_000
SCHEMA_BASE = "https://aclm.dev/schemas/"


class MessageError(ValueError):
    """A message broke the contract. ``field`` is a JSON path ("$.state.lat_deg"), ``rule``
    the rule broken ("maximum", "required", "json", "schema", ...)."""

    def __init__(self, field: str, rule: str, message: str):
        super().__init__(f"{field}: {message} [{rule}]")
        self.field = field
        self.rule = rule
        self.detail = message


def _load_schemas() -> dict[str, dict]:
    out = {}
    for entry in resources.files("aclm_msgs_json").joinpath("schemas").iterdir():
        if entry.name.endswith(".json"):
            out[entry.name[: -len(".json")]] = json.loads(entry.read_text())
    return out


_SCHEMAS = _load_schemas()
_REGISTRY: Registry = Registry().with_resources(
    (s["$id"], Resource.from_contents(s, default_specification=DRAFT202012)) for s in _SCHEMAS.values()
)
#: Message names with a schema, e.g. ``"landing_plan"``.
SCHEMA_NAMES: tuple[str, ...] = tuple(sorted(n.split(".")[0] for n in _SCHEMAS if not n.startswith("common")))


def schema_id(name: str, version: int = 1) -> str:
    """The ``"schema"`` field value of a message: ``aclm/<name>/v<version>``."""
    return f"aclm/{name}/v{version}"


@lru_cache(maxsize=None)
def _validator(name: str, version: int) -> jsonschema.Draft202012Validator:
    key = f"{name}.v{version}"
    if key not in _SCHEMAS:
        raise MessageError("$.schema", "schema", f"unknown message aclm/{name}/v{version}")
    return jsonschema.Draft202012Validator(_SCHEMAS[key], registry=_REGISTRY)


for _name in SCHEMA_NAMES:  # compile every validator once, at import
    _validator(_name, 1)


def _path(error: jsonschema.ValidationError) -> str:
    out = "$"
    for part in error.absolute_path:
        out += f"[{part}]" if isinstance(part, int) else f".{part}"
    return out


def _check_finite(value: Any, path: str = "$") -> None:
    if isinstance(value, float) and not math.isfinite(value):
        raise MessageError(path, "finite", f"{value!r} is not a finite number")
    if isinstance(value, dict):
        for k, v in value.items():
            _check_finite(v, f"{path}.{k}")
    elif isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            _check_finite(v, f"{path}[{i}]")


def _parse_schema_field(value: Any) -> tuple[str, int]:
    if not isinstance(value, str):
        raise MessageError("$.schema", "schema", "missing or not a string")
    parts = value.split("/")
    if len(parts) != 3 or parts[0] != "aclm" or not parts[2].startswith("v") or not parts[2][1:].isdigit():
        raise MessageError("$.schema", "schema", f"{value!r} is not of the form aclm/<name>/v<N>")
    return parts[1], int(parts[2][1:])


def validate(payload: dict, expect: str | None = None) -> dict:
    """Validate a decoded payload; return it unchanged or raise :class:`MessageError`."""
    if not isinstance(payload, dict):
        raise MessageError("$", "type", f"payload is {type(payload).__name__}, not an object")
    name, version = _parse_schema_field(payload.get("schema"))
    if expect is not None and name != expect:
        raise MessageError("$.schema", "schema", f"expected aclm/{expect}/v1, got {payload['schema']!r}")
    _check_finite(payload)
    validator = _validator(name, version)
    error = jsonschema.exceptions.best_match(validator.iter_errors(payload))
    if error is not None:
        field = _path(error)
        if error.validator == "required":  # name the missing field itself, not its parent
            missing = [k for k in error.validator_value if k not in (error.instance or {})]
            if missing:
                field = f"{field}.{missing[0]}" if field != "$" else f"$.{missing[0]}"
        elif error.validator == "additionalProperties":
            extra = sorted(set(error.instance) - set(error.schema.get("properties", {})))
            if extra:
                field = f"{field}.{extra[0]}" if field != "$" else f"$.{extra[0]}"
        raise MessageError(field, str(error.validator), error.message[:300])
    return payload


def make(name: str, **fields: Any) -> dict:
    """Build a validated payload of message ``name`` from keyword fields."""
    payload = {"schema": schema_id(name), **fields}
    return validate(payload, expect=name)


def encode_dict(payload: dict) -> str:
    """Validate and serialise a payload to compact JSON text (NaN/inf rejected)."""
    validate(payload)
    return json.dumps(payload, separators=(",", ":"), allow_nan=False)


def encode(payload: dict):
    """Validate and wrap a payload in a ``std_msgs/String``."""
    from std_msgs.msg import String  # ROS import kept local: the codec works without ROS

    return String(data=encode_dict(payload))


def decode_dict(text: str | bytes, expect: str | None = None) -> dict:
    """Parse JSON text and validate it (see :func:`decode`)."""
    if isinstance(text, bytes):
        if len(text) > MAX_PAYLOAD_BYTES:
            raise MessageError("$", "size", f"payload of {len(text)} bytes exceeds {MAX_PAYLOAD_BYTES}")
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise MessageError("$", "json", f"not UTF-8: {exc}") from None
    if not isinstance(text, str):
        raise MessageError("$", "type", f"expected JSON text, got {type(text).__name__}")
    if len(text) > MAX_PAYLOAD_BYTES:
        raise MessageError("$", "size", f"payload of {len(text)} characters exceeds {MAX_PAYLOAD_BYTES}")
    try:
        # NaN/Infinity tokens parse to floats so that _check_finite can name the field.
        payload = json.loads(text)
    except (ValueError, RecursionError) as exc:
        raise MessageError("$", "json", f"malformed JSON: {str(exc)[:200]}") from None
    return validate(payload, expect=expect)


def decode(msg: Any, expect: str | None = None) -> dict:
    """Decode a ``std_msgs/String`` (or JSON text) into a validated payload dict.

    ``expect`` names the message the caller wants (``"aircraft_state"``); a payload of
    another schema is rejected. Raises :class:`MessageError` only.
    """
    text = getattr(msg, "data", msg)
    return decode_dict(text, expect=expect)
