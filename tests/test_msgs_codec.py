"""The JSON message contract: every message round-trips; bad payloads raise MessageError naming the field."""
from __future__ import annotations

import json

import pytest
from msg_samples import SAMPLES, sample

from aclm_msgs_json import SCHEMA_NAMES, MessageError, decode, decode_dict, encode, encode_dict, make
from aclm_msgs_json.codec import MAX_PAYLOAD_BYTES


def test_every_schema_has_a_sample_and_the_required_messages_exist():
    required = {"aircraft_state", "emergency", "airspace_cost_query", "airspace_cost_reply", "ranked_sites",
                "landing_plan", "plan_status", "handoff_status"}
    assert required <= set(SCHEMA_NAMES)
    assert set(SAMPLES) == set(SCHEMA_NAMES)


@pytest.mark.parametrize("name", sorted(SAMPLES))
def test_valid_message_round_trips_exactly(name):
    payload = sample(name)
    assert decode(encode(payload), expect=name) == payload
    assert decode_dict(encode_dict(payload)) == payload


def test_make_sets_the_schema_field():
    fields = sample("plan_status")
    del fields["schema"]
    assert make("plan_status", **fields)["schema"] == "aclm/plan_status/v1"


def _set(payload, path, value):
    node = payload
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return payload


@pytest.mark.parametrize(
    ("name", "path", "value", "field", "rule"),
    [
        ("aircraft_state", ["lat_deg"], 91.0, "$.lat_deg", "maximum"),
        ("aircraft_state", ["airspeed_mps"], -1.0, "$.airspeed_mps", "minimum"),
        ("aircraft_state", ["course_deg"], 360.0, "$.course_deg", "exclusiveMaximum"),
        ("aircraft_state", ["lat_deg"], float("nan"), "$.lat_deg", "finite"),
        ("aircraft_state", ["alt_msl_m"], float("inf"), "$.alt_msl_m", "finite"),
        ("aircraft_state", ["lat_deg"], "38.8", "$.lat_deg", "type"),
        ("emergency", ["state", "lon_deg"], -181.0, "$.state.lon_deg", "minimum"),
        ("emergency", ["kind"], "meteor", "$.kind", "enum"),
        ("landing_plan", ["waypoints"], [], "$.waypoints", "minItems"),
        ("landing_plan", ["waypoints", 1, "alt_msl_m"], -1000.0, "$.waypoints[1].alt_msl_m", "minimum"),
        ("landing_plan", ["method"], "magic", "$.method", "enum"),
        ("airspace_cost_query", ["points", 0], [38.0, -77.0], "$.points[0]", "minItems"),
        ("plan_status", ["unexpected_field"], 1, "$.unexpected_field", "additionalProperties"),
    ],
)
def test_bad_value_is_rejected_naming_the_field(name, path, value, field, rule):
    payload = _set(sample(name), path, value)
    with pytest.raises(MessageError) as info:
        decode_dict(json.dumps(payload, allow_nan=True), expect=name)
    assert info.value.field == field
    assert info.value.rule == rule
    assert field in str(info.value)


@pytest.mark.parametrize("name", ["aircraft_state", "landing_plan", "emergency"])
def test_missing_required_field_names_it(name):
    payload = sample(name)
    key = "lat_deg" if name == "aircraft_state" else "stamp_s"
    del payload[key]
    with pytest.raises(MessageError) as info:
        decode_dict(json.dumps(payload))
    assert info.value.field == f"$.{key}" and info.value.rule == "required"


@pytest.mark.parametrize(
    ("text", "rule"),
    [
        ("{", "json"),
        ("", "json"),
        ("[1, 2]", "type"),
        ('"just a string"', "type"),
        ('{"schema": 3}', "schema"),
        ('{"schema": "aclm/landing_plan"}', "schema"),
        ('{"schema": "aclm/landing_plan/v2"}', "schema"),
        ('{"schema": "aclm/teleport/v1"}', "schema"),
        ('{"schema": "aclm/plan_status/v1", "stamp_s": NaN}', "finite"),
        ('{"schema": "aclm/plan_status/v1", "stamp_s": -Infinity}', "finite"),
    ],
)
def test_malformed_text_raises_typed_error(text, rule):
    with pytest.raises(MessageError) as info:
        decode(text)
    assert info.value.rule == rule


def test_wrong_schema_for_the_topic_is_rejected():
    with pytest.raises(MessageError, match="expected aclm/aircraft_state/v1"):
        decode(encode_dict(sample("emergency")), expect="aircraft_state")


def test_oversized_payload_is_rejected_before_parsing():
    with pytest.raises(MessageError) as info:
        decode("[" + "1," * MAX_PAYLOAD_BYTES + "1]")
    assert info.value.rule == "size"


def test_deeply_nested_json_is_a_typed_error():
    with pytest.raises(MessageError):
        decode("[" * 100000 + "]" * 100000)


def test_encode_refuses_invalid_payload():
    payload = sample("aircraft_state")
    payload["lat_deg"] = 95.0
    with pytest.raises(MessageError):
        encode_dict(payload)
