"""A replan's mission replaces the one being flown without leaving AUTO and without a gap: the simulated
ArduPlane keeps flying the old mission while the new one uploads and switches when the hand-off sets the
current item (bridge path: Handoff -> MAVLink -> SimVehicle, no ROS)."""
from __future__ import annotations

import pytest
from test_mavlink_mission import make_plan
from test_mavlink_upload import GCS, VEH, Wire

from aclm_planner.mavlink.handoff import Handoff, HandoffConfig
from aclm_planner.mavlink.mission import plan_to_mission

pytestmark = pytest.mark.slow


def _hand_off(plan, vehicle, record):
    """Run one hand-off against ``vehicle``, flying 0.05 s per exchange; ``record`` sees each step."""
    ho, wire, t = Handoff(plan_to_mission(plan), HandoffConfig()), Wire(), vehicle.sim.t_s
    to_v, to_g = ho.start(t), []
    while not ho.finished and t < vehicle.sim.t_s + 120.0:
        for m in wire.carry(to_v, GCS):
            to_g += vehicle.protocol.on_message(m, t)
        to_v = []
        for m in wire.carry(to_g, VEH):
            to_v += ho.on_message(m, t)
        to_g = []
        vehicle.advance(0.05)
        t = vehicle.sim.t_s
        to_v += ho.on_tick(t)
        to_g += vehicle.protocol.on_tick(t)
        record(vehicle)
    return ho.outcome


def test_new_mission_in_auto_replaces_the_flown_one_with_no_gap():
    from aclm_planner.sim.sim_vehicle import SimVehicle
    from aclm_planner.sim.simulator import InitState, Simulator, SimWind

    first, second = make_plan("a", n_vertices=3), make_plan("b", n_vertices=2)
    w0 = first["waypoints"][0]
    sim = Simulator(SimWind(7.0, 290.0), InitState(w0["lat_deg"], w0["lon_deg"], w0["alt_msl_m"] / 0.3048,
                                                     w0["course_deg"], 90.0), engine_fail_at_s=0.0, terrain_ft=0.0)
    vehicle = SimVehicle(sim, lambda msg: None)
    assert _hand_off(first, vehicle, lambda v: None).ok
    vehicle.advance(10.0)
    assert vehicle.auto and vehicle.route is not None
    flown_first = [(w.lat_deg, w.lon_deg) for w in vehicle.route.waypoints]
    seen = []
    result = _hand_off(second, vehicle, lambda v: seen.append(
        (v.auto, None if v.route is None else [(w.lat_deg, w.lon_deg) for w in v.route.waypoints])))
    assert result.ok, result
    assert all(auto for auto, _ in seen), "left AUTO during the replacement"
    assert all(route is not None for _, route in seen), "no mission was flown for a moment"
    routes = [route for _, route in seen]
    switch = next(i for i, r in enumerate(routes) if r != flown_first)
    assert switch > 0 and all(r == flown_first for r in routes[:switch])  # the old one until the switch
    assert all(r == routes[-1] for r in routes[switch:])  # then the new one, at once and for good
    assert len(routes[-1]) != len(flown_first)
