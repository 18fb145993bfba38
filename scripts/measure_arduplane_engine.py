#!/usr/bin/env python3
"""Measure what ArduPlane SITL's running engine shows: engine speed and specific excess power.

The numbers behind ``aclm_planner/data/engines/arduplane_sitl.yaml``. Runs itself inside
``<shared>/ardupilot/private-net`` when not already in a private network namespace.

1. Boot ArduPlane 4.6.2 SITL (``--model plane``, ``RPM1_TYPE 10``, speedup ``--speedup``, no
   wind), take off in AUTO and climb in an unlimited loiter (radius 300 m: bank ~5 deg) to
   ``TOP_M`` above home; GLOBAL_POSITION_INT, VFR_HUD and RPM at 10 Hz (simulated time).
2. For each throttle X of ``THROTTLES_PCT`` pin the throttle with ``THR_MIN = THR_MAX = X``
   (TECS then holds what it can by pitch), settle ``SETTLE_S`` simulated s, then record
   ``MEASURE_S`` simulated s: mean RPM.rpm1, mean VFR_HUD.throttle and airspeed (IAS), and the
   energy-height rate (least-squares slope of h + TAS^2/2g, TAS = |v_NED|: no wind).
   Below ``FLOOR_M`` the throttle is freed (0..100) and the plane climbs back first.
3. Excess power = energy rate + the dead-engine sink at the sample's airspeed, from
   ``load_airframe("arduplane_sitl")``. That airframe's measured glides span only
   8.5..14.5 m/s EAS and ``Airframe.gamma_air_deg`` raises outside them, so the sink is given
   two ways: ``clamped`` (airspeed clamped into the measured glides, as the engine monitor's
   ``_dead_sink_mps`` does) and ``polar`` (the fitted parabolic
   polar CD0 + k CL^2 extrapolated; None where it has no steady glide: drag exceeds weight above
   ~27 m/s). The clamped sink is the smaller one above 14.5 m/s, so an excess table from it is
   met by a running engine under either fix.
4. Fail the engine at the last throttle >= 25 % (``SIM_ENGINE_FAIL 2``, ``SIM_ENGINE_MUL 0``)
   and record RPM for 3 simulated s.

Prints progress, then one JSON object (also written to ``--out`` if given).
Usage: ``python scripts/measure_arduplane_engine.py [--speedup 10] [--out FILE.json]``
(about 3 wall minutes at speedup 10).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import statistics
import sys
import time
from pathlib import Path
from typing import Any

from aclm_planner.glide.aircraft import Airframe, load_airframe
from aclm_planner.mavlink.protocol import MAVLINK
from aclm_planner.sitl.ardupilot import (
    ArduPlaneSitl,
    fail_engine,
    set_message_interval,
    set_params,
    takeoff_to_loiter,
    wait_message,
    wait_ready,
)
from aclm_planner.sitl.private_net import PRIVATE_NET_MARKER, in_private_net, private_net_script
from aclm_planner.units import G0_MS2
from aclm_planner.vehicle.telemetry import ias_to_tas_mps

HOME = (38.8290, -77.0120, 5.0, 0.0)
THROTTLES_PCT = (100.0, 75.0, 50.0, 25.0, 0.0)
TOP_M = 500.0
FLOOR_M = 300.0
SETTLE_S = 10.0
MEASURE_S = 12.0
MS_TO_KT = 1.0 / 0.514444


def log(text: str) -> None:
    print(f"[measure {time.strftime('%H:%M:%S')}] {text}", file=sys.stderr, flush=True)


def dead_sink_mps(airframe: Airframe, ias_mps: float, tas_mps: float, *, clamp: bool) -> float:
    """Dead-engine sink (m/s) at indicated ``ias_mps`` / true ``tas_mps``, as the engine monitor
    computes it; ``clamp`` takes the airspeed into the measured glides' range first."""
    kt = max(1.0, ias_mps * MS_TO_KT)
    if clamp and airframe.glide_points:
        kt = min(max(kt, airframe.glide_points[0][0]), airframe.glide_points[-1][0])
    gamma = math.radians(airframe.gamma_air_deg(kt, include_margin=False))
    return tas_mps * math.sin(gamma)


def record(conn: Any, sim_s: float) -> list[dict]:
    """Samples at each GLOBAL_POSITION_INT for ``sim_s`` simulated s, with the newest VFR_HUD/RPM."""
    rows: list[dict] = []
    hud: Any = None
    rpm: float | None = None
    t_end: float | None = None
    deadline = time.monotonic() + 30.0 + 2.0 * sim_s
    while time.monotonic() < deadline:
        msg = conn.recv_match(type=["GLOBAL_POSITION_INT", "VFR_HUD", "RPM"], blocking=True, timeout=0.5)
        if msg is None:
            continue
        kind = msg.get_type()
        if kind == "VFR_HUD":
            hud = msg
        elif kind == "RPM":
            rpm = float(msg.rpm1)
        elif hud is not None:
            t = msg.time_boot_ms / 1000.0
            t_end = t + sim_s if t_end is None else t_end
            tas = math.sqrt((msg.vx / 100.0) ** 2 + (msg.vy / 100.0) ** 2 + (msg.vz / 100.0) ** 2)
            rows.append({"t": t, "h": msg.relative_alt / 1000.0, "alt": msg.alt / 1000.0, "tas": tas,
                         "ias": float(hud.airspeed), "thr": float(hud.throttle), "rpm": rpm})
            if t >= t_end:
                return rows
    raise RuntimeError(f"telemetry stopped: {len(rows)} samples in {sim_s} simulated s")


def slope(ts: list[float], ys: list[float]) -> float:
    tm, ym = statistics.fmean(ts), statistics.fmean(ys)
    return sum((t - tm) * (y - ym) for t, y in zip(ts, ys)) / sum((t - tm) ** 2 for t in ts)


def reduce_point(rows: list[dict], throttle_pct: float, airframe: Airframe, polar: Airframe) -> dict:
    ts = [r["t"] for r in rows]
    rate = slope(ts, [r["alt"] + r["tas"] ** 2 / (2.0 * G0_MS2) for r in rows])
    # the monitor's TAS is the IAS through ISA density (no wind): use the same for the sink
    tas_m = [ias_to_tas_mps(r["ias"], r["alt"]) for r in rows]
    sink_c = statistics.fmean(dead_sink_mps(airframe, r["ias"], v, clamp=True) for r, v in zip(rows, tas_m))
    try:
        sink_p: float | None = statistics.fmean(dead_sink_mps(polar, r["ias"], v, clamp=False)
                                                for r, v in zip(rows, tas_m))
    except ValueError:  # no steady glide of the extrapolated polar at that airspeed
        sink_p = None
    rpms = [r["rpm"] for r in rows if r["rpm"] is not None]
    return {"throttle_set_pct": throttle_pct,
            "throttle_reported_pct": round(statistics.fmean(r["thr"] for r in rows), 1),
            "rpm_mean": round(statistics.fmean(rpms), 1) if rpms else None,
            "rpm_min": round(min(rpms), 1) if rpms else None, "rpm_max": round(max(rpms), 1) if rpms else None,
            "ias_mps": round(statistics.fmean(r["ias"] for r in rows), 2),
            "tas_gps_mps": round(statistics.fmean(r["tas"] for r in rows), 2),
            "height_m": round(statistics.fmean(r["h"] for r in rows), 1),
            "energy_rate_mps": round(rate, 3), "dead_sink_clamped_mps": round(sink_c, 3),
            "dead_sink_polar_mps": None if sink_p is None else round(sink_p, 3),
            "excess_clamped_mps": round(rate + sink_c, 3),
            "excess_polar_mps": None if sink_p is None else round(rate + sink_p, 3), "samples": len(rows)}


def pin_throttle(conn: Any, pct: float) -> None:
    set_params(conn, {"THR_MIN": 0.0, "THR_MAX": max(pct, 1.0) if pct > 0 else 0.0})
    set_params(conn, {"THR_MIN": pct})


def climb_back(conn: Any) -> None:
    pos = wait_message(conn, "GLOBAL_POSITION_INT", timeout_s=5.0)
    if pos.relative_alt / 1000.0 >= FLOOR_M:
        return
    log(f"at {pos.relative_alt / 1000.0:.0f} m: climbing back to {TOP_M:.0f} m")
    set_params(conn, {"THR_MIN": 0.0, "THR_MAX": 100.0})
    wait_message(conn, "GLOBAL_POSITION_INT", timeout_s=120.0, condition=lambda m: m.relative_alt / 1000.0 >= TOP_M - 5)


def measure(speedup: float) -> dict:
    airframe = load_airframe("arduplane_sitl")
    polar = dataclasses.replace(airframe, glide_points=())
    out: dict[str, Any] = {"speedup": speedup, "home": HOME, "throttles_pct": THROTTLES_PCT,
                           "settle_s": SETTLE_S, "measure_s": MEASURE_S}
    started = time.monotonic()
    with ArduPlaneSitl(home=HOME, speedup=speedup, params={"RPM1_TYPE": 10}) as sitl:
        conn = sitl.conn
        wait_ready(conn)
        for name in ("GLOBAL_POSITION_INT", "VFR_HUD", "RPM"):
            set_message_interval(conn, getattr(MAVLINK, f"MAVLINK_MSG_ID_{name}"), 10.0)
        ground = record(conn, 2.0)
        out["ground_idle"] = {"rpm": ground[-1]["rpm"], "throttle_pct": ground[-1]["thr"]}
        log(f"on the ground: rpm {ground[-1]['rpm']}, throttle {ground[-1]['thr']} %; taking off")
        takeoff_to_loiter(conn, TOP_M, loiter_radius_m=300.0, timeout_s=240.0)
        points = []
        for pct in THROTTLES_PCT:
            climb_back(conn)
            pin_throttle(conn, pct)
            record(conn, SETTLE_S)
            point = reduce_point(record(conn, MEASURE_S), pct, airframe, polar)
            points.append(point)
            log(f"throttle {pct:.0f} %: {json.dumps(point)}")
        out["points"] = points
        climb_back(conn)
        pin_throttle(conn, 50.0)
        record(conn, SETTLE_S)
        fail_engine(conn)
        decay = record(conn, 3.0)
        out["failure_at_50pct"] = [{"t_s": round(r["t"] - decay[0]["t"], 2), "rpm": r["rpm"], "throttle_pct": r["thr"]}
                                   for r in decay[::3]]
    out["wall_s"] = round(time.monotonic() - started, 1)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speedup", type=float, default=10.0)
    ap.add_argument("--out", type=Path, help="write the JSON here too")
    args = ap.parse_args(argv)
    if not in_private_net():
        script = private_net_script()
        log(f"re-running inside {script}")
        os.execve(str(script), [str(script), sys.executable, str(Path(__file__).resolve()),
                                *(argv if argv is not None else sys.argv[1:])],
                  {**os.environ, PRIVATE_NET_MARKER: "1"})
    result = measure(args.speedup)
    text = json.dumps(result, indent=1)
    if args.out is not None:
        args.out.write_text(text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
