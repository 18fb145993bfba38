"""PX4 SITL (SIH airplane) against our hand-off; run inside private-net; prints one JSON line.

Measured, in one PX4 run (instance ``ACLM_PX4_INSTANCE``, default 4, home at DCA runway 33):

- ``heartbeat``: autopilot, type, system id, custom_mode and our decoding of it;
- ``interval``: SET_MESSAGE_INTERVAL(GLOBAL_POSITION_INT, 2 Hz) ACK and the rate counted over 5 s
  (PX4 streams it at 50 Hz on this link before);
- ``refused``: ``handoff_plan`` of a plan whose final descends at 5.7 deg, PX4 config with
  FW_LND_ANG raising disabled: result, FW_LND_ANG afterwards, the MISSION_CURRENT seen;
- ``identical_again``: the same plan, FW_LND_ANG now raised: PX4 does not re-check a mission
  identical to the one it holds, so its earlier refusal stands (measured);
- ``raised``: after MISSION_CLEAR_ALL and FW_LND_ANG back to 5, the same plan with the PX4
  config as it is: result, progress of CHECK_PARAMS and FEASIBILITY, FW_LND_ANG afterwards,
  MISSION_CURRENT and heartbeat mode afterwards;
- ``mavsdk``: MAVSDK (second client, on PX4's onboard/API link) position and flight mode, before
  and after the hand-off.

The SIH airplane is not armed or flown (it cannot sustain flight, PX4 issue 27344), so items
are never reached: MISSION_CURRENT.seq cannot advance here.
"""
from __future__ import annotations

import json
import math
import os
import sys
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/: make_plan

from test_mavlink_mission import THRESHOLD, make_plan  # noqa: E402

from aclm_planner.mavlink.dialect import Autopilot, autopilot_from_heartbeat, mode_name  # noqa: E402
from aclm_planner.mavlink.feasibility import FW_LND_ANG  # noqa: E402
from aclm_planner.mavlink.handoff import HandoffConfig  # noqa: E402
from aclm_planner.mavlink.heartbeat import gcs_heartbeat  # noqa: E402
from aclm_planner.mavlink.link import handoff_plan, open_link, run_exchange  # noqa: E402
from aclm_planner.mavlink.params import ParamRead, ParamSet  # noqa: E402
from aclm_planner.mavlink.protocol import MAVLINK as M  # noqa: E402
from aclm_planner.mavlink.upload import MissionClear  # noqa: E402
from aclm_planner.sitl.px4 import Px4Sitl  # noqa: E402

INSTANCE = int(os.environ.get("ACLM_PX4_INSTANCE", "4"))
FINAL_SLOPE_DEG = 5.7  # an engine-out C182 at best glide
FIX_DIST_M = 1852.0


def plan_with_final(slope_deg: float) -> dict:
    plan = make_plan()
    alt = plan["site"]["threshold"]["alt_msl_m"] + FIX_DIST_M * math.tan(math.radians(slope_deg))
    for wp in plan["waypoints"]:
        if wp["kind"] == "approach_fix":
            wp["alt_msl_m"] = alt
    plan["site"]["approach_fix"]["alt_msl_m"] = alt
    return plan


def recv(conn, kind: str, sysid: int, timeout_s: float, cond=None):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        m = conn.recv_match(type=kind, blocking=True, timeout=0.2)
        if m is not None and m.get_srcSystem() == sysid and (cond is None or cond(m)):
            return m
    return None


def count(conn, kind: str, sysid: int, duration_s: float) -> int:
    n, end = 0, time.monotonic() + duration_s
    while time.monotonic() < end:
        m = conn.recv_match(type=kind, blocking=True, timeout=0.2)
        n += m is not None and m.get_srcSystem() == sysid
    return n


def mission_current(conn, sysid: int) -> dict | None:
    m = recv(conn, "MISSION_CURRENT", sysid, 3.0)
    return None if m is None else {"seq": m.seq, "total": m.total, "mission_state": m.mission_state,
                                   "mission_mode": m.mission_mode}


def read_param(conn, sysid: int, name: str) -> float | None:
    ex = run_exchange(conn, ParamRead(sysid, 1, name), target_system=sysid)
    return ex.value if isinstance(ex, ParamRead) else None


def vehicle_mode(conn, sysid: int) -> str | None:
    m = recv(conn, "HEARTBEAT", sysid, 3.0, lambda h: h.type != M.MAV_TYPE_GCS)
    return None if m is None else mode_name(Autopilot.PX4, m.custom_mode)


def handoff(conn, sysid: int, plan: dict, **overrides) -> dict:
    progress: list[dict] = []
    config = HandoffConfig.for_autopilot(Autopilot.PX4, target_system=sysid, target_component=1, **overrides)
    r = handoff_plan(conn, plan, config, on_progress=lambda p: progress.append(
        {"step": p.step.value, "ok": p.ok, "result": p.result, "detail": p.detail}))
    return {"ok": r.ok, "step": r.step.value, "result": r.result, "failed_at": r.failed_at and r.failed_at.value,
            "detail": r.detail, "vehicle_mission": r.vehicle_mission, "items_total": r.items_total,
            "warnings": r.warnings, "progress": [p for p in progress if p["step"] != "uploading"]}


class MavsdkClient:
    """MAVSDK as a second ground client on PX4's onboard/API link."""

    def __init__(self, url: str) -> None:
        import mavsdk
        from mavsdk.plugins.telemetry import Telemetry

        self.sdk = mavsdk.Mavsdk(mavsdk.Configuration.create_with_component_type(
            mavsdk.ComponentType.GROUND_STATION))
        self.connection = str(self.sdk.add_any_connection(url))
        system = self.sdk.first_autopilot(20.0)
        self.telemetry = Telemetry(system) if system is not None else None

    def read(self) -> dict:
        if self.telemetry is None:
            return {"connection": self.connection, "system": None}
        deadline, pos = time.monotonic() + 15.0, None
        while time.monotonic() < deadline:  # position is NaN until the first GLOBAL_POSITION_INT
            pos = self.telemetry.position()
            if math.isfinite(pos.latitude_deg):
                break
            time.sleep(0.2)
        mode = self.telemetry.flight_mode()
        return {"connection": self.connection, "lat_deg": pos.latitude_deg, "lon_deg": pos.longitude_deg,
                "alt_m": pos.absolute_altitude_m, "flight_mode": getattr(mode, "name", str(mode))}

    def close(self) -> None:
        self.telemetry = None
        self.sdk.destroy()


def main() -> dict:
    out: dict = {"instance": INSTANCE}
    with Px4Sitl(instance=INSTANCE, home=THRESHOLD) as px4:
        conn = open_link(px4.gcs_url)
        stop = threading.Event()
        try:
            hb = recv(conn, "HEARTBEAT", INSTANCE + 1, 60.0)
            if hb is None:
                out["error"] = "no heartbeat"
                out["log_tail"] = px4.log_text()[-2000:]
                return out
            sysid = hb.get_srcSystem()

            def beat() -> None:  # PX4 drops a GCS it has not heard for a while
                while not stop.wait(0.5):
                    conn.mav.send(gcs_heartbeat())

            threading.Thread(target=beat, daemon=True).start()
            out["heartbeat"] = {"autopilot": hb.autopilot, "dialect": autopilot_from_heartbeat(hb).value,
                                "type": hb.type, "sysid": sysid, "compid": hb.get_srcComponent(),
                                "custom_mode": hb.custom_mode, "mode": mode_name(Autopilot.PX4, hb.custom_mode)}
            out["gpi_hz_default"] = count(conn, "GLOBAL_POSITION_INT", sysid, 2.0) / 2.0
            conn.mav.send(M.MAVLink_command_long_message(sysid, 1, M.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                                         M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 500000, 0, 0, 0, 0, 0))
            ack = recv(conn, "COMMAND_ACK", sysid, 3.0, lambda a: a.command == M.MAV_CMD_SET_MESSAGE_INTERVAL)
            # 2 Hz against the ~10 Hz default: a change a loaded machine cannot blur; counted over 5 s
            out["interval"] = {"ack": None if ack is None else int(ack.result), "requested_hz": 2.0,
                               "measured_hz": count(conn, "GLOBAL_POSITION_INT", sysid, 5.0) / 5.0}
            sdk = MavsdkClient(px4.api_url)
            try:
                out["mavsdk_before"] = sdk.read()
                plan = plan_with_final(FINAL_SLOPE_DEG)
                out["fw_lnd_ang_initial"] = read_param(conn, sysid, FW_LND_ANG)
                out["refused"] = handoff(conn, sysid, plan, raise_landing_angle=False)
                out["refused"]["fw_lnd_ang_after"] = read_param(conn, sysid, FW_LND_ANG)
                out["refused"]["mission_current"] = mission_current(conn, sysid)
                # the same mission again, FW_LND_ANG raised: PX4 re-checks only a changed mission
                out["identical_again"] = handoff(conn, sysid, plan)
                out["identical_again"]["mission_current"] = mission_current(conn, sysid)
                clear = run_exchange(conn, MissionClear(sysid, 1), target_system=sysid)
                out["cleared"] = {"ok": clear.ok, "result": clear.result}
                run_exchange(conn, ParamSet(sysid, 1, FW_LND_ANG, 5.0), target_system=sysid)
                out["raised"] = handoff(conn, sysid, plan)
                out["raised"]["fw_lnd_ang_after"] = read_param(conn, sysid, FW_LND_ANG)
                out["raised"]["mission_current"] = mission_current(conn, sysid)
                out["raised"]["heartbeat_mode"] = vehicle_mode(conn, sysid)
                out["mavsdk_after"] = sdk.read()
            finally:
                sdk.close()
        finally:
            stop.set()
            conn.close()
            out["log_tail"] = px4.log_text()[-2500:]
    return out


if __name__ == "__main__":
    print(json.dumps(main()))
