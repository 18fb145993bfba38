"""The embedded ``paris`` scenario, built from the real ADS-B recording in ../shared/adsb (skipped with the
reason when it is absent): provenance of every layer, the filter counts, the measured flows of LFPG/LFPO/LFPB,
P 23, the runways, the CLI, one plan over the city, and the node suite started with scenario:=paris."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import numpy as np
import pytest

from aclm_airspace.maps import column_kappa, write_traffic_png
from aclm_airspace.recordings import recording_or_reason
from aclm_airspace.scenario import load_scenario

REPO = Path(__file__).resolve().parents[1]
RECORDING, MISSING = recording_or_reason("quickstart.json.gz")
pytestmark = pytest.mark.skipif(RECORDING is None, reason=MISSING)
AIRPORTS = {"LFPG": (49.0097, 2.5479), "LFPO": (48.7233, 2.3794), "LFPB": (48.9694, 2.4414)}
# Over the 18th arrondissement, above P 23 (SFC-6500 ft), heading 020: where the paris demo fails the engine.
OVER_PARIS = dict(lat_deg=48.8909, lon_deg=2.3608, alt_ft=7300.0, course_deg=19.0)


@pytest.fixture(scope="module")
def paris():
    return load_scenario("paris")


def _cell(grid, lat, lon):
    return int((lat - grid.lat0_deg) / grid.dlat_deg), int((lon - grid.lon0_deg) / grid.dlon_deg)


def test_layers_and_provenance(paris):
    prov = {name: (p, detail) for name, p, detail in paris.layer_provenance()}
    assert {k: v[0] for k, v in prov.items()} == {
        "traffic": "measured", "nofly": "authored-approximate", "corridors": "absent", "population": "absent",
        "sites": "measured"}
    assert "dropped 55371 on the ground" in prov["traffic"][1]  # the recording's README count
    assert "helicopter" in prov["corridors"][1] and "population" in prov["population"][1]
    assert len(paris.corridors) == 0 and float(paris.population.values.max()) == 0.0
    assert float(paris.corridor_xi.values.max()) == 0.0


def test_filter_counts_are_those_of_the_recording(paris):
    f = paris.traffic.meta["filter"]
    assert f["records"] == 284505 and f["ground"] == 55371  # both stated in ../shared/adsb/README.md
    assert f["records"] == f["ground"] + f["no_position"] + f["stale"] + f["jump"] + f["short"] + f["kept"]
    assert (f["no_position"], f["stale"], f["jump"], f["short"], f["kept"]) == (732, 15480, 63, 5, 212854)
    assert (f["aircraft"], f["flights"]) == (213, 238)


def test_measured_flows_of_the_three_airports(paris):
    g = paris.traffic
    kap = column_kappa(g, paris.region.alt_max_ft)
    for ident, (lat, lon) in AIRPORTS.items():
        i, j = _cell(g, lat, lon)
        assert kap[i - 1:i + 2, j - 1:j + 2].max() >= 0.5, ident  # a busy flow within one cell (~2 NM)
    assert kap[_cell(g, 49.0097, 2.5479)] == 1.0  # the busiest column is at Charles de Gaulle
    # Nobody flies over central Paris below 6000 ft in the recording (P 23 is respected by real traffic).
    i, j = _cell(g, 48.857, 2.35)
    assert float(g.values[i, j, :6].max()) == 0.0


def test_p23_is_a_hard_volume_over_the_city(paris):
    eiffel, lfpb = (48.8584, 2.2945), AIRPORTS["LFPB"]
    inside = paris.in_nofly([eiffel[0], eiffel[0], 48.857, lfpb[0]], [eiffel[1], eiffel[1], 2.35, lfpb[1]],
                            [1000.0, 7000.0, 6400.0, 500.0])
    assert inside.tolist() == [True, False, True, False]
    assert paris.nofly.groups == ["P 23 Paris"]


def test_runways_of_the_region_from_ourairports(paris):
    from aclm_planner.sites.runways import load_runway_ends

    ends = load_runway_ends(paris.sites, paris.region)
    idents = {e.airport_ident for e in ends}
    assert {"LFPG", "LFPO", "LFPB"} <= idents
    assert all(paris.region.lat_min_deg <= e.lat_deg <= paris.region.lat_max_deg for e in ends)


def test_compiled_scenario_is_cached(tmp_path, monkeypatch):
    monkeypatch.setenv("ACLM_CACHE_DIR", str(tmp_path))
    first = load_scenario("paris")
    assert len(list(tmp_path.glob("paris-*.npz"))) == 1
    again = load_scenario("paris")
    assert again.meta["cache_hit"] and not first.meta["cache_hit"]
    np.testing.assert_array_equal(again.traffic.values, first.traffic.values)


def test_info_cli_and_density_map(paris, tmp_path):
    out = subprocess.run([sys.executable, "-m", "aclm_airspace.cli", "info", "paris"], capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    block = out.stdout.split("provenance:")[1].strip().splitlines()
    lines = {ln.split()[0]: ln.split()[1] for ln in block if not ln.strip().startswith("load time")}
    assert lines == {"traffic": "measured", "corridors": "absent", "nofly": "authored-approximate",
                     "population": "absent", "sites": "measured"}
    png = write_traffic_png(paris, tmp_path / "density.png")
    assert png.stat().st_size > 20_000


def test_plan_over_the_city_avoids_p23_and_lands_at_le_bourget_or_orly(paris):
    from aclm_planner.glide.model import Wind
    from aclm_planner.planning.planner import Planner

    planner = Planner(paris, airframe="c182_jsbsim", campaign="airspace")
    s = OVER_PARIS
    result = planner.plan((s["lat_deg"], s["lon_deg"], s["alt_ft"], s["course_deg"]), Wind(7.0, 290.0),
                          deadline_s=3.0)
    assert result.chosen is not None, result.message
    assert result.chosen.validity.valid, result.chosen.validity
    assert result.site.runway.airport_ident in ("LFPB", "LFPO")
    wps = result.chosen.waypoints
    lat, lon = np.array([w["lat_deg"] for w in wps]), np.array([w["lon_deg"] for w in wps])
    alt_ft = np.array([w["alt_msl_m"] for w in wps]) / 0.3048
    assert not paris.in_nofly(lat, lon, alt_ft).any()
    assert paris.nofly.contains([lat[0]], [lon[0]], [6000.0])[0]  # it starts above P 23 and leaves it first


@pytest.mark.ros
def test_node_suite_runs_with_scenario_paris():
    """aclm_bringup --scenario paris: airspace summary with the absent layers, a final plan to LFPB/LFPO."""
    from ros_testing import RosHarness

    from aclm_msgs_json import encode, make
    from aclm_msgs_json.ros.qos import EMERGENCY_PUB_QOS, LATCHED_QOS, RELIABLE_QOS

    ns = f"/aclm_paris_{uuid.uuid4().hex[:6]}"
    proc = subprocess.Popen([sys.executable, str(REPO / "launch_scripts" / "aclm_bringup"), "--no-bridge",
                             "--namespace", ns, "--scenario", "paris"], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, start_new_session=True, env=os.environ.copy())
    h = RosHarness()
    try:
        plans = h.record(f"{ns}/plan", LATCHED_QOS, expect="landing_plan")
        status = h.record(f"{ns}/plan/status", RELIABLE_QOS, expect="plan_status")
        summary = h.record(f"{ns}/airspace/summary", LATCHED_QOS, expect="airspace_summary")
        pub = h.publisher(f"{ns}/emergency", EMERGENCY_PUB_QOS)  # latched, as the subscribers ask (issue 12)
        assert h.spin_until(lambda: pub.get_subscription_count() >= 2 and summary, 90), "suite not up"
        assert summary[0]["scenario"] == "paris"
        assert {la["name"]: la["provenance"] for la in summary[0]["layers"]}["corridors"] == "absent"
        assert summary[0]["counts"]["adsb_ground"] == 55371 and summary[0]["counts"]["adsb_flights"] == 238
        st = dict(lat_deg=OVER_PARIS["lat_deg"], lon_deg=OVER_PARIS["lon_deg"], alt_msl_m=OVER_PARIS["alt_ft"] * 0.3048,
                  course_deg=OVER_PARIS["course_deg"], airspeed_mps=46.3, wind={"speed_mps": 3.6, "from_deg": 290.0})
        final = None
        for attempt in range(60):  # the planner warms up after joining the graph: retry until it plans
            eid = f"paris-{attempt}"
            pub.publish(encode(make("emergency", stamp_s=time.time(), emergency_id=eid, kind="engine_out",
                                    state=dict(stamp_s=time.time(), **st))))
            h.spin_until(lambda eid=eid: any(p["emergency_id"] == eid and not p["provisional"] for p in plans)
                         or any(s.get("emergency_id") == eid and s["phase"] == "failed" for s in status), 15)
            final = next((p for p in plans if p["emergency_id"] == eid and not p["provisional"]), None)
            if final is not None:
                break
        assert final is not None, f"no final plan; statuses: {status[-5:]}"
        assert final["validity"]["valid"] and final["site"]["airport_ident"] in ("LFPB", "LFPO")
    finally:
        h.close()
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGINT)
            proc.wait(timeout=30)
