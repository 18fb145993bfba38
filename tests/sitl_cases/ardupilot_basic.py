"""Boot ArduPlane SITL, identify the autopilot, request stream rates; print one JSON line.

Run inside ``private-net`` (``python tests/sitl_cases/ardupilot_basic.py``). Speedup 1, so
wall-clock rates equal the autopilot's simulated-time rates. Two clients as in ACLM's use:
the harness's control link on SERIAL0 (5760) and the "vehicle link" on SERIAL1 (5762).

Measured, in this order:

1. HEARTBEAT of the autopilot (sysid 1, compid 1) on both links: autopilot, type;
2. default rates of the requested messages on both links over ``WINDOW_S``;
3. SET_MESSAGE_INTERVAL on SERIAL1 for :data:`REQUESTED_HZ`: the COMMAND_ACK result of each,
   then the rates on both links (does a request on one channel change the other?);
4. REQUEST_DATA_STREAM on SERIAL0 (MAV_DATA_STREAM_EXTRA1 = ATTITUDE, at 5 Hz; it has no ACK),
   then the ATTITUDE rate on both links.
"""
from __future__ import annotations

import json
import sys
import threading
import time

from aclm_planner.mavlink.protocol import MAVLINK
from aclm_planner.sitl.ardupilot import (
    ArduPlaneSitl,
    connect,
    message_rates_hz,
    set_message_interval,
    wait_message,
)

HOME = (38.8512, -77.0402, 5.0, 0.0)
#: message -> requested rate, Hz (what ACLM's vehicle link asks for)
REQUESTED_HZ = {"GLOBAL_POSITION_INT": 10.0, "ATTITUDE": 10.0, "VFR_HUD": 10.0, "WIND": 4.0, "RPM": 10.0}
#: rate measurement window, wall seconds (= simulated seconds at speedup 1)
WINDOW_S = 5.0
DATA_STREAM_HZ = 5


def _rates_both(conn0, conn1) -> tuple[dict[str, float], dict[str, float]]:
    """Rates of the REQUESTED_HZ messages on both links over the same window."""
    out: dict[str, dict[str, float]] = {}
    worker = threading.Thread(target=lambda: out.__setitem__("s1", message_rates_hz(conn1, WINDOW_S)))
    worker.start()
    out["s0"] = message_rates_hz(conn0, WINDOW_S)
    worker.join()
    pick = {name: 0.0 for name in REQUESTED_HZ}
    return ({**pick, **{k: v for k, v in out["s0"].items() if k in pick}},
            {**pick, **{k: v for k, v in out["s1"].items() if k in pick}})


def main() -> int:
    started = time.monotonic()
    with ArduPlaneSitl(home=HOME, speedup=1, params={"RPM1_TYPE": 10}) as sitl:
        conn0 = sitl.conn
        conn1 = connect(sitl.port_serial1)
        is_autopilot = lambda m: m.get_srcSystem() == 1 and m.get_srcComponent() == 1  # noqa: E731
        hb0 = wait_message(conn0, "HEARTBEAT", timeout_s=20.0, condition=is_autopilot)
        hb1 = wait_message(conn1, "HEARTBEAT", timeout_s=20.0, condition=is_autopilot)
        # streams start after boot: wait until position comes on both links
        for conn in (conn0, conn1):
            wait_message(conn, "GLOBAL_POSITION_INT", timeout_s=30.0)
        default0, default1 = _rates_both(conn0, conn1)
        acks = {name: set_message_interval(conn1, getattr(MAVLINK, f"MAVLINK_MSG_ID_{name}"), hz)
                for name, hz in REQUESTED_HZ.items()}
        after0, after1 = _rates_both(conn0, conn1)
        conn0.mav.request_data_stream_send(1, 1, MAVLINK.MAV_DATA_STREAM_EXTRA1, DATA_STREAM_HZ, 1)
        stream0, stream1 = _rates_both(conn0, conn1)
        conn1.close()
        result = {
            "heartbeat": {"autopilot": int(hb0.autopilot), "type": int(hb0.type),
                          "autopilot_serial1": int(hb1.autopilot), "mavlink_version": int(hb0.mavlink_version),
                          "wire_protocol": 2 if hb0.get_msgbuf()[0] == 0xFD else 1},
            "requested_hz": REQUESTED_HZ,
            "default_hz": {"serial0": default0, "serial1": default1},
            "set_message_interval_ack": acks,
            "after_interval_hz": {"serial0": after0, "serial1": after1},
            "request_data_stream": {"stream": "EXTRA1", "hz": DATA_STREAM_HZ,
                                    "attitude_hz_serial0": stream0["ATTITUDE"],
                                    "attitude_hz_serial1": stream1["ATTITUDE"]},
            "window_s": WINDOW_S,
            "wall_s": round(time.monotonic() - started, 1),
        }
    print(json.dumps(result, sort_keys=True))
    return 0


if __name__ == "__main__":
    sys.exit(main())
