"""Property tests: random and mutated payloads only ever raise MessageError; valid ones round-trip."""
from __future__ import annotations

import json

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from msg_samples import SAMPLES, sample

from aclm_msgs_json import MessageError, decode, decode_dict, encode_dict, make

json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=20),
    lambda children: st.lists(children, max_size=5) | st.dictionaries(st.text(max_size=10), children, max_size=5),
    max_leaves=30,
)


def _decode_only_typed_errors(text):
    try:
        return decode(text)
    except MessageError:
        return None


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=200))
def test_random_text_only_raises_message_error(text):
    _decode_only_typed_errors(text)


@settings(max_examples=300, deadline=None)
@given(json_values)
def test_random_json_only_raises_message_error(value):
    _decode_only_typed_errors(json.dumps(value, allow_nan=True))


def _paths(payload, prefix=()):
    yield prefix
    if isinstance(payload, dict):
        for k, v in payload.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(payload, list):
        for i, v in enumerate(payload):
            yield from _paths(v, (*prefix, i))


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(sorted(SAMPLES)), st.data(), json_values, st.booleans())
def test_mutated_payload_is_valid_or_typed_error(name, data, replacement, delete):
    payload = sample(name)
    paths = [p for p in _paths(payload) if p]
    path = data.draw(st.sampled_from(paths))
    node = payload
    for key in path[:-1]:
        node = node[key]
    if delete:
        del node[path[-1]]
    else:
        node[path[-1]] = replacement
    decoded = _decode_only_typed_errors(json.dumps(payload, allow_nan=True))
    if decoded is not None:  # a mutation that happens to stay valid must round-trip
        assert decode_dict(encode_dict(decoded)) == decoded


finite = st.floats(allow_nan=False, allow_infinity=False)


@settings(max_examples=300, deadline=None)
@given(
    lat=st.floats(-90, 90), lon=st.floats(-180, 180), alt=st.floats(-500, 20000),
    course=st.floats(0, 360, exclude_max=True), airspeed=st.floats(0, 150), stamp=st.floats(0, 4e9),
    wind=st.none() | st.fixed_dictionaries({"speed_mps": st.floats(0, 60), "from_deg": st.floats(0, 360)}),
)
def test_any_valid_state_round_trips_exactly(lat, lon, alt, course, airspeed, stamp, wind):
    fields = dict(stamp_s=stamp, lat_deg=lat, lon_deg=lon, alt_msl_m=alt, course_deg=course, airspeed_mps=airspeed)
    if wind is not None:
        fields["wind"] = wind
    payload = make("aircraft_state", **fields)
    assert decode(encode_dict(payload), expect="aircraft_state") == payload
