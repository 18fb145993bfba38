"""ADS-B in: Beast framing, Mode S decoding, SBS-1, ADSB_VEHICLE and the track table.

The reference for the real recording is pyModeS itself: its own Beast splitter (``modes
live``'s parser) for the frames, and ``pyModeS.decode`` of every position message locally
against the receiver's area for the positions (an unambiguous decode within 180 NM).
"""
from __future__ import annotations

import math

import pyModeS
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aclm_airspace.live.adsb_vehicle import adsb_vehicle_fields, observation_from_adsb_vehicle
from aclm_airspace.live.beast import BEAST_TICK_HZ, BeastFramer, encode_beast_frame
from aclm_airspace.live.modes import ModeSDecoder
from aclm_airspace.live.sbs import SbsError, format_sbs_lines, parse_sbs_line
from aclm_airspace.live.tracks import Observation, Source, TrackTable
from aclm_airspace.recordings import adsb_dir

#: the recording's receiver is near Toulouse (LFBO); any point within 180 NM resolves CPR locally
TOULOUSE = (43.63, 1.37)


@pytest.fixture(scope="module")
def sample_bytes() -> bytes:
    path = adsb_dir() / "sample_dump1090.bin"
    if not path.is_file():
        pytest.skip(f"ADS-B recording not found at {path} (set ACLM_ADSB_DIR)")
    return path.read_bytes()


def _decode_stream(frames):
    dec, table = ModeSDecoder(), TrackTable(max_age_s=60.0)
    t0 = frames[0].ticks
    out = []
    for f in frames:
        obs = dec.decode(f.hex, (f.ticks - t0) / BEAST_TICK_HZ)
        if obs is not None:
            table.update(obs)
            out.append((f, obs))
    return out, table, dec


def test_beast_framing_matches_pymodes_parser(sample_bytes):
    ref_parser = pytest.importorskip("pyModeS.cli._source")._parse_beast_buffer
    ref, rest = ref_parser(sample_bytes)
    ours = BeastFramer().feed(sample_bytes)
    assert rest == b""
    assert [(f.ticks, f.hex) for f in ours if f.kind != 0x31] == ref
    assert len(ref) == 239


def test_beast_framing_does_not_depend_on_chunk_boundaries(sample_bytes):
    whole = BeastFramer().feed(sample_bytes)
    framer, pieces = BeastFramer(), []
    for i in range(0, len(sample_bytes), 7):
        pieces += framer.feed(sample_bytes[i:i + 7])
    assert pieces == whole


def test_sample_positions_and_identities_match_pymodes_reference(sample_bytes):
    frames = BeastFramer().feed(sample_bytes)
    decoded, table, dec = _decode_stream(frames)
    positions = [(f, o) for f, o in decoded if o.lat_deg is not None]
    assert len(positions) == 3  # the first position frame has no partner yet and no reference
    for f, o in positions:
        ref = pyModeS.decode(f.hex, reference=TOULOUSE)
        assert o.icao24 == ref["icao"].lower()
        assert o.lat_deg == pytest.approx(ref["latitude"], abs=1e-9)
        assert o.lon_deg == pytest.approx(ref["longitude"], abs=1e-9)
        assert o.alt_ft == ref["altitude"]
    ref_ids = {}
    for f in frames:
        d = pyModeS.decode(f.hex) if f.kind != 0x31 else {}
        if d.get("df") in (17, 18) and d.get("crc_valid") and d.get("callsign"):
            ref_ids[d["icao"].lower()] = d["callsign"].strip("_ ")
    # ADS-B identifications only: 3981e4's callsign comes in a Comm-B reply (DF20), whose
    # address is recovered from the parity, not sent in clear; it is not used
    assert ref_ids == {"48520a": "TRA89M"}
    assert {k: t.callsign for k, t in table.tracks.items() if t.callsign} == ref_ids
    track = table.tracks["48520a"]
    assert track.has_position and track.has_velocity and track.ground_speed_kt == 395.0
    assert dec.counts["crc_fail"] == 0 and dec.counts["not_adsb"] == 216


def test_corrupted_frame_is_counted_as_crc_failure_not_decoded():
    msg = bytearray.fromhex("8D406B902015A678D4D220AA4BDA")
    msg[5] ^= 0x10
    dec = ModeSDecoder()
    assert dec.decode(msg.hex(), 0.0) is None
    assert dec.counts["crc_fail"] == 1
    assert dec.decode("zz", 0.0) is None and dec.decode("8D40", 0.0) is None
    assert dec.counts["undecodable"] == 2


def test_beast_framer_skips_garbage_and_frames_cut_short():
    good = encode_beast_frame(bytes.fromhex("8D406B902015A678D4D220AA4BDA"), 0x1A1A1A)
    assert good.count(b"\x1a\x1a") == 3  # the timestamp's 0x1a bytes are doubled
    cut = encode_beast_frame(bytes.fromhex("8D406B902015A678D4D220AA4BDA"), 0x010203)[:12]
    framer = BeastFramer()
    frames = framer.feed(b"\x00\xffjunk" + cut + good + b"\x1a\x34\x00\x01" + good)
    assert [f.hex for f in frames] == ["8D406B902015A678D4D220AA4BDA"] * 2
    assert frames[0].ticks == 0x1A1A1A
    assert framer.counts["truncated_frames"] == 1 and framer.counts["garbage_bytes"] >= 7
    assert framer.counts["status_frames"] == 1


@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=400))
def test_beast_framer_never_raises_on_arbitrary_bytes(data):
    framer = BeastFramer()
    for f in framer.feed(data):
        assert len(f.message) in (2, 7, 14)


def test_sbs_lines_round_trip_through_the_track_table():
    obs = Observation("4ca2d6", 1633608000.25, Source.SBS, 48.9, 2.5, 3000.0, 180.0, 90.0, -500.0, "AFR12", False)
    table = TrackTable()
    for line in format_sbs_lines(obs):
        table.update(parse_sbs_line(line))
    t = table.tracks["4ca2d6"]
    assert (t.lat_deg, t.lon_deg, t.alt_ft, t.ground_speed_kt, t.course_deg, t.vertical_rate_fpm, t.callsign) == (
        48.9, 2.5, 3000.0, 180.0, 90.0, -500.0, "AFR12")
    assert t.position_t_s == pytest.approx(obs.t_s, abs=1e-3)


@pytest.mark.parametrize("line", ["", "hello", "MSG,9,1,1,4CA2D6,1,2021/10/07,12:00:00.000,,,,,,,,,,,,,,",
                                  "MSG,3,1,1,4CA2D6,1,2021/10/07,12:00:00.000,,,,3000,,,abc,2.5,,,0,0,0,0",
                                  "MSG,3,1,1,4CA2D6,1,2021/13/07,12:00:00.000,,,,3000,,,48.9,2.5,,,0,0,0,0",
                                  "MSG,3,1,1,4CA2D6,1,2021/10/07,12:00:00.000,,,,nan,,,48.9,2.5,,,0,0,0,0"])
def test_sbs_rejects_what_is_not_sbs_with_a_clear_error(line):
    with pytest.raises(SbsError):
        parse_sbs_line(line)


@settings(max_examples=200, deadline=None)
@given(st.text(max_size=200))
def test_sbs_parser_raises_only_sbs_error(text):
    try:
        parse_sbs_line("MSG," + text)
    except SbsError:
        pass


def test_track_table_drops_absurd_values_and_counts_them():
    table = TrackTable(max_age_s=20.0)
    base = dict(source=Source.SBS)
    assert table.update(Observation("abc123", 10.0, lat_deg=48.0, lon_deg=2.0, alt_ft=3000.0, **base))
    assert not table.update(Observation("xyz", 10.0, lat_deg=48.0, lon_deg=2.0, alt_ft=3000.0, **base))
    assert not table.update(Observation("abc124", 10.0, lat_deg=95.0, lon_deg=2.0, alt_ft=3000.0, **base))
    assert not table.update(Observation("abc125", 10.0, lat_deg=48.0, lon_deg=2.0, alt_ft=90000.0, **base))
    assert not table.update(Observation("abc123", 11.0, ground_speed_kt=3000.0, course_deg=10.0, **base))
    assert not table.update(Observation("abc123", 12.0, lat_deg=49.0, lon_deg=2.0, alt_ft=3000.0, **base))  # 60 NM/2 s
    assert not table.update(Observation("abc123", 9.0, lat_deg=48.0, lon_deg=2.0, alt_ft=3000.0, **base))
    assert not table.update(Observation("abc126", 10.0, lat_deg=48.0, lon_deg=2.0, alt_ft=3000.0, **base), now_s=40.0)
    assert not table.update(Observation("abc127", math.nan, lat_deg=48.0, lon_deg=2.0, alt_ft=3000.0, **base))
    assert dict(table.dropped) == {"bad_address": 1, "bad_position": 1, "bad_altitude": 1, "bad_velocity": 1,
                                   "position_jump": 1, "out_of_order": 1, "stale": 2}
    assert table.tracks["abc123"].lat_deg == 48.0
    assert [t.icao24 for t in table.airborne(25.0)] == ["abc123"]
    assert table.age_out(31.0) == ["abc123"] and table.dropped["aged_out"] == 1 and not table.tracks


def test_adsb_vehicle_round_trip_through_pymavlink():
    from pymavlink.dialects.v20 import common as mavlink

    obs = Observation("3c6444", 1000.0, Source.MAVLINK, 48.95, 2.45, 4500.0, 210.0, 275.5, -800.0, "DLH4AB")
    link = mavlink.MAVLink(None, srcSystem=1)
    wire = link.adsb_vehicle_encode(**adsb_vehicle_fields(obs, tslc_s=1)).pack(link)
    msg = mavlink.MAVLink(None).decode(bytearray(wire))
    back = observation_from_adsb_vehicle(msg, t_s=1001.0)
    assert back.icao24 == "3c6444" and back.callsign == "DLH4AB" and back.t_s == 1000.0
    assert back.lat_deg == pytest.approx(48.95, abs=1e-7) and back.lon_deg == pytest.approx(2.45, abs=1e-7)
    assert back.alt_ft == pytest.approx(4500.0, abs=0.01)
    assert back.ground_speed_kt == pytest.approx(210.0, abs=0.02)
    assert back.course_deg == pytest.approx(275.5, abs=0.01)
    assert back.vertical_rate_fpm == pytest.approx(-800.0, abs=2.0)


def test_synthetic_intruders_pass_through_their_meeting_point():
    from aclm_airspace.live.replay import ReplayError, synthetic_observations

    obs = synthetic_observations(["crossing:38.9,-76.98,6000,10,120", "head_on:38.95,-77.0,5000,180,90,150"],
                                 t0_s=1000.0)
    at = {(o.icao24, o.t_s): o for o in obs}
    cross, head = at[("5e0000", 1120.0)], at[("5e0001", 1090.0)]
    assert (cross.lat_deg, cross.lon_deg, cross.alt_ft) == pytest.approx((38.9, -76.98, 6000.0), abs=1e-7)
    assert cross.course_deg == pytest.approx(100.0) and head.course_deg == pytest.approx(0.0)
    assert (head.lat_deg, head.lon_deg) == pytest.approx((38.95, -77.0), abs=1e-7) and head.ground_speed_kt == 150.0
    first = at[("5e0001", 1000.0)]  # 90 s earlier at 150 kt on course 0: 3.75 NM south
    assert (38.95 - first.lat_deg) * 60.0 == pytest.approx(3.75, rel=2e-3)
    with pytest.raises(ReplayError, match="GEOMETRY"):
        synthetic_observations(["sideways:38.9,-76.98,6000,10,120"], 0.0)
