"""Build, encode and decode ACLM JSON messages, validating against the shipped schemas.

>>> state = {"stamp_s": 1.0, "lat_deg": 38.85, "lon_deg": -77.04, "alt_msl_m": 1500.0,
...          "course_deg": 90.0, "airspeed_mps": 45.0}
>>> msg = make("emergency", stamp_s=1.0, emergency_id="e1", kind="engine_out", state=state)
>>> decode_dict(encode_dict(msg), expect="emergency")["state"]["alt_msl_m"]
1500.0
>>> decode_dict('{"schema": "aclm/emergency/v1", "stamp_s": 1.0}', expect="emergency")
Traceback (most recent call last):
    ...
aclm_msgs_json.codec.MessageError: $.emergency_id: 'emergency_id' is a required property [required]
>>> decode_dict("[" * 40 + "]" * 40)
Traceback (most recent call last):
    ...
aclm_msgs_json.codec.MessageError: $: nesting 40 levels deep exceeds 32 [depth]

``encode_dict`` / ``decode_dict`` work on JSON text, without ROS; :func:`encode` wraps the text
in a ``std_msgs/String`` and :func:`decode` accepts one (anything with a ``data`` attribute) or a
``str``/``bytes``. Decoding raises :class:`MessageError` naming the field (as a JSON path) and the
rule broken, and never anything else. Validators are compiled once, at import.

Decoding is bounded before the JSON parser runs, so no input can exhaust the interpreter:
at most :data:`MAX_PAYLOAD_BYTES`, nesting at most :data:`MAX_DEPTH` arrays/objects deep
(checked on the raw text, before ``json.loads`` recurses), integer literals of at most
:data:`MAX_INT_DIGITS` digits (Python refuses to convert more than 4300), and no lone UTF-16
surrogate in any key or string (``"\\ud800"`` decodes to text that cannot be encoded as
UTF-8, so it could not be logged or re-published).
"""
from __future__ import annotations

import json
import math
import re
from functools import lru_cache
from importlib import resources
from itertools import accumulate
from typing import Any

import jsonschema
from referencing import Registry, Resource
from referencing.jsonschema import DRAFT202012

from aclm_msgs_json.error_codes import AclmError, PlanErrorCode

#: Largest payload accepted, in bytes. A landing plan with 20 000 waypoints is ~3 MB.
MAX_PAYLOAD_BYTES = 4_000_000
#: Deepest nesting of arrays/objects accepted (a landing plan needs 5).
MAX_DEPTH = 32
#: Longest integer literal accepted, in digits (an int64 has 19).
MAX_INT_DIGITS = 40
#: Longest string accepted in any field, in characters (the schemas allow at most 2000).
MAX_STRING_CHARS = 100_000
#: Longest schema version number accepted, in digits.
MAX_VERSION_DIGITS = 6
SCHEMA_BASE = "https://aclm.dev/schemas/"


class MessageError(AclmError):
    """A message broke the contract. ``field`` is a JSON path ("$.state.lat_deg"), ``rule``
    the rule broken ("maximum", "required", "json", "schema", ...)."""

    error_code = PlanErrorCode.INVALID_MESSAGE

    def __init__(self, field: str, rule: str, message: str):
        # The text can quote hostile input (a key with a lone surrogate): keep it encodable and short,
        # so that logging or publishing the error can never raise in turn.
        field, message = _printable(field, 200), _printable(message, 500)
        super().__init__(f"{field}: {message} [{rule}]")
        self.field = field
        self.rule = rule
        self.detail = message


def _printable(text: str, limit: int) -> str:
    text = str(text)[:limit]
    return text.encode("utf-8", "backslashreplace").decode("utf-8")


_STRING_RE = re.compile(r'"[^"\\]*(?:\\.[^"\\]*)*"', re.DOTALL)
_BRACKET_RE = re.compile(r"[\[\]{}]")
_BIG_INT_RE = re.compile(r"(?:\"((?:[^\"\\]|\\.){0,64})\"\s*:\s*)?-?\d{%d,}" % (MAX_INT_DIGITS + 1))
_SURROGATE_RE = re.compile("[\ud800-\udfff]")


def _check_text_bounds(text: str) -> None:
    """Depth and integer-size limits on the raw JSON text (strings blanked out first)."""
    bare = _STRING_RE.sub('""', text)
    brackets = _BRACKET_RE.findall(bare)
    if brackets:
        depth = max(accumulate(1 if b in "[{" else -1 for b in brackets))
        if depth > MAX_DEPTH:
            raise MessageError("$", "depth", f"nesting {depth} levels deep exceeds {MAX_DEPTH}")
    big = _BIG_INT_RE.search(bare)
    if big is not None:
        # the key is blanked in ``bare``: find the literal in the original text to name it
        named = _BIG_INT_RE.search(text)
        key = named.group(1) if named is not None and named.group(1) else ""
        raise MessageError(f"$..{key}" if key else "$", "integer_digits",
                           f"integer literal of more than {MAX_INT_DIGITS} digits")


def _check_strings(value: Any, path: str = "$") -> None:
    """Reject lone surrogates in keys and strings, naming the field. Depth is already bounded."""
    if isinstance(value, str):
        if len(value) > MAX_STRING_CHARS:
            raise MessageError(path, "maxLength", f"string of {len(value)} characters exceeds {MAX_STRING_CHARS}")
        if _SURROGATE_RE.search(value):
            raise MessageError(path, "unicode", "string holds a lone UTF-16 surrogate (not valid Unicode text)")
    elif isinstance(value, dict):
        for k, v in value.items():
            if _SURROGATE_RE.search(k):
                raise MessageError(f"{path}.{k}", "unicode", "key holds a lone UTF-16 surrogate")
            _check_strings(v, f"{path}.{k}")
    elif isinstance(value, list):
        for i, v in enumerate(value):
            _check_strings(v, f"{path}[{i}]")


def parse_json(text: str | bytes) -> Any:
    """Parse JSON text within every bound of the module docstring; raise :class:`MessageError`.

    No schema validation: for callers that need a field of a message that failed it (e.g. the
    ``request_id`` of a rejected query, so that its sender still gets an answer).
    """
    if isinstance(text, (bytes, bytearray)):
        if len(text) > MAX_PAYLOAD_BYTES:
            raise MessageError("$", "size", f"payload of {len(text)} bytes exceeds {MAX_PAYLOAD_BYTES}")
        try:
            text = bytes(text).decode("utf-8")
        except UnicodeDecodeError as exc:
            raise MessageError("$", "unicode", f"not UTF-8: {exc}") from None
    if not isinstance(text, str):
        raise MessageError("$", "type", f"expected JSON text, got {type(text).__name__}")
    if len(text) > MAX_PAYLOAD_BYTES:
        raise MessageError("$", "size", f"payload of {len(text)} characters exceeds {MAX_PAYLOAD_BYTES}")
    if _SURROGATE_RE.search(text):  # a raw (unescaped) surrogate: rclpy hands these through as-is
        raise MessageError("$", "unicode", "text holds a lone UTF-16 surrogate")
    _check_text_bounds(text)
    try:
        # NaN/Infinity tokens parse to floats so that _check_finite can name the field.
        payload = json.loads(text)
    except (ValueError, RecursionError) as exc:
        raise MessageError("$", "json", f"malformed JSON: {str(exc)[:200]}") from None
    _check_strings(payload)
    return payload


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
    if (len(parts) != 3 or parts[0] != "aclm" or not parts[2].startswith("v") or not parts[2][1:].isdigit()
            or len(parts[2]) > MAX_VERSION_DIGITS + 1 or not parts[2][1:].isascii()):
        raise MessageError("$.schema", "schema", f"{value[:80]!r} is not of the form aclm/<name>/v<N>")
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


def state_core(aircraft_state: dict) -> dict:
    """The fields of an ``aircraft_state`` payload that the common ``state`` (the one an
    ``emergency`` or a ``ranked_sites`` carries) holds: position, velocity, airspeed, wind and the
    clocks. A vehicle's state has more (attitude, throttle, engine speed, provenance), which the
    common state, with no additional properties, refuses."""
    keys = _SCHEMAS["common.v1"]["$defs"]["state"]["properties"]
    return {k: v for k, v in aircraft_state.items() if k in keys}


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
    """Parse JSON text within the bounds and validate it (see :func:`decode`)."""
    payload = parse_json(text)
    try:
        return validate(payload, expect=expect)
    except MessageError:
        raise
    except Exception as exc:  # noqa: BLE001 - decoding is total: anything else is a contract error too
        raise MessageError("$", "internal", f"payload could not be validated: {type(exc).__name__}: {exc}") from None


def decode(msg: Any, expect: str | None = None) -> dict:
    """Decode a ``std_msgs/String`` (or JSON text) into a validated payload dict.

    ``expect`` names the message the caller wants (``"aircraft_state"``); a payload of
    another schema is rejected. Raises :class:`MessageError` only.
    """
    text = getattr(msg, "data", msg)
    return decode_dict(text, expect=expect)
