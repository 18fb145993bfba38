"""The suite as separate processes (aclm_bringup → resolved executables + YAML), engine-out end to end.

The bring-up includes ``traffic_node`` (on by default), pointed at an SBS port where nothing
listens at first: it must be ready with an empty picture, then read ``aclm-adsb-replay``'s
synthetic intruder once the replay serves that port, and the planner's plan must carry it; then
a slice of the real Paris recording, replayed as SBS-1 on the same port, shows on traffic/tracks.
"""
from __future__ import annotations

import json
import os
import signal
import socket
import statistics
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest
from ros_testing import RosHarness, current_domain_env, stop_process_group

from aclm_msgs_json import encode, make
from aclm_msgs_json.ros.qos import EMERGENCY_PUB_QOS, LATCHED_QOS, NODE_STATE_QOS, RELIABLE_QOS

pytestmark = [pytest.mark.ros, pytest.mark.slow]
REPO = Path(__file__).resolve().parents[1]
STATE = dict(lat_deg=38.84782705, lon_deg=-76.982213, alt_msl_m=2256.7, course_deg=1.5, airspeed_mps=46.3,
             wind={"speed_mps": 3.6, "from_deg": 290.0})


def _free_tcp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def suite():
    ns = f"/aclm_mp_{uuid.uuid4().hex[:6]}"
    sbs_port = _free_tcp_port()  # nothing listens there until test_traffic_node_... starts a replay
    proc = subprocess.Popen([sys.executable, str(REPO / "launch_scripts" / "aclm_bringup"), "--no-bridge",
                             "--namespace", ns, "--set", f"traffic_node.sbs_port={sbs_port}"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            start_new_session=True, env=os.environ.copy())
    h = RosHarness()
    h.ns, h.proc, h.sbs_port = ns, proc, sbs_port
    h.traffic_state = h.record(f"{ns}/traffic/state", NODE_STATE_QOS, expect="node_state")
    h.tracks = h.record(f"{ns}/traffic/tracks", RELIABLE_QOS, expect="traffic_tracks")
    h.plans = h.record(f"{ns}/plan", LATCHED_QOS, expect="landing_plan")
    h.status = h.record(f"{ns}/plan/status", RELIABLE_QOS, expect="plan_status")
    h.sites = h.record(f"{ns}/sites/ranked", LATCHED_QOS, expect="ranked_sites")
    h.planner_state = h.record(f"{ns}/planner/state", NODE_STATE_QOS, expect="node_state")
    yield h
    h.close()
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGINT)
        proc.wait(timeout=30)


def _engine_out(h, eid: str) -> tuple[float, float]:
    """Publish one emergency; return (trigger→provisional, trigger→final) in seconds."""
    pub = h.publisher(f"{h.ns}/emergency", EMERGENCY_PUB_QOS)
    t0 = time.monotonic()
    pub.publish(encode(make("emergency", stamp_s=time.time(), emergency_id=eid, kind="engine_out",
                            state=dict(stamp_s=time.time(), **STATE))))
    t_prov = t_final = None
    deadline = t0 + 30
    while time.monotonic() < deadline and t_final is None:
        h.executor.spin_once(timeout_sec=0.01)
        for p in h.plans:
            if p["emergency_id"] == eid:
                if p["provisional"] and t_prov is None:
                    t_prov = time.monotonic() - t0
                if not p["provisional"]:
                    t_final = time.monotonic() - t0
    statuses = [s for s in h.status if s.get("emergency_id") == eid]
    assert t_final is not None, f"no final plan for {eid}; statuses: {statuses}"
    return (t_prov if t_prov is not None else float("nan")), t_final


def test_three_node_processes_plan_an_engine_out(suite):
    h = suite
    pub = h.publisher(f"{h.ns}/emergency", EMERGENCY_PUB_QOS)
    # Readiness is the planner's latched state: delivered whenever this probe's discovery completes.
    assert h.spin_until(lambda: bool(h.planner_state) and h.planner_state[-1]["ready"], 120), \
        f"planner never became ready: {h.planner_state[-1:]}"
    assert h.spin_until(lambda: pub.get_subscription_count() >= 2, 30), "planner and site selection not matched"
    runs = int(os.environ.get("ACLM_LATENCY_RUNS", "5"))  # the issue note uses 20
    latencies = [_engine_out(h, f"eo-mp-{i}") for i in range(runs)]
    last = f"eo-mp-{runs - 1}"
    final = [p for p in h.plans if p["emergency_id"] == last and not p["provisional"]][-1]
    assert final["validity"]["valid"]
    assert h.spin_until(lambda: any(s["emergency_id"] == last for s in h.sites), 5), "site selection ranked it"
    prov = statistics.median(t for t, _ in latencies)
    fin = statistics.median(t for _, t in latencies)
    print(json.dumps({"trigger_to_provisional_median_s": prov, "trigger_to_final_median_s": fin, "n": runs}))


def test_engine_out_trigger_prints_the_final_plan(suite):
    h = suite
    out = subprocess.run([sys.executable, str(REPO / "launch_scripts" / "engine_out_trigger"), "--lat", "38.8478",
                          "--lon", "-76.9822", "--alt-ft", "7400", "--course-deg", "1.5", "--wind", "7@290",
                          "--namespace", h.ns, "--timeout-s", "60"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    plan = json.loads(out.stdout.strip().splitlines()[-1])
    assert plan["schema"] == "aclm/landing_plan/v1" and not plan["provisional"] and plan["validity"]["valid"]


def test_traffic_node_in_the_bringup_reads_a_replay_and_the_plan_carries_its_traffic(suite):
    h = suite
    # no receiver yet: ready, an empty picture, and a state that says why
    assert h.spin_until(lambda: bool(h.traffic_state) and bool(h.tracks), 60), "traffic_node silent in the bring-up"
    first = h.traffic_state[-1]
    assert first["ready"] and first["lifecycle"] == "active" and first["info"]["connected"] == "none", first
    assert "no ADS-B source connected: empty traffic picture" in first["detail"]
    assert f"sbs 127.0.0.1:{h.sbs_port} not connected" in first["detail"]
    assert all(m["tracks"] == [] for m in h.tracks) and not any("connect" in k for k in h.tracks[-1]["dropped"])
    # a synthetic intruder 20 NM east of the shipped case, flying south at 3000 ft, served as SBS-1
    from aclm_msgs_json.ros_run import resolve_executable, workspace_env

    env = workspace_env()
    replay = subprocess.Popen([str(resolve_executable("aclm_airspace", "aclm-adsb-replay", env)), "synthetic",
                               "--intruder", "crossing:38.85,-76.55,3000,90,300", "--format", "sbs",
                               "--port", str(h.sbs_port), "--wait-s", "60"],
                              env=current_domain_env(env), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                              start_new_session=True)
    try:
        seen = lambda: [t for m in h.tracks for t in m["tracks"] if t["icao24"] == "5e0000"]  # noqa: E731
        assert h.spin_until(lambda: bool(seen()), 30), f"no intruder on traffic/tracks; state {h.traffic_state[-1:]}"
        t = seen()[-1]
        assert t["source"] == "sbs" and t["callsign"] == "SYN0" and t["course_deg"] == pytest.approx(180.0, abs=0.2)
        assert t["alt_msl_m"] == pytest.approx(3000 * 0.3048, abs=1.0) and t["age_s"] < 5.0
        assert h.spin_until(lambda: h.traffic_state[-1]["info"]["connected"] == "sbs", 10), h.traffic_state[-1]
        assert h.traffic_state[-1]["detail"] == f"reading sbs 127.0.0.1:{h.sbs_port} connected"
        assert h.spin_until(lambda: bool(h.planner_state) and h.planner_state[-1]["ready"], 120), \
            f"planner never became ready: {h.planner_state[-1:]}"
        _engine_out(h, "eo-mp-traffic")
        final = [p for p in h.plans if p["emergency_id"] == "eo-mp-traffic" and not p["provisional"]][-1]
        assert final["validity"]["valid"], final["validity"]
        verdict = final["traffic"]
        assert verdict["n_tracks"] == 1 and verdict["minima_kept"] and verdict["hard_minimum_kept"], verdict
        status = lambda: [s for s in h.status if s.get("emergency_id") == "eo-mp-traffic" and s["phase"] == "final"]  # noqa: E731
        assert h.spin_until(lambda: bool(status()), 10) and "; traffic: " in status()[-1]["error_msg"], status()
    finally:
        stop_process_group(replay)


def test_a_paris_slice_replayed_as_sbs_into_the_running_suite_shows_on_traffic_tracks(suite):
    """Issue 16: real traffic (30 s of the Paris recording, below 10 000 ft) into the bring-up's traffic_node."""
    from aclm_airspace.live.replay import load_events
    from aclm_airspace.recordings import adsb_dir
    from aclm_msgs_json.ros_run import resolve_executable, workspace_env

    h = suite
    path = adsb_dir() / "quickstart.json.gz"
    if not path.is_file():
        pytest.skip(f"ADS-B recording not found at {path} (set ACLM_ADSB_DIR)")
    expected = {obs.icao24 for _, obs in load_events(path, "mavlink", start_s=1800.0, duration_s=30.0,
                                                          max_alt_ft=10000.0)
                if obs.lat_deg is not None and obs.alt_ft is not None and not obs.on_ground}
    assert len(expected) >= 5
    env = workspace_env()
    n_before = len(h.tracks)
    replay = subprocess.Popen([str(resolve_executable("aclm_airspace", "aclm-adsb-replay", env)), str(path),
                               "--format", "sbs", "--port", str(h.sbs_port), "--speed", "10", "--start-s", "1800",
                               "--duration-s", "30", "--max-alt-ft", "10000", "--wait-s", "60"],
                              env=current_domain_env(env), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                              start_new_session=True)
    try:
        seen = lambda: {t["icao24"] for m in h.tracks[n_before:] for t in m["tracks"]} & expected  # noqa: E731
        assert h.spin_until(lambda: len(seen()) >= 0.8 * len(expected), 60), \
            f"saw {len(seen())} of {len(expected)} aircraft of the slice; state {h.traffic_state[-1:]}"
        paris = [t for m in h.tracks[n_before:] for t in m["tracks"] if t["icao24"] in expected]
        assert all(t["source"] == "sbs" and 48.0 < t["lat_deg"] < 49.8 and 1.4 < t["lon_deg"] < 3.6 for t in paris)
    finally:
        stop_process_group(replay)


def test_engine_out_trigger_times_out_with_a_message_and_nonzero_exit():
    out = subprocess.run([sys.executable, str(REPO / "launch_scripts" / "engine_out_trigger"), "--lat", "38.85",
                          "--lon", "-77.0", "--alt-ft", "5000", "--course-deg", "0", "--namespace",
                          f"/nobody_{uuid.uuid4().hex[:6]}", "--timeout-s", "2", "--state-lead-s", "0.2"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 1 and "no final plan" in out.stderr


def test_bringup_stops_every_node_on_ctrl_c(suite):
    proc = suite.proc
    assert proc.poll() is None
    os.killpg(proc.pid, signal.SIGINT)
    output, _ = proc.communicate(timeout=40)
    text = output.decode(errors="replace")
    assert "all nodes stopped" in text, text[-3000:]
    assert proc.returncode == 0
