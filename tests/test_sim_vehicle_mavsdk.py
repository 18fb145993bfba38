"""An independent client reads the simulator as a ground station would: MAVSDK (C++ core) on its link.

The simulated vehicle (SimVehicle + its telemetry streams, as c182_sim_node runs them) plays
ArduPilot or PX4; a MAVSDK ``System`` connected to it reads the position, the airspeed and the
flight mode, and sees the mode change when the vehicle is put into its mission mode, the way
QGroundControl would show them. This checks our telemetry and modes against a MAVLink
implementation we did not write.
"""
from __future__ import annotations

import math
import threading
import time

import pytest

from aclm_planner.mavlink.dialect import Autopilot, auto_mission_mode
from aclm_planner.mavlink.link import local_port, open_link
from aclm_planner.mavlink.vehicle import VehicleLink
from aclm_planner.sim.sim_vehicle import SimVehicle
from aclm_planner.sim.simulator import InitState, Simulator, SimWind
from aclm_planner.sim.telemetry_streams import StreamCommands, TelemetryStreams

mavsdk = pytest.importorskip("mavsdk", minversion="4")
from mavsdk.plugins.telemetry import FlightMode, Telemetry  # noqa: E402

LAT, LON, ALT_FT, KCAS = 38.8478, -76.9822, 7400.0, 100.0


class RunningSim:
    """SimVehicle at real time on udpin:127.0.0.1:<free port>, telemetry sent when due (as the node)."""

    def __init__(self, autopilot: str) -> None:
        self.sim = Simulator(SimWind(7.0, 290.0), InitState(LAT, LON, ALT_FT, 1.5, KCAS), engine_fail_at_s=None)
        self.conn = open_link("udpin:127.0.0.1:0", source_system=1, source_component=1)
        self.port = local_port(self.conn)
        self.link: VehicleLink | None = None
        self.vehicle = SimVehicle(self.sim, lambda m: self.link.send(m) if self.link else None, autopilot=autopilot)
        self.streams = TelemetryStreams(autopilot)
        self.link = VehicleLink(StreamCommands(self.vehicle.protocol, self.streams), self.conn).start()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        last = time.monotonic()
        while not self._stop.wait(0.02):
            now = time.monotonic()
            self.vehicle.advance(now - last)
            last = now
            for name in self.streams.due(now):
                m = self.vehicle.message(name)
                if m is not None and self.link is not None:
                    self.link.send(m)

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        if self.link is not None:
            self.link.stop()


def _wait(read, ok, timeout_s: float = 20.0):
    deadline = time.monotonic() + timeout_s
    value = read()
    while not ok(value) and time.monotonic() < deadline:
        time.sleep(0.1)
        value = read()
    return value


# ArduPlane's GUIDED (the simulated vehicle's start) has no MAVSDK name: its idle mode is not checked
@pytest.mark.parametrize("autopilot, idle_mode", [("ardupilot", None), ("px4", FlightMode.HOLD)])
def test_mavsdk_reads_position_airspeed_and_mode_of_the_simulated_vehicle(autopilot, idle_mode):
    sim = RunningSim(autopilot)
    sdk = mavsdk.Mavsdk(mavsdk.Configuration.create_with_component_type(mavsdk.ComponentType.GROUND_STATION))
    try:
        assert sdk.add_any_connection(f"udpout://127.0.0.1:{sim.port}") == mavsdk.ConnectionResult.SUCCESS
        system = sdk.first_autopilot(20.0)
        assert system is not None, "MAVSDK found no autopilot on the simulator's link"
        tel = Telemetry(system)
        pos = _wait(tel.position, lambda p: math.isfinite(p.latitude_deg))
        st = sim.sim.state()
        assert pos.latitude_deg == pytest.approx(st.lat_deg, abs=0.01)
        assert pos.longitude_deg == pytest.approx(st.lon_deg, abs=0.01)
        assert pos.absolute_altitude_m == pytest.approx(ALT_FT * 0.3048, abs=60.0)
        fw = _wait(tel.fixedwing_metrics, lambda f: f.airspeed_m_s > 1.0)
        assert fw.airspeed_m_s == pytest.approx(KCAS * 0.514444, rel=0.08)  # VFR_HUD airspeed (calibrated)
        if idle_mode is not None:  # PX4 at rest: AUTO.LOITER, which MAVSDK calls HOLD
            assert _wait(tel.flight_mode, lambda m: m == idle_mode) == idle_mode
        # the vehicle is put into the mode that flies the mission (as the hand-off's last step does)
        mode = auto_mission_mode(Autopilot(autopilot))
        sim.vehicle.protocol.on_message(_set_mode(mode, sim.vehicle.protocol), 0.0)
        after = _wait(tel.flight_mode, lambda m: m == FlightMode.MISSION)
        assert after == FlightMode.MISSION
    finally:
        sdk.destroy()
        sim.stop()


def _set_mode(custom_mode: int, protocol):
    from aclm_planner.mavlink.protocol import MAVLINK

    msg = MAVLINK.MAVLink_set_mode_message(protocol.system_id, MAVLINK.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, custom_mode)
    msg._header = MAVLINK.MAVLink_header(msg.id, srcSystem=255, srcComponent=190)
    return msg
