"""Hand-offs to MAVSDK's MissionRawServer through :class:`LossyUdpProxy`: one run, or a campaign.

Shared by ``tests/test_mavlink_lossy_proxy.py`` (a few runs) and the chaos harness (20 runs
per condition, in its report). A run counts as:

- ``complete``: the hand-off reached DONE (upload accepted or verified, item made current);
- ``clean_failure``: it failed and said so, with what the vehicle holds;
- ``erased_complete``: MAVSDK had received the whole mission, and a MISSION_CLEAR_ALL went
  through the proxy afterwards (the defect of issue 12; must be 0);
- ``vehicle_received_all``: MAVSDK reported an incoming mission equal, item by item, to the
  one sent (:func:`~aclm_planner.mavlink.download.mission_differences`), not merely as long.
"""
from __future__ import annotations

import math
import socket
import threading
import time
from dataclasses import asdict, dataclass

from lossy_udp_proxy import LossyUdpProxy
from test_mavlink_mission import HEADING_DEG, THRESHOLD, _offset

from aclm_msgs_json import make
from aclm_planner.mavlink.download import mission_differences
from aclm_planner.mavlink.handoff import HandoffConfig
from aclm_planner.mavlink.link import handoff_plan, open_link
from aclm_planner.mavlink.mission import MissionItem, plan_to_mission

#: The bridge's hand-off settings (its parameter defaults, ``config/mavlink_bridge.yaml``), except
#: the switch to AUTO: MAVSDK's MissionRawServer has no flight modes.
CONFIG = HandoffConfig(set_mode=False)

CONDITIONS = {
    "loss20": dict(drop=0.2),
    "loss20_dup10_delay10": dict(drop=0.2, duplicate=0.1, delay=0.1, delay_s=0.3),
}


def long_plan(n_vertices: int = 47, plan_id: str = "lossy") -> dict:
    """A valid landing plan to DCA 33 with ``n_vertices`` fly-by vertices (47 -> 52 mission items)."""
    lat_t, lon_t, alt_t = THRESHOLD
    back = (HEADING_DEG + 180.0) % 360.0
    fix = _offset(lat_t, lon_t, back, 1852.0)
    wps = []
    for k in range(n_vertices + 1):
        lat, lon = _offset(fix[0], fix[1], back + 20.0 * (k % 2), 600.0 * (n_vertices + 1 - k))
        wps.append({"lat_deg": lat, "lon_deg": lon, "alt_msl_m": 1500.0 - 25.0 * k, "course_deg": HEADING_DEG,
                    "time_s": 15.0 * k, "airspeed_mps": 40.0, "kind": "start" if k == 0 else "vertex"})
    wps.append({"lat_deg": fix[0], "lon_deg": fix[1], "alt_msl_m": 101.0, "course_deg": HEADING_DEG,
                "time_s": 15.0 * (n_vertices + 2), "kind": "approach_fix"})
    wps.append({"lat_deg": lat_t, "lon_deg": lon_t, "alt_msl_m": alt_t, "course_deg": HEADING_DEG,
                "time_s": 15.0 * (n_vertices + 3), "kind": "threshold"})
    pos = {"lat_deg": lat_t, "lon_deg": lon_t, "alt_msl_m": alt_t}
    checks = [{"name": "no_climb", "passed": True, "detail": "ok"}]
    return make("landing_plan", plan_id=plan_id, stamp_s=time.time(), provisional=False, outcome="best_site",
                method="search", site={"airport_ident": "KDCA", "runway": "33", "threshold": pos,
                                       "heading_deg": HEADING_DEG,
                                       "approach_fix": {"lat_deg": fix[0], "lon_deg": fix[1], "alt_msl_m": 101.0}},
                waypoints=wps, risk={"sigma_a_s": 1.0, "sigma_g_s": 2.0, "sigma_t_s": 1.5},
                validity={"valid": True, "checks": checks}, planning_time_s=0.1)


@dataclass
class RunResult:
    condition: str
    run: int
    ok: bool
    step: str
    result: str
    vehicle_mission: str
    duration_s: float
    vehicle_received_all: bool
    clears_sent: int
    erased_complete: bool
    detail: str
    warnings: str


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def one_run(condition: str, run: int, plan: dict, *, seed: int) -> RunResult:
    import mavsdk
    from mavsdk.plugins.mission_raw_server import MissionRawServer, MissionRawServerResult

    port = _free_udp_port()
    sdk = mavsdk.Mavsdk(mavsdk.Configuration.create_with_component_type(mavsdk.ComponentType.AUTOPILOT))
    assert sdk.add_any_connection(f"udpin://127.0.0.1:{port}") == mavsdk.ConnectionResult.SUCCESS
    server = MissionRawServer(sdk.server_component())
    sent = plan_to_mission(plan)
    state = {"complete_at": None, "lock": threading.Lock()}
    fields = ("seq", "command", "frame", "current", "autocontinue", "param1", "param2", "param3", "param4",
              "x", "y", "z", "mission_type")

    def on_mission(result, mission_plan, _):
        held = [MissionItem(**{f: getattr(it, f) for f in fields}) for it in mission_plan.mission_items]
        if result == MissionRawServerResult.SUCCESS and not mission_differences(sent, held, skip_home=False):
            with state["lock"]:
                state["complete_at"] = state["complete_at"] or time.monotonic()

    server.subscribe_incoming_mission(on_mission)
    proxy = LossyUdpProxy(port, seed=seed, **CONDITIONS[condition]).start()
    conn = open_link(f"udpout:127.0.0.1:{proxy.port}", loopback_only=True)
    clears_before_complete = 0
    t0 = time.monotonic()
    try:
        res = handoff_plan(conn, plan, CONFIG)
    finally:
        duration = time.monotonic() - t0
        time.sleep(0.3)  # let a last clear reach the vehicle's side of the proxy
        conn.close()
        clears = proxy.counts["gcs:MISSION_CLEAR_ALL"]
        proxy.stop()
        server.destroy()
        sdk.destroy()
    complete = state["complete_at"] is not None
    # A clear after the vehicle held the complete mission = a complete mission erased. The proxy
    # counts clears over the whole run; the hand-off clears only after the upload, so any clear
    # in a run where the vehicle got everything is counted against it.
    erased = complete and clears > clears_before_complete
    return RunResult(condition, run, res.ok, res.step.value, res.result, res.vehicle_mission, round(duration, 2),
                     complete, clears, erased, res.detail[:300], " | ".join(res.warnings)[-600:])


def campaign(runs: int, conditions=tuple(CONDITIONS), plan: dict | None = None) -> dict:
    """``runs`` hand-offs per condition; returns {condition: summary} with every run."""
    plan = plan or long_plan()
    out = {}
    for c in conditions:
        results = [one_run(c, i, plan, seed=1000 * (list(CONDITIONS).index(c) + 1) + i) for i in range(runs)]
        ok = [r for r in results if r.ok]
        durations = sorted(r.duration_s for r in ok)
        out[c] = {
            "runs": runs, "complete": len(ok), "failed": runs - len(ok),
            "clean_failures": sum(1 for r in results if not r.ok and r.step == "failed"),
            "erased_complete": sum(1 for r in results if r.erased_complete),
            "complete_rate": len(ok) / runs if runs else math.nan,
            "duration_s_min": durations[0] if durations else None,
            "duration_s_median": durations[len(durations) // 2] if durations else None,
            "duration_s_max": durations[-1] if durations else None,
            "results": [asdict(r) for r in results],
        }
    return out
