"""The vehicle node on a real rclpy graph against ArduPlane SITL; prints one JSON line.

Run inside ``private-net``: ``python tests/sitl_cases/ardupilot_vehicle_node.py --signal rpm``.
One SITL boot (``--speedup``, default 5). ``mavlink_bridge_node`` connects to SERIAL1
(``tcp:127.0.0.1:5762``) with the shipped ``arduplane_sitl`` airframe and engine profile; the
harness's control link stays on SERIAL0 (5760), GLOBAL_POSITION_INT / VFR_HUD / WIND asked at
10 Hz there.

``--signal rpm`` boots with ``RPM1_TYPE 10``; ``energy`` without an RPM sensor and with
``SIM_ESC_TELEM 0`` (no ESC_TELEMETRY_1_TO_4; ``--esc`` keeps it). Reported:

- ``dialect``: the latched ``vehicle/state`` (autopilot, rate results, measured rates) and the
  achieved speedup (simulated s of time_boot_ms over wall s);
- ``ground`` / ``air``: ``aircraft/state`` against the control link: position (GCS positions
  interpolated at the state's vehicle time), true airspeed (VFR_HUD IAS through ISA density),
  and in the air the wind against ArduPilot's WIND (``--wind SPD@FROM``, set before take-off)
  and the states above 12 m/s TAS (the plane cruises at ~22, above the airframe's measured glides);
- ``failure``: the engine failed in an AUTO loiter at ``--alt`` m (``SIM_ENGINE_FAIL 2`` then
  ``SIM_ENGINE_MUL 0``); its vehicle time is the middle of the last GLOBAL_POSITION_INT before
  the PARAM_SET and the first after its echo (``fail_bracket_s``); the emergencies published
  until ``--settle`` wall s after the first, with their evidence and latency.
"""
from __future__ import annotations

import argparse
import bisect
import json
import math
import statistics
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from vehicle_graph import KDCA_HOME, VehicleGraph, parse_flat  # noqa: E402

from aclm_planner.mavlink.protocol import MAVLINK  # noqa: E402
from aclm_planner.sitl.ardupilot import (  # noqa: E402
    ArduPlaneSitl,
    collect,
    drain,
    set_message_interval,
    set_params,
    takeoff_to_loiter,
    wait_message,
    wait_ready,
)
from aclm_planner.vehicle.telemetry import ias_to_tas_mps  # noqa: E402

EARTH_R_M = 6_371_000.0


def gcs_streams(conn: Any) -> None:
    """10 Hz (simulated) GLOBAL_POSITION_INT, VFR_HUD and WIND on the control link."""
    for name in ("GLOBAL_POSITION_INT", "VFR_HUD", "WIND"):
        set_message_interval(conn, getattr(MAVLINK, f"MAVLINK_MSG_ID_{name}"), 10.0)


def compare(g: VehicleGraph, conn: Any, wall_s: float) -> dict[str, Any]:
    """``aircraft/state`` of the last ``wall_s`` against the control link's telemetry of the same time."""
    drain(conn)
    msgs = collect(conn, wall_s, ["GLOBAL_POSITION_INT", "VFR_HUD", "WIND"])
    gpi = sorted((m.time_boot_ms / 1000.0, m) for _, m in msgs if m.get_type() == "GLOBAL_POSITION_INT")
    times = [t for t, _ in gpi]
    # the node may lag behind the control link: wait until its states pass the window's end
    t_end_wall = time.monotonic()
    g.wait(lambda: bool(g.states) and g.states[-1]["vehicle_time_s"] >= times[-1], 20.0)
    caught_up = [s for s in g.states if s["vehicle_time_s"] >= times[-1]]
    lag_wall_s = round(caught_up[0]["_rx"] - t_end_wall, 3) if caught_up else None
    states = [s for s in g.states if times[0] <= s["vehicle_time_s"] <= times[-1] and not s.get("stale")]
    pos_err, alt_err, matched = [], [], 0
    for s in states:
        i = bisect.bisect_left(times, s["vehicle_time_s"])
        if i == 0 or i >= len(times):
            continue
        (t0, a), (t1, b) = gpi[i - 1], gpi[i]
        f = (s["vehicle_time_s"] - t0) / (t1 - t0) if t1 > t0 else 0.0
        lat = (a.lat + f * (b.lat - a.lat)) / 1e7
        lon = (a.lon + f * (b.lon - a.lon)) / 1e7
        alt = (a.alt + f * (b.alt - a.alt)) / 1000.0
        dn = math.radians(s["lat_deg"] - lat) * EARTH_R_M
        de = math.radians(s["lon_deg"] - lon) * EARTH_R_M * math.cos(math.radians(lat))
        pos_err.append(math.hypot(dn, de))
        alt_err.append(abs(s["alt_msl_m"] - alt))
        matched += 1
    huds = [(rx, m) for rx, m in msgs if m.get_type() == "VFR_HUD"]
    tas_err = []
    hud_at = [(next((m.time_boot_ms / 1000.0 for r2, m in reversed(msgs) if r2 <= rx
                     and m.get_type() == "GLOBAL_POSITION_INT"), None), h) for rx, h in huds]
    hud_at = [(t, h) for t, h in hud_at if t is not None]
    for s in states:  # the control link's VFR_HUD sent nearest the state's vehicle time
        if hud_at and s.get("airspeed_mps") is not None:
            _, h = min(hud_at, key=lambda th: abs(th[0] - s["vehicle_time_s"]))
            tas_err.append(abs(s["airspeed_mps"] - ias_to_tas_mps(float(h.airspeed), s["alt_msl_m"])))
    winds = [m for _, m in msgs if m.get_type() == "WIND"]
    last = states[-1] if states else {}
    out: dict[str, Any] = {
        "states": len(states), "matched": matched, "lag_wall_s": lag_wall_s,
        # one state per accepted GLOBAL_POSITION_INT: the position rate of SERIAL1 in simulated time
        "state_rate_sim_hz": (round((len(states) - 1) / (states[-1]["vehicle_time_s"] - states[0]["vehicle_time_s"]), 2)
                              if len(states) > 2 else None),
        "position_err_max_m": round(max(pos_err), 3) if pos_err else None,
        "alt_err_max_m": round(max(alt_err), 3) if alt_err else None,
        "tas_err_median_mps": round(statistics.median(tas_err), 3) if tas_err else None,
        "height_m": None if not gpi else gpi[-1][1].relative_alt / 1000.0,
        "states_above_12_mps": sum((s.get("airspeed_mps") or 0.0) > 12.0 for s in states),
        "fields": last.get("fields", {}),
    }
    if winds and last.get("wind") is not None:
        w = winds[-1]
        out["wind_ardupilot"] = {"speed_mps": round(float(w.speed), 2), "from_deg": round(float(w.direction) % 360, 1)}
        out["wind_state"] = {k: round(float(v), 2) for k, v in last["wind"].items()}
    return out


def timed_failure(conn: Any) -> dict[str, float]:
    """Fail the engine; the vehicle time of ``SIM_ENGINE_MUL 0`` bracketed by two positions, s."""
    set_params(conn, {"SIM_ENGINE_FAIL": 2})
    drain(conn)
    before = wait_message(conn, "GLOBAL_POSITION_INT", timeout_s=5.0).time_boot_ms / 1000.0
    set_params(conn, {"SIM_ENGINE_MUL": 0})
    after = wait_message(conn, "GLOBAL_POSITION_INT", timeout_s=5.0).time_boot_ms / 1000.0
    return {"fail_vehicle_time_s": round(0.5 * (before + after), 3), "fail_bracket_s": round(after - before, 3),
            "fail_wall_s": time.monotonic()}


def emergencies_after(g: VehicleGraph, failure: dict[str, float], settle_s: float, timeout_s: float) -> dict:
    """Wait for the first emergency, then ``settle_s`` more; every emergency with its latency."""
    g.wait(lambda: g.emergencies, timeout_s)
    if g.emergencies:
        time.sleep(settle_s)  # a second emergency would come within this (the monitor is latched)
    out = []
    for e in g.emergencies:
        ev = e.get("evidence", {})
        out.append({"emergency_id": e["emergency_id"], "signal": ev.get("signal"), "text": ev.get("text"),
                    "values": ev.get("values", {}),
                    "onset_vehicle_time_s": ev.get("onset_vehicle_time_s"),
                    "detected_vehicle_time_s": ev.get("detected_vehicle_time_s"),
                    "latency_s": (None if ev.get("detected_vehicle_time_s") is None else
                                  round(ev["detected_vehicle_time_s"] - failure["fail_vehicle_time_s"], 3)),
                    "wall_latency_s": round(e["_rx"] - failure["fail_wall_s"], 3)})
    return {"emergencies": out, **{k: v for k, v in failure.items() if k != "fail_wall_s"}}


def floats(text: Any) -> dict[str, float]:
    """A flattened ``name=Hz`` info entry as numbers."""
    return {k: float(v) for k, v in parse_flat(text).items()}


def speedup_of(conn: Any, wall_s: float = 2.0) -> float:
    """Simulated s per wall s over ``wall_s`` (GLOBAL_POSITION_INT.time_boot_ms)."""
    drain(conn)
    msgs = collect(conn, wall_s, ["GLOBAL_POSITION_INT"])
    (w0, a), (w1, b) = msgs[0], msgs[-1]
    return round((b.time_boot_ms - a.time_boot_ms) / 1000.0 / (w1 - w0), 2)


def main() -> dict:
    ap = argparse.ArgumentParser()
    ap.add_argument("--signal", choices=("rpm", "energy"), default="rpm")
    ap.add_argument("--speedup", type=float, default=5.0)
    ap.add_argument("--alt", type=float, default=300.0, help="loiter height above home, m")
    ap.add_argument("--wind", default="", help="SIM_WIND SPD@FROM (m/s@deg), set before take-off")
    ap.add_argument("--esc", action="store_true", help="energy: keep the SITL's ESC telemetry (SIM_ESC_TELEM 1)")
    ap.add_argument("--settle", type=float, default=3.0, help="wall s to watch for a second emergency")
    args = ap.parse_args()
    out: dict[str, Any] = {"args": vars(args)}
    started = time.monotonic()
    # energy: an aircraft with no engine-speed telemetry at all (no RPM sensor, no ESC telemetry)
    params = {"RPM1_TYPE": 10} if args.signal == "rpm" else {} if args.esc else {"SIM_ESC_TELEM": 0}
    with ArduPlaneSitl(home=KDCA_HOME, speedup=args.speedup, params=params) as sitl:
        conn = sitl.conn
        g = VehicleGraph(f"tcp:127.0.0.1:{sitl.port_serial1}")
        try:
            wait_ready(conn)
            gcs_streams(conn)
            g.wait(lambda: "rates_measured_hz" in g.info(), 30.0)
            info = g.info()
            out["dialect"] = {"autopilot": info.get("autopilot"), "info": info,
                              "rate_results": parse_flat(info.get("rate_results")),
                              "rates_requested_hz": floats(info.get("rates_requested_hz")),
                              "rates_measured_hz": floats(info.get("rates_measured_hz")),
                              "speedup_achieved": speedup_of(conn)}
            out["ground"] = compare(g, conn, 2.0)
            if args.wind:
                spd, frm = (float(x) for x in args.wind.split("@"))
                set_params(conn, {"SIM_WIND_SPD": spd, "SIM_WIND_DIR": frm})
            takeoff_to_loiter(conn, args.alt, timeout_s=240.0)
            if args.wind:  # ArduPilot's estimate converges in the loiter's turns
                spd = float(args.wind.split("@")[0])
                wait_message(conn, "WIND", timeout_s=60.0, condition=lambda m: abs(float(m.speed) - spd) < 0.5)
            out["air"] = compare(g, conn, 2.0)
            out["before_failure_emergencies"] = len(g.emergencies)
            failure = timed_failure(conn)
            out["failure"] = emergencies_after(g, failure, args.settle, timeout_s=20.0)
        finally:
            g.close()
    out["wall_s"] = round(time.monotonic() - started, 1)
    return out


if __name__ == "__main__":
    print(json.dumps(main(), default=str))
