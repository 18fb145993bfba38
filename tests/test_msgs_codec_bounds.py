"""Decoding is bounded and total: every hostile payload class is a MessageError naming the field.

Before issue 12 these raised ValueError (int conversion limit, schema version), RecursionError
(deep nesting through the validator) or decoded into text no logger or publisher could encode.
"""
from __future__ import annotations

import json

import pytest
from hostile_payloads import CLASSES, TOPICS, payloads
from msg_samples import sample

from aclm_msgs_json import MessageError, decode, encode_dict
from aclm_msgs_json.codec import MAX_DEPTH, MAX_INT_DIGITS, parse_json

EXPECTED_RULE = {"big_int_field": "integer_digits", "big_int_schema_version": "schema",
                 "surrogate_string": "unicode", "surrogate_key": "unicode", "deep_nesting": "depth",
                 "deeper_nesting": "depth", "huge_string": "maxLength", "oversized_5mb": "size"}


@pytest.mark.parametrize("payload_class", CLASSES)
@pytest.mark.parametrize("name", sorted(TOPICS.values()))
def test_hostile_payload_is_a_message_error(name, payload_class):
    with pytest.raises(MessageError) as err:
        decode(payloads(name)[payload_class], expect=name)
    assert err.value.rule == EXPECTED_RULE[payload_class]
    str(err.value).encode("utf-8")  # the error text itself can always be logged


@pytest.mark.parametrize(("name", "key"), [("emergency", "emergency_id"), ("aircraft_state", "source"),
                                          ("airspace_cost_query", "request_id"), ("landing_plan", "plan_id")])
def test_lone_surrogate_names_the_field(name, key):
    with pytest.raises(MessageError) as err:
        decode(payloads(name)["surrogate_string"], expect=name)
    assert err.value.field == f"$.{key}"


def test_surrogate_in_a_nested_key_names_the_path():
    text = json.dumps(sample("emergency"))[:-1] + ',"state2":{"ok":1,"\\udc00":2}}'
    with pytest.raises(MessageError) as err:
        decode(text)
    assert err.value.field.startswith("$.state2.") and err.value.rule == "unicode"


def test_raw_surrogate_character_in_text_is_rejected():
    text = json.dumps(sample("emergency"), ensure_ascii=False).replace("eo-1", "eo-\ud800")
    with pytest.raises(MessageError) as err:
        decode(text)
    assert err.value.rule == "unicode"


def test_big_integer_names_its_key():
    text = json.dumps(sample("aircraft_state")).replace('"seq": 7', '"seq": ' + "1" * (MAX_INT_DIGITS + 1))
    with pytest.raises(MessageError) as err:
        decode(text)
    assert err.value.field == "$..seq" and err.value.rule == "integer_digits"


def test_digits_inside_strings_are_not_integer_literals():
    payload = sample("plan_status")
    payload["error_msg"] = "9" * 500
    assert decode(encode_dict(payload)) == payload


def test_depth_limit_is_exact_and_brackets_inside_strings_do_not_count():
    ok = "[" * MAX_DEPTH + "]" * MAX_DEPTH
    assert parse_json(ok) is not None
    with pytest.raises(MessageError):
        parse_json("[" * (MAX_DEPTH + 1) + "]" * (MAX_DEPTH + 1))
    assert parse_json(json.dumps({"s": "[" * 5000})) == {"s": "[" * 5000}


def test_depth_is_checked_before_the_parser_recurses():
    # 100 000 levels would overflow the C stack of json.loads itself, not only the validator
    with pytest.raises(MessageError) as err:
        parse_json("[" * 100_000 + "]" * 100_000)
    assert err.value.rule == "depth"


def test_invalid_utf8_bytes_are_rejected():
    with pytest.raises(MessageError) as err:
        decode(b'{"schema": "aclm/emergency/v1", "x": "\xff"}')
    assert err.value.rule == "unicode"


@pytest.mark.parametrize("name", sorted(TOPICS.values()))
def test_valid_samples_still_decode(name):
    assert decode(encode_dict(sample(name)), expect=name) == sample(name)
