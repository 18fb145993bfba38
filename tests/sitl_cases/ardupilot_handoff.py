"""Engine failure -> detection -> plan -> hand-off -> ArduPlane flies it; prints one JSON line.

Run inside ``private-net``: ``python tests/sitl_cases/ardupilot_handoff.py``. One ArduPlane SITL
boot (``RPM1_TYPE 10``, ``--speedup``, default 5) at :data:`vehicle_graph.KDCA_SE_HOME`, 1.1 km
south-east of KDCA 33's approach fix. The suite as deployed, ``aclm_bringup`` (every node a
process; :class:`suite_process.Suite`: scenario dc, airframe and engine profile
``arduplane_sitl``, the vehicle on SERIAL1, 5762), and a probe node in this process
(:class:`vehicle_graph.Graph`). Steps: wait for the latched ``planner/state`` ready; take off
and climb in AUTO to ``--alt`` m; fail the engine; then record the emergency, the final plan,
the ``handoff/status`` steps, and on the control link (5760) MISSION_CURRENT /
MISSION_ITEM_REACHED until the approach-fix item (the ``NAV_WAYPOINT`` after
``DO_LAND_START``) is reached, the plane is below 5 m, or ``--fly-timeout`` wall s pass.

Times: vehicle clock (``time_boot_ms`` of the control link's newest GLOBAL_POSITION_INT) and
wall clock, both from the failure (see ``ardupilot_vehicle_node.timed_failure``).
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from ardupilot_vehicle_node import gcs_streams, timed_failure  # noqa: E402
from suite_process import Suite  # noqa: E402
from vehicle_graph import KDCA_SE_HOME, Graph  # noqa: E402

from aclm_planner.mavlink.mission import plan_to_mission  # noqa: E402
from aclm_planner.sitl.ardupilot import ArduPlaneSitl, takeoff_to_loiter, wait_ready  # noqa: E402

MAV_CMD_DO_LAND_START = 189


def fly(conn: Any, n_items: int, fix_seq: int, t_fail_vehicle_s: float, timeout_s: float) -> dict:
    """Watch the control link until the approach fix is reached; the mission's progress.

    ArduPilot's MISSION_CURRENT.total leaves out item 0 (home): the handed-off mission is the one
    whose ``total`` is ``n_items - 1``. MISSION_ITEM_REACHED goes through a one-slot deferred
    message: a DO item right after a waypoint overwrites that waypoint's report, so the fix
    counts as reached with the first report of ``seq >= fix_seq``.
    """
    total_new = n_items - 1
    out: dict[str, Any] = {"current": [], "reached": [], "first_new_current": None, "fix_current": None,
                           "fix_reached": None, "end": "timeout", "total_expected": total_new}
    last_t, last_h = None, None
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        m = conn.recv_match(type=["GLOBAL_POSITION_INT", "MISSION_CURRENT", "MISSION_ITEM_REACHED"],
                            blocking=True, timeout=0.5)
        if m is None:
            continue
        kind = m.get_type()
        if kind == "GLOBAL_POSITION_INT":
            last_t, last_h = m.time_boot_ms / 1000.0, m.relative_alt / 1000.0
            if last_h < 5.0:
                out["end"] = "below 5 m"
                break
            continue
        at = {"seq": int(m.seq), "t_s": None if last_t is None else round(last_t - t_fail_vehicle_s, 2),
              "height_m": last_h}
        if kind == "MISSION_CURRENT":
            total = int(getattr(m, "total", 0) or 0)
            if not out["current"] or (out["current"][-1]["seq"], out["current"][-1]["total"]) != (m.seq, total):
                out["current"].append({**at, "total": total})
            if total == total_new:
                out["first_new_current"] = out["first_new_current"] or at
                if int(m.seq) >= fix_seq and out["fix_current"] is None:
                    out["fix_current"] = at
        else:
            out["reached"].append(at)
            if int(m.seq) >= fix_seq and out["first_new_current"] is not None:
                out["fix_reached"] = at
                out["end"] = "approach fix reached"
                break
    out["last_height_m"] = last_h
    return out


def main() -> dict:
    ap = argparse.ArgumentParser()
    ap.add_argument("--speedup", type=float, default=5.0)
    ap.add_argument("--alt", type=float, default=550.0, help="loiter height above home, m")
    ap.add_argument("--fly-timeout", type=float, default=90.0, help="wall s to watch the mission")
    args = ap.parse_args()
    out: dict[str, Any] = {"args": vars(args), "home": KDCA_SE_HOME}
    started = time.monotonic()
    with ArduPlaneSitl(home=KDCA_SE_HOME, speedup=args.speedup, params={"RPM1_TYPE": 10}) as sitl:
        conn = sitl.conn
        suite = Suite(f"tcp:127.0.0.1:{sitl.port_serial1}")
        g = Graph(suite.ns)
        try:
            wait_ready(conn)
            gcs_streams(conn)
            out["planner_ready"] = g.wait(g.planner_ready, 120.0)
            out["planner_state"] = {k: g.planner_state[-1][k] for k in ("lifecycle", "ready", "detail")} \
                if g.planner_state else None
            takeoff_to_loiter(conn, args.alt, timeout_s=240.0)
            failure = timed_failure(conn)
            t_fail_wall = failure.pop("fail_wall_s")
            out["failure"] = failure
            g.wait(lambda: g.emergencies, 20.0)
            em = g.emergencies[0] if g.emergencies else None
            out["emergency"] = None if em is None else {"signal": em["evidence"]["signal"],
                                                        "emergency_id": em["emergency_id"],
                                                        "latency_s": round(em["evidence"]["detected_vehicle_time_s"]
                                                                           - failure["fail_vehicle_time_s"], 3)}
            finals = lambda: [p for p in g.plans if em and p["emergency_id"] == em["emergency_id"]  # noqa: E731
                              and not p["provisional"]]
            g.wait(lambda: finals() or any(s.get("phase") in ("failed", "final") for s in g.plan_status), 60.0)
            g.wait(finals, 5.0)
            out["plan_status"] = [{k: s.get(k) for k in ("phase", "plan_id", "error_name", "error_msg")}
                                  for s in g.plan_status][-6:]
            plan = finals()[0] if finals() else None
            if plan is not None:
                items = plan_to_mission(plan)
                land_start = next(i for i, it in enumerate(items) if it.command == MAV_CMD_DO_LAND_START)
                out["plan"] = {"plan_id": plan["plan_id"], "valid": plan["validity"]["valid"],
                               "site": plan["site"].get("airport_ident"), "runway": plan["site"].get("runway"),
                               "wall_s_after_failure": round(plan["_rx"] - t_fail_wall, 2),
                               "items": len(items), "approach_fix_seq": land_start + 1,
                               "commands_from_land_start": [it.command for it in items[land_start:]]}
                g.wait(lambda: any(h["step"] in ("done", "failed") for h in g.handoff), 60.0)
                out["handoff"] = [{k: h.get(k) for k in ("step", "ok", "result", "detail")} for h in g.handoff
                                  if h["step"] != "uploading"]
                done = [h for h in g.handoff if h["step"] == "done"]
                out["handoff_done_wall_s_after_failure"] = round(done[0]["_rx"] - t_fail_wall, 2) if done else None
                out["mission"] = fly(conn, len(items), land_start + 1, failure["fail_vehicle_time_s"],
                                     args.fly_timeout)
            if out.get("plan") is None or out["mission"]["fix_reached"] is None:
                out["suite_log_tail"] = suite.log_tail()
        finally:
            g.close()
            suite.close()
    out["wall_s"] = round(time.monotonic() - started, 1)
    return out


if __name__ == "__main__":
    print(json.dumps(main(), default=str))
