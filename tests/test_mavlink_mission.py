"""Plan -> mission conversion and QGC WPL 110 files (no sockets)."""
from __future__ import annotations

import math
import time

import numpy as np
import pytest

from aclm_msgs_json import make
from aclm_msgs_json.error_codes import PlanErrorCode
from aclm_planner.mavlink.mission import (
    FIRST_FLOWN_SEQ,
    MAV_CMD_DO_CHANGE_SPEED,
    MAV_CMD_DO_LAND_START,
    MAV_CMD_NAV_LAND,
    MAV_CMD_NAV_WAYPOINT,
    MAV_FRAME_GLOBAL_INT,
    PlanNotUploadable,
    plan_to_mission,
)
from aclm_planner.mavlink.wpl import read_wpl, wpl_text, write_wpl

THRESHOLD = (38.8498, -77.0322, 4.0)  # DCA runway 33 threshold, metres MSL
HEADING_DEG = 323.0


def _offset(lat: float, lon: float, course_deg: float, dist_m: float) -> tuple[float, float]:
    r = 6371008.8
    dn = dist_m * math.cos(math.radians(course_deg))
    de = dist_m * math.sin(math.radians(course_deg))
    return lat + math.degrees(dn / r), lon + math.degrees(de / (r * math.cos(math.radians(lat))))


def make_plan(plan_id: str = "p1", *, valid: bool = True, provisional: bool = False,
              n_vertices: int = 3, airspeed_mps: float | None = 36.0) -> dict:
    """A small validated landing plan to DCA 33: start, vertices, approach fix, threshold."""
    lat_t, lon_t, alt_t = THRESHOLD
    back = (HEADING_DEG + 180.0) % 360.0
    fix = _offset(lat_t, lon_t, back, 1852.0)
    wps = []
    pts = [_offset(fix[0], fix[1], back + 30.0 * (k % 2), 1500.0 * (n_vertices + 1 - k))
           for k in range(n_vertices + 1)]
    for k, (lat, lon) in enumerate(pts):
        wp = {"lat_deg": lat, "lon_deg": lon, "alt_msl_m": 900.0 - 150.0 * k,
              "course_deg": HEADING_DEG, "time_s": 30.0 * k, "kind": "start" if k == 0 else "vertex"}
        if airspeed_mps is not None:
            wp["airspeed_mps"] = airspeed_mps + (2.0 if k >= 2 else 0.0)
        wps.append(wp)
    wps.append({"lat_deg": fix[0], "lon_deg": fix[1], "alt_msl_m": 101.0, "course_deg": HEADING_DEG,
                "time_s": 300.0, "kind": "approach_fix"})
    wps.append({"lat_deg": lat_t, "lon_deg": lon_t, "alt_msl_m": alt_t, "course_deg": HEADING_DEG,
                "time_s": 360.0, "kind": "threshold"})
    pos = {"lat_deg": lat_t, "lon_deg": lon_t, "alt_msl_m": alt_t}
    checks = [{"name": "no_climb", "passed": True, "detail": "ok"},
              {"name": "nofly", "passed": valid, "detail": "clear" if valid else "enters P-56A"}]
    return make("landing_plan", plan_id=plan_id, stamp_s=time.time(), provisional=provisional,
                outcome="best_site", method="search",
                site={"airport_ident": "KDCA", "runway": "33", "threshold": pos, "heading_deg": HEADING_DEG,
                      "approach_fix": {"lat_deg": fix[0], "lon_deg": fix[1], "alt_msl_m": 101.0}},
                waypoints=wps, risk={"sigma_a_s": 1.0, "sigma_g_s": 2.0, "sigma_t_s": 1.5},
                validity={"valid": valid, "checks": checks}, planning_time_s=0.5)


def test_plan_to_mission__layout():
    plan = make_plan()
    items = plan_to_mission(plan)
    cmds = [it.command for it in items]
    assert [it.seq for it in items] == list(range(len(items)))
    assert cmds[0] == MAV_CMD_NAV_WAYPOINT  # home placeholder for ArduPilot
    assert cmds[1] == MAV_CMD_DO_CHANGE_SPEED and items[1].param2 == pytest.approx(36.0)
    assert cmds[-1] == MAV_CMD_NAV_LAND
    assert cmds.count(MAV_CMD_DO_LAND_START) == 1
    i_ls = cmds.index(MAV_CMD_DO_LAND_START)
    assert cmds[i_ls + 1] == MAV_CMD_NAV_WAYPOINT  # the approach fix follows DO_LAND_START
    fix = plan["site"]["approach_fix"]
    assert items[i_ls + 1].x == round(fix["lat_deg"] * 1e7) and items[i_ls + 1].z == 101.0
    assert cmds.count(MAV_CMD_DO_CHANGE_SPEED) == 2  # 36 then 38 m/s
    assert items[FIRST_FLOWN_SEQ].seq == 1


def test_plan_to_mission__positions_frame_and_altitudes():
    plan = make_plan()
    items = plan_to_mission(plan)
    nav = [it for it in items if it.command in (MAV_CMD_NAV_WAYPOINT, MAV_CMD_NAV_LAND)]
    assert all(it.frame == MAV_FRAME_GLOBAL_INT for it in nav)
    # every path waypoint after the start appears once, threshold replaced by NAV_LAND
    expected = plan["waypoints"]
    assert len(nav) == len(expected)
    for it, wp in zip(nav, expected):
        assert it.x == round(wp["lat_deg"] * 1e7) and it.y == round(wp["lon_deg"] * 1e7)
        assert it.z == pytest.approx(wp["alt_msl_m"])  # metres MSL, unchanged
    land = items[-1]
    assert (land.lat_deg, land.lon_deg, land.z) == pytest.approx(THRESHOLD)
    assert land.param4 == pytest.approx(HEADING_DEG)


def test_plan_to_mission__no_airspeed_no_speed_item():
    items = plan_to_mission(make_plan(airspeed_mps=None))
    assert MAV_CMD_DO_CHANGE_SPEED not in [it.command for it in items]


def test_plan_to_mission__invalid_plan_is_never_converted():
    with pytest.raises(PlanNotUploadable) as info:
        plan_to_mission(make_plan(valid=False))
    assert info.value.error_code == PlanErrorCode.PLAN_INVALID_NOT_UPLOADED
    assert "enters P-56A" in str(info.value)


def test_wpl__round_trip(tmp_path):
    items = plan_to_mission(make_plan())
    path = write_wpl(items, tmp_path / "sub" / "mission.waypoints")
    text = path.read_text()
    assert text.splitlines()[0] == "QGC WPL 110"
    first = text.splitlines()[1].split("\t")
    assert len(first) == 12 and first[2] == "0"  # float frame MAV_FRAME_GLOBAL in the file
    assert read_wpl(path) == items


def test_wpl__readable_by_pymavlink(tmp_path):
    from pymavlink import mavwp

    items = plan_to_mission(make_plan())
    path = tmp_path / "m.txt"
    path.write_text(wpl_text(items))
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(path)) == len(items)
    for k, it in enumerate(items):
        w = loader.wp(k)
        assert (w.command, w.seq) == (it.command, it.seq)
        assert w.x == pytest.approx(it.lat_deg, abs=1e-7) and w.z == pytest.approx(it.z)


@pytest.mark.parametrize("bad", ["QGC WPL 100\n", "QGC WPL 110\n0\t1\t0\n", "QGC WPL 110\n0 1 0 16 a 0 0 0 1 2 3 1\n"])
def test_wpl__malformed_file_raises_value_error(tmp_path, bad):
    path = tmp_path / "bad.txt"
    path.write_text(bad)
    with pytest.raises(ValueError):
        read_wpl(path)


def _arc_plan() -> tuple[dict, object, object]:
    """A plan from PathBuilder: straight, 180 deg right turn, straight, 60 deg left turn, final."""
    from aclm_airspace.frames import LocalFrame
    from aclm_planner.paths import PathBuilder
    from aclm_planner.planning.result import path_waypoints

    frame = LocalFrame(38.80, -77.05)
    b = PathBuilder(0.0, 0.0, 0.0, 6000.0).straight(2000.0, 5.5, 90.0).arc(3000.0, 180.0, 5.7, 90.0)
    b.straight(3000.0, 5.5, 90.0).arc(3000.0, -60.0, 5.7, 90.0).mark_approach()
    b.straight(6076.0, 5.6, 92.0, "final")
    path = b.build("search")
    wps = path_waypoints(path, frame, lambda c, v: np.asarray(v, dtype=float))
    plan = make_plan()
    thr = {"lat_deg": wps[-1]["lat_deg"], "lon_deg": wps[-1]["lon_deg"], "alt_msl_m": wps[-1]["alt_msl_m"]}
    plan = dict(plan, waypoints=wps, site=dict(plan["site"], threshold=thr, heading_deg=wps[-1]["course_deg"]))
    return plan, path, frame


def test_plan_to_mission__arc_samples_become_fly_by_vertices_on_the_planned_arcs():
    plan, path, frame = _arc_plan()
    raw = plan_to_mission(plan, fly_by=False)
    items = plan_to_mission(plan)
    nav = [it for it in items if it.command == MAV_CMD_NAV_WAYPOINT]
    # start + 2 vertices (180 deg in two 90 deg pieces) + 1 vertex (60 deg) + approach fix
    assert len(nav) == 5 and len(items) < len(raw) - 10
    e, n = frame.to_local(np.array([it.lat_deg for it in nav]), np.array([it.lon_deg for it in nav]))
    x, y = np.asarray(e) / 0.3048, np.asarray(n) / 0.3048
    # tangent intersections of the first 90 deg piece: R tan 45 = R ahead of the arc start on 000
    arc1 = path.segments[1]
    assert (x[1], y[1]) == pytest.approx((arc1.x0_ft, arc1.y0_ft + 3000.0), abs=1.0)
    # ... and of the second piece, R to the east and R past the first one
    assert (x[2], y[2]) == pytest.approx((arc1.x0_ft + 6000.0, arc1.y0_ft + 3000.0), abs=1.0)
    # altitudes: the planned altitude at the middle of each piece (45 deg and 135 deg along the arc)
    for k, frac in ((1, 0.25), (2, 0.75)):
        h_mid = float(arc1.at(np.array([frac * arc1.length_ft]))[3][0])
        assert nav[k].z == pytest.approx(h_mid * 0.3048, abs=0.02)
    # the approach fix is kept, after DO_LAND_START; the final's speed follows the fix
    cmds = [it.command for it in items]
    i_ls = cmds.index(MAV_CMD_DO_LAND_START)
    assert cmds[i_ls + 1] == MAV_CMD_NAV_WAYPOINT and cmds[i_ls + 2] == MAV_CMD_DO_CHANGE_SPEED
    assert items[i_ls + 2].param2 == pytest.approx(92.0 * 1852 / 3600)


def test_fly_by_vertices__flown_by_the_guidance_stay_on_the_planned_arcs():
    from aclm_planner.paths import densify
    from aclm_planner.sim.guidance import WaypointGuidance
    from aclm_planner.sim.mission_adapter import mission_to_route

    plan, path, frame = _arc_plan()
    route = mission_to_route(plan_to_mission(plan), FIRST_FLOWN_SEQ)
    g = WaypointGuidance(route.waypoints, turn_radius_m=3000.0 * 0.3048)
    ref_e, ref_n = g.reference_path(spacing_m=5.0)
    lat, lon = g.ltp.lat0, g.ltp.lon0
    e0, n0 = frame.to_local(np.array([lat]), np.array([lon]))
    x, y, *_ = densify(path.segments, 50.0)
    pe, pn = x * 0.3048 - float(e0[0]), y * 0.3048 - float(n0[0])
    d = np.sqrt(np.min((np.asarray(ref_e)[:, None] - pe[None, :]) ** 2
                       + (np.asarray(ref_n)[:, None] - pn[None, :]) ** 2, axis=0))
    assert d.max() < 5.0  # metres: the fly-by path of the vertices is the planned path
