"""The ground-station page's data and choice check (aclm_planner.gcs.board), and its server over
a real WebSocket on 127.0.0.1 (aclm_planner.gcs.server); no ROS."""
from __future__ import annotations

import asyncio
import json
import urllib.request

import aiohttp
import pytest
from msg_samples import sample

from aclm_airspace.layers import map_layers, traffic_columns
from aclm_airspace.scenario import load_scenario
from aclm_msgs_json import PlanErrorCode
from aclm_msgs_json.codec import validate
from aclm_planner.gcs.board import ChoiceRefused, GcsBoard
from aclm_planner.gcs.server import STATIC_DIR, GcsServer


def _board_with_final() -> GcsBoard:
    board = GcsBoard(chooser="test")
    ranked = sample("ranked_sites")
    unreachable = json.loads(json.dumps(ranked["sites"][0]))
    unreachable["runway_end"]["airport_ident"], unreachable["reachable"] = "KFAR", False
    unreachable["reason"] = "beyond glide range"
    ranked["sites"].append(unreachable)
    board.update("sites", ranked)
    board.update("plan", {**sample("landing_plan"), "plan_id": "eo-1.provisional", "provisional": True})
    board.update("plan", sample("landing_plan"))
    return board


def _request(option, plan_id="eo-1.final", **extra) -> str:
    return json.dumps({"type": "choice", "option": option, "plan_id": plan_id, **extra})


@pytest.mark.parametrize("option", ["final", "alternative"])
def test_a_valid_choice_becomes_a_plan_choice_payload(option):
    choice = _board_with_final().check_choice(_request(option))
    validate(choice, expect="plan_choice")
    assert (choice["option"], choice["plan_id"], choice["emergency_id"], choice["chooser"]) == \
        (option, "eo-1.final", "eo-1", "test")


def test_a_reachable_site_choice_names_the_site():
    choice = _board_with_final().check_choice(_request("site", site={"airport_ident": "KDCA", "runway": "33"}))
    assert choice["site"] == {"airport_ident": "KDCA", "runway": "33"}


@pytest.mark.parametrize(("text", "code"), [
    ("{not json", PlanErrorCode.INVALID_MESSAGE),
    ("[1, 2]", PlanErrorCode.INVALID_MESSAGE),
    ("x" * 5000, PlanErrorCode.INVALID_MESSAGE),
    (json.dumps({"type": "choice", "option": "sideways", "plan_id": "eo-1.final"}), PlanErrorCode.INVALID_MESSAGE),
    (_request("final", plan_id="no-such-plan"), PlanErrorCode.CHOICE_UNKNOWN_PLAN),
    (_request("final", plan_id="eo-1.provisional"), PlanErrorCode.CHOICE_UNKNOWN_PLAN),
    (_request("final", plan_id=["eo-1.final"]), PlanErrorCode.CHOICE_UNKNOWN_PLAN),
    (_request("site"), PlanErrorCode.INVALID_MESSAGE),
    (_request("site", site={"airport_ident": "KFAR", "runway": "33"}), PlanErrorCode.CHOICE_SITE_NOT_REACHABLE),
    (_request("site", site={"airport_ident": "KXXX", "runway": "01"}), PlanErrorCode.CHOICE_SITE_NOT_REACHABLE),
])
def test_bad_requests_are_refused_with_their_code_and_change_nothing(text, code):
    board = _board_with_final()
    before = board.snapshot()
    with pytest.raises(ChoiceRefused) as err:
        board.check_choice(text)
    assert err.value.error_code == code and str(err.value)
    event = err.value.event()
    assert event["type"] == "choice_error" and event["data"]["error_name"] == code.name
    assert board.snapshot() == before


def test_no_alternative_is_refused():
    board = _board_with_final()
    board.update("plan", {**sample("landing_plan"), "alternative": None})
    with pytest.raises(ChoiceRefused) as err:
        board.check_choice(_request("alternative"))
    assert err.value.error_code == PlanErrorCode.CHOICE_NO_ALTERNATIVE


def test_snapshot_replays_the_current_emergency_only():
    board = _board_with_final()
    board.update("state", sample("aircraft_state"))
    board.update("plan_status", sample("plan_status"))
    kinds = [e["type"] for e in board.snapshot()]
    assert kinds == ["sites", "track", "plan", "plan", "plan_status"]
    board.update("emergency", {**sample("emergency"), "emergency_id": "eo-2"})
    kinds = [e["type"] for e in board.snapshot()]
    assert kinds == ["sites", "emergency", "track"]  # eo-1's plans and statuses are gone
    with pytest.raises(ChoiceRefused):
        board.check_choice(_request("final"))


def test_map_layers_of_the_dc_scenario_are_a_valid_message_with_column_maxima():
    scn = load_scenario("dc")
    layers = map_layers(scn)
    validate(layers, expect="airspace_layers")
    assert len(layers["nofly"]) == len(scn.nofly.prisms) and len(layers["corridors"]) == len(scn.corridors.prisms)
    column_max = scn.traffic.values.max(axis=2)
    cells = traffic_columns(scn.traffic, 0.05)["cells"]
    assert len(cells) == int((column_max > 0.05).sum()) > 0
    assert max(c[2] for c in cells) == pytest.approx(float(column_max.max()), abs=1e-4)


def test_server_serves_the_page_and_vendored_leaflet_and_answers_on_the_websocket():
    board = _board_with_final()
    sent = []

    def on_request(text):
        try:
            sent.append(board.check_choice(text))
        except ChoiceRefused as exc:
            return [exc.event()]
        return []

    server = GcsServer(board.snapshot, on_request, config={"tile_url": ""}, port=0)
    with pytest.raises(ValueError, match="loopback"):
        GcsServer(board.snapshot, on_request, config={}, host="0.0.0.0")
    url = server.start()  # the page's URL with its token, as the node announces it
    base = server.base_url
    assert url == f"{base}?token={server.token}"
    try:
        page = urllib.request.urlopen(url, timeout=10).read().decode()
        assert "/static/vendor/leaflet/leaflet.js" in page and "/static/gcs.js" in page
        leaflet = urllib.request.urlopen(base + "static/vendor/leaflet/leaflet.js", timeout=10).read()
        assert leaflet == (STATIC_DIR / "vendor" / "leaflet" / "leaflet.js").read_bytes()
        assert "1.9.4" in (STATIC_DIR / "vendor" / "leaflet" / "VERSION").read_text()
        assert (STATIC_DIR / "vendor" / "leaflet" / "LICENSE").is_file()

        async def session():
            async with aiohttp.ClientSession() as http, http.ws_connect(
                    f"{base}ws?token={server.token}", origin=base.rstrip("/")) as ws:
                first = [json.loads((await ws.receive(timeout=10)).data) for _ in range(5)]
                server.broadcast({"type": "state", "data": {"lat_deg": 1.0}})
                live = json.loads((await ws.receive(timeout=10)).data)
                await ws.send_str(_request("final", plan_id="nope"))
                error = json.loads((await ws.receive(timeout=10)).data)
                await ws.send_str(_request("alternative"))
                return first, live, error

        first, live, error = asyncio.run(session())
        assert [e["type"] for e in first] == ["config", "sites", "track", "plan", "plan"]
        assert live == {"type": "state", "data": {"lat_deg": 1.0}}
        assert error["type"] == "choice_error" and error["data"]["error_name"] == "CHOICE_UNKNOWN_PLAN"
    finally:
        server.stop()
    assert [c["option"] for c in sent] == ["alternative"]


def test_the_plan_choice_contract_needs_a_site_for_option_site():
    from aclm_msgs_json import MessageError, make

    with pytest.raises(MessageError, match="site"):
        make("plan_choice", stamp_s=1.0, choice_id="c1", emergency_id="e", plan_id="e.final", option="site",
             chooser="x")
    make("plan_choice", stamp_s=1.0, choice_id="c1", emergency_id="e", plan_id="e.final", option="final",
         chooser="x")


def test_a_port_in_use_is_an_os_error_and_leaves_no_thread_behind():
    import socket
    import threading

    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        server = GcsServer(list, lambda text: [], config={}, port=busy.getsockname()[1])
        with pytest.raises(OSError):
            server.start()
    assert not any(t.name == "gcs-web" and t.is_alive() for t in threading.enumerate())
