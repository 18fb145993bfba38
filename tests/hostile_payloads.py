"""Hostile JSON payloads (issue 12) for every subscribed topic of the suite, as raw text.

Each class is one way a single message used to kill a node: an integer literal longer than
Python's 4300-digit conversion limit (in a number field and in the schema version), a lone
UTF-16 surrogate escaped in a key and in a string value, nesting deeper than the
interpreter's recursion limit around a field, and strings of several megabytes.
"""
from __future__ import annotations

import json

from msg_samples import sample

#: topic (relative to the suite namespace) -> message name expected there
TOPICS = {"aircraft/state": "aircraft_state", "emergency": "emergency",
          "airspace/cost_query": "airspace_cost_query", "plan": "landing_plan"}

BIG_INT = "9" * 5000
SURROGATE = "\\ud800"  # JSON escape text: the decoded string holds a lone high surrogate


def _text(payload: dict) -> str:
    return json.dumps(payload, separators=(",", ":"))


def _replace_value(text: str, key: str, raw_value: str) -> str:
    """Put ``raw_value`` (JSON text) as the value of the first ``"key":...`` number/string."""
    marker = f'"{key}":'
    i = text.index(marker) + len(marker)
    j = i
    if text[j] == '"':
        j = text.index('"', j + 1) + 1
    else:
        while text[j] not in ",}]":
            j += 1
    return text[:i] + raw_value + text[j:]


def _number_key(name: str) -> str:
    return {"aircraft_state": "stamp_s", "emergency": "stamp_s", "airspace_cost_query": "request_id",
            "landing_plan": "stamp_s"}[name]


def _string_key(name: str) -> str:
    return {"aircraft_state": "source", "emergency": "emergency_id", "airspace_cost_query": "request_id",
            "landing_plan": "plan_id"}[name]


def payloads(name: str) -> dict[str, str]:
    """Every hostile payload class for message ``name``: {class name: JSON text}."""
    base = _text(sample(name))
    schema = f"aclm/{name}/v1"
    out = {
        "big_int_field": _replace_value(base, _number_key(name), BIG_INT),
        "big_int_schema_version": _replace_value(base, "schema", f'"aclm/{name}/v{BIG_INT}"'),
        "surrogate_string": _replace_value(base, _string_key(name), f'"x{SURROGATE}y"'),
        "surrogate_key": base[:-1] + f',"{SURROGATE}":1}}',
        "deep_nesting": '{"schema":"%s","lat_deg":%s1%s}' % (schema, "[" * 980, "]" * 980),
        "deeper_nesting": '{"schema":"%s","x":%s1%s}' % (schema, '{"a":' * 1000, "}" * 1000),
        "huge_string": base[:-1] + ',"detail":"' + "A" * 3_500_000 + '"}',
        "oversized_5mb": base[:-1] + ',"junk":"' + "B" * 5_000_000 + '"}',
    }
    return out


CLASSES = tuple(payloads("emergency"))
