#!/usr/bin/env python3
"""Engine failures on ArduPlane SITL: detection latency and failure-to-new-mission time.

Runs itself inside ``<shared>/ardupilot/private-net``. One ACLM suite for the whole run, as
``aclm_bringup`` starts it (scenario dc, airframe and engine profile ``arduplane_sitl``, the
vehicle on SERIAL1; ``tests/sitl_cases/suite_process.py``) with a probe node in this process
(``tests/sitl_cases/vehicle_graph.py``), and one fresh SITL boot per case on the same ports, at
``vehicle_graph.KDCA_SE_HOME``. ``mavlink_bridge_node`` and ``planner_node`` are restarted
(SIGINT by pid; bringup respawns them) before each boot: the bridge's link does not reopen after
the SITL closes the TCP socket (pymavlink's ``mavtcp`` without ``autoreconnect`` reports EOF by
returning no bytes, not by raising, so ``AutopilotLink`` never sees the error it reopens on), and
a new bridge hands off the planner's latched ``plan`` of the previous case to the new SITL at
once (measured: 35 items, AUTO, 0.8 s after the link opened, on the ground); a new planner has
no latched plan. The failure waits for the new planner's ``ready``. Case ``i`` (seeded): signal
``rpm`` (``RPM1_TYPE 10``) for even ``i``, ``energy`` (no RPM sensor, ``SIM_ESC_TELEM 0``) for
odd; phase, drawn in turn:

- ``climb``: during the climb in the AUTO loiter (radius 150 m), at a height drawn in 480..580 m;
- ``turn``: in the loiter at 600 m, after a delay drawn in 0..20 simulated s;
- ``takeoff``: straight climb-out of NAV_TAKEOFF, at a height drawn in 30..90 m (too low to
  reach a runway: detection only, the planner's refusal is recorded).

Per case: detection latency (vehicle clock: detection - the failure's time_boot_ms, +-0.05 s)
and the time from the failure until MISSION_CURRENT on the control link reports the handed-off
mission (its ``total``, which leaves out home: items - 1), vehicle and wall seconds. Writes
``--out`` JSON; prints progress. Usage:
``python scripts/bench_arduplane_engine_out.py --cases 20 --out FILE.json``.
"""
from __future__ import annotations

import argparse
import json
import os
import random
import sys
import time
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests" / "sitl_cases"))

from ardupilot_vehicle_node import gcs_streams, timed_failure  # noqa: E402
from suite_process import Suite  # noqa: E402
from vehicle_graph import KDCA_SE_HOME, Graph  # noqa: E402

from aclm_planner.mavlink.mission import plan_to_mission  # noqa: E402
from aclm_planner.sitl.ardupilot import ArduPlaneSitl, takeoff_to_loiter, wait_message, wait_ready  # noqa: E402
from aclm_planner.sitl.private_net import PRIVATE_NET_MARKER, in_private_net, private_net_script  # noqa: E402

PHASES = ("climb", "turn", "takeoff")
TOP_M = 600.0
#: the heights where offline ``aclm-plan`` finds KDCA 33 from home start near 1600 ft (490 m)
CLIMB_M = (480.0, 580.0)


def log(text: str) -> None:
    print(f"[bench {time.strftime('%H:%M:%S')}] {text}", file=sys.stderr, flush=True)


def draw(i: int, rng: random.Random) -> dict:
    phase = PHASES[i // 2 % len(PHASES)]
    at = {"climb": rng.uniform(*CLIMB_M), "turn": rng.uniform(0.0, 20.0), "takeoff": rng.uniform(30.0, 90.0)}[phase]
    signal = "rpm" if i % 2 == 0 else "energy"
    return {"case": f"c{i:02d}-{signal}-{phase}", "signal": signal,
            "phase": phase, "at": round(at, 1)}


def reach_phase(conn: Any, case: dict) -> None:
    """Fly to the case's failure point (blocking on the control link)."""
    if case["phase"] == "turn":
        takeoff_to_loiter(conn, TOP_M, timeout_s=240.0)
        t0 = wait_message(conn, "GLOBAL_POSITION_INT", timeout_s=5.0).time_boot_ms
        wait_message(conn, "GLOBAL_POSITION_INT", timeout_s=60.0,
                     condition=lambda m: m.time_boot_ms - t0 >= case["at"] * 1000.0)
    else:
        takeoff_to_loiter(conn, case["at"], timeout_s=240.0)  # returns as the height is reached


def run_case(g: Graph, suite: Suite, case: dict, speedup: float, watch_s: float) -> dict:
    n_ready = len(g.planner_state)
    suite.restart_node("planner_node")
    suite.restart_node("mavlink_bridge_node")
    params = {"RPM1_TYPE": 10} if case["signal"] == "rpm" else {"SIM_ESC_TELEM": 0}
    n_em, n_plans, n_ho = len(g.emergencies), len(g.plans), len(g.handoff)
    with ArduPlaneSitl(home=KDCA_SE_HOME, speedup=speedup, params=params) as sitl:
        conn = sitl.conn
        wait_ready(conn)
        gcs_streams(conn)
        reach_phase(conn, case)
        if not g.wait(lambda: any(s.get("ready") for s in g.planner_state[n_ready:]), 120.0):
            return {**case, "error": f"planner not ready again: {g.planner_state[-1:]}"[:300]}
        h = wait_message(conn, "GLOBAL_POSITION_INT", timeout_s=5.0).relative_alt / 1000.0
        fail = timed_failure(conn)
        out: dict[str, Any] = {**case, "height_m": round(h, 1), "fail_vehicle_time_s": fail["fail_vehicle_time_s"]}
        g.wait(lambda: len(g.emergencies) > n_em, 20.0)
        em = g.emergencies[n_em] if len(g.emergencies) > n_em else None
        if em is None:
            out["error"] = "no emergency within 20 wall s"
            return out
        ev = em["evidence"]
        out.update(detected_signal=ev["signal"],
                   latency_s=round(ev["detected_vehicle_time_s"] - fail["fail_vehicle_time_s"], 3))
        finals = lambda: [p for p in g.plans[n_plans:] if p["emergency_id"] == em["emergency_id"]  # noqa: E731
                          and not p["provisional"]]
        mine = lambda: [s for s in g.plan_status if s.get("emergency_id") == em["emergency_id"]]  # noqa: E731
        g.wait(lambda: finals() or any(s.get("phase") == "failed" for s in mine()), 30.0)
        if not finals():
            st = mine()[-1] if mine() else {"error_name": "no plan/status", "error_msg": "for this emergency"}
            out["handoff_error"] = f"no final plan: {st.get('error_name')} {st.get('error_msg')}"[:300]
            return out
        items = plan_to_mission(finals()[0])
        deadline = time.monotonic() + watch_s
        last_t = None
        while time.monotonic() < deadline:
            m = conn.recv_match(type=["GLOBAL_POSITION_INT", "MISSION_CURRENT"], blocking=True, timeout=0.5)
            if m is None:
                continue
            if m.get_type() == "GLOBAL_POSITION_INT":
                last_t = m.time_boot_ms / 1000.0
            # ArduPilot's MISSION_CURRENT.total leaves out item 0 (home)
            elif int(getattr(m, "total", 0) or 0) == len(items) - 1 and last_t is not None:
                out["mission_current_s"] = round(last_t - fail["fail_vehicle_time_s"], 2)
                out["mission_current_wall_s"] = round(time.monotonic() - fail["fail_wall_s"], 2)
                break
        else:
            steps = [f"{x['step']}:{x['result']}" for x in g.handoff[n_ho:]]
            out["handoff_error"] = f"no MISSION_CURRENT of the {len(items)}-item mission; hand-off {steps}"[:300]
        return out


def pct(values: list[float], q: float) -> float | None:
    if not values:
        return None
    s = sorted(values)
    return round(s[min(len(s) - 1, max(0, int(round(q * (len(s) - 1)))))], 3)


def summary(rows: list[dict]) -> dict:
    out: dict[str, Any] = {}
    for sig in ("rpm", "energy"):
        mine = [r for r in rows if r["signal"] == sig]
        lat = [r["latency_s"] for r in mine if "latency_s" in r]
        mc = [r["mission_current_s"] for r in mine if "mission_current_s" in r]
        mcw = [r["mission_current_wall_s"] for r in mine if "mission_current_wall_s" in r]
        out[sig] = {"cases": len(mine), "detected": len(lat),
                    "latency_s": {"median": pct(lat, 0.5), "p95": pct(lat, 0.95), "max": max(lat, default=None)},
                    "wrong_signal": [r["case"] for r in mine if r.get("detected_signal") not in (None, sig)],
                    "not_detected": [r["case"] for r in mine if "latency_s" not in r],
                    "mission_current_s": {"n": len(mc), "median": pct(mc, 0.5), "p95": pct(mc, 0.95)},
                    "mission_current_wall_s": {"median": pct(mcw, 0.5), "p95": pct(mcw, 0.95)},
                    "no_handoff": {r["case"]: r.get("handoff_error", r.get("error")) for r in mine
                                   if "mission_current_s" not in r}}
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--speedup", type=float, default=5.0)
    ap.add_argument("--watch", type=float, default=30.0, help="wall s to wait for the new MISSION_CURRENT")
    ap.add_argument("--out", type=Path,
                    default=REPO / "docs" / "benchmarks" / "vehicle" / "arduplane_sitl_results.json")
    args = ap.parse_args(argv)
    if not in_private_net():
        script = private_net_script()
        os.execve(str(script), [str(script), sys.executable, str(Path(__file__).resolve()),
                                *(argv if argv is not None else sys.argv[1:])], {**os.environ, PRIVATE_NET_MARKER: "1"})
    rng = random.Random(args.seed)
    cases = [draw(i, rng) for i in range(args.cases)]
    started = time.monotonic()
    suite = Suite("tcp:127.0.0.1:5762", extra=["--max-restarts", str(args.cases + 5)])
    g = Graph(suite.ns)
    rows: list[dict] = []
    try:
        if not g.wait(g.planner_ready, 180.0):
            log(f"planner not ready: {g.planner_state[-1:]}\n{suite.log_tail()}")
        for i, case in enumerate(cases):
            t0 = time.monotonic()
            try:
                row = run_case(g, suite, case, args.speedup, args.watch)
            except Exception as exc:  # noqa: BLE001 - one case's harness failure is a result, not the end
                row = {**case, "error": f"{type(exc).__name__}: {exc}"[:300]}
            row["case_wall_s"] = round(time.monotonic() - t0, 1)
            rows.append(row)
            log(f"{i + 1}/{len(cases)} {json.dumps(row)}")
            args.out.write_text(json.dumps({"meta": {**vars(args), "out": str(args.out)}, "summary": summary(rows),
                                            "cases": rows}, indent=1) + "\n")
    finally:
        g.close()
        suite.close()
    log(f"{len(rows)} cases in {time.monotonic() - started:.0f} s wall: {json.dumps(summary(rows))}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
