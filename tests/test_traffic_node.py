"""traffic_node on real recordings: aclm-adsb-replay -> TCP / UDP on 127.0.0.1 -> traffic/tracks.

Both programs run as separate processes, resolved like ``ros2 run``; the test subscribes to the
node's topics. The Paris slice (30 min into the recording, 60 s, below 10 000 ft) goes through
SBS on the recording's clock; the Beast sample and ADSB_VEHICLE go through one node on the
arrival clock.
"""
from __future__ import annotations

import os
import signal
import socket
import subprocess

import pytest
from ros_testing import RosHarness, current_domain_env

from aclm_airspace.live.replay import load_events
from aclm_airspace.live.tracks import Observation
from aclm_airspace.recordings import adsb_dir
from aclm_msgs_json.ros.qos import RELIABLE_QOS
from aclm_msgs_json.ros_run import resolve_executable, workspace_env

pytestmark = pytest.mark.ros
ENV = workspace_env()
PARIS_SLICE = dict(start_s=1800.0, duration_s=60.0, max_alt_ft=10000.0)


def _recording(name: str):
    path = adsb_dir() / name
    if not path.is_file():
        pytest.skip(f"ADS-B recording not found at {path} (set ACLM_ADSB_DIR)")
    return path


def _free_port(kind=socket.SOCK_STREAM) -> int:
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _start(package: str, exe: str, *args: str) -> subprocess.Popen:
    return subprocess.Popen([str(resolve_executable(package, exe, ENV)), *args], env=current_domain_env(ENV),
                            stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, start_new_session=True)


def _stop(proc: subprocess.Popen) -> str:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGINT)
    try:
        out, _ = proc.communicate(timeout=15)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, _ = proc.communicate()
    return out.decode(errors="replace")


def _node(ns: str, **params) -> subprocess.Popen:
    args = ["--ros-args", "-r", f"__ns:={ns}"]
    for k, v in params.items():
        args += ["-p", f"{k}:={v}"]
    return _start("aclm_airspace", "traffic_node", *args)


def test_paris_slice_replayed_as_sbs_shows_on_traffic_tracks():
    path = _recording("quickstart.json.gz")
    expected: dict[str, Observation] = {}
    for _, obs in load_events(path, "mavlink", **PARIS_SLICE):  # the same slice, as observations
        if obs.lat_deg is not None and obs.alt_ft is not None and not obs.on_ground:
            expected[obs.icao24] = obs
    assert len(expected) >= 10
    port = _free_port()
    ns = "/traffic_sbs_test"
    node = _node(ns, sbs_port=port, stamp="message", max_age_s=120.0, publish_period_s=0.5)
    replay = _start("aclm_airspace", "aclm-adsb-replay", str(path), "--format", "sbs", "--port", str(port),
                    "--speed", "10", "--start-s", "1800", "--duration-s", "60", "--max-alt-ft", "10000",
                    "--wait-s", "60")
    h = RosHarness()
    try:
        got = h.record(f"{ns}/traffic/tracks", RELIABLE_QOS, expect="traffic_tracks")
        seen = lambda: {t["icao24"] for m in got for t in m["tracks"]}  # noqa: E731
        assert h.spin_until(lambda: len(seen()) >= 0.9 * len(expected), timeout_s=90.0), \
            f"saw {len(seen())} of {len(expected)} aircraft"
        h.spin_until(lambda: replay.poll() is not None, timeout_s=30.0)
        h.spin_for(1.5)
    finally:
        h.close()
        log = _stop(replay) + _stop(node)
    assert seen() <= set(expected), f"tracks not in the slice: {seen() - set(expected)}\n{log[-1500:]}"
    last = {t["icao24"]: t for t in got[-1]["tracks"]}
    assert last, log[-1500:]
    for icao, t in last.items():  # the newest position of each aircraft, to SBS's 5 decimals
        e = expected[icao]
        assert t["source"] == "sbs" and t["age_s"] >= 0.0
        assert abs(t["lat_deg"] - e.lat_deg) < 2e-5 and abs(t["lon_deg"] - e.lon_deg) < 2e-5
        assert abs(t["alt_msl_m"] - e.alt_ft * 0.3048) < 1.0


def test_beast_sample_and_adsb_vehicle_reach_traffic_tracks():
    beast_path, paris = _recording("sample_dump1090.bin"), _recording("quickstart.json.gz")
    beast_port, udp_port = _free_port(), _free_port(socket.SOCK_DGRAM)
    ns = "/traffic_beast_test"
    node = _node(ns, sbs_port=0, beast_port=beast_port, mavlink_url=f"udpin:127.0.0.1:{udp_port}",
                 max_age_s=60.0, publish_period_s=0.5)
    h = RosHarness()
    procs = []
    markers: list = []
    from visualization_msgs.msg import MarkerArray

    h.probe.create_subscription(MarkerArray, f"{ns}/traffic/markers", markers.append, RELIABLE_QOS)
    try:
        got = h.record(f"{ns}/traffic/tracks", RELIABLE_QOS, expect="traffic_tracks")
        assert h.spin_until(lambda: bool(got), timeout_s=60.0), "traffic_node published nothing"
        procs.append(_start("aclm_airspace", "aclm-adsb-replay", str(beast_path), "--format", "beast", "--port",
                            str(beast_port), "--speed", "4", "--wait-s", "60"))
        procs.append(_start("aclm_airspace", "aclm-adsb-replay", str(paris), "--format", "mavlink", "--port",
                            str(udp_port), "--speed", "10", "--start-s", "1800", "--duration-s", "30"))
        by_source = lambda s: {t["icao24"]: t for m in got for t in m["tracks"] if t["source"] == s}  # noqa: E731
        # the sample's last position of 48520a (43.6566 N) comes 12.7 s into it, its callsign at 7.6 s
        done = lambda: (by_source("beast").get("48520a", {}).get("callsign") == "TRA89M"  # noqa: E731
                        and by_source("beast")["48520a"]["lat_deg"] > 43.655 and len(by_source("mavlink")) >= 5)
        assert h.spin_until(done, timeout_s=90.0), f"beast {by_source('beast')}, mavlink {len(by_source('mavlink'))}"
    finally:
        h.close()
        log = "".join(_stop(p) for p in procs) + _stop(node)
    t = by_source("beast")["48520a"]
    assert t["callsign"] == "TRA89M" and t["alt_msl_m"] == pytest.approx(38000 * 0.3048)
    assert abs(t["lat_deg"] - 43.6566) < 0.01 and abs(t["lon_deg"] - 1.2296) < 0.01, log[-1500:]
    assert t["ground_speed_mps"] == pytest.approx(395 * 0.514444, abs=0.1)
    spheres = [m for a in markers for m in a.markers if m.ns == "traffic_tracks" and m.id == int("48520a", 16)]
    assert spheres and spheres[-1].text == "TRA89M" and spheres[-1].header.frame_id == "aclm_enu"
    assert spheres[-1].pose.position.z == pytest.approx(38000 * 0.3048)
