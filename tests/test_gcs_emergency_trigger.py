"""The page's engine-failure trigger: arm, confirm, one ``emergency_request``.

First the two-step rule alone (aclm_planner.gcs.emergency_trigger, a fake clock), then
``gcs_web_node`` on a real rclpy graph with a WebSocket client on 127.0.0.1: what reaches
``emergency/request``. A message that must not be published is shown absent by a later one that
must: one publisher's RELIABLE messages arrive in order, so an unwanted one would come first.
"""
from __future__ import annotations

import asyncio
import json
import time

import aiohttp
import pytest

from aclm_msgs_json.codec import validate
from aclm_planner.gcs.emergency_trigger import EmergencyTrigger, TriggerRefused

ARM = json.dumps({"type": "emergency_request", "step": "arm", "kind": "engine_out"})


def _confirm(confirm_id: str, reason: str = "test") -> str:
    return json.dumps({"type": "emergency_request", "step": "confirm", "kind": "engine_out",
                       "confirm_id": confirm_id, "reason": reason})


class FakeClock:
    def __init__(self) -> None:
        self.now_s = 100.0

    def __call__(self) -> float:
        return self.now_s


# ------------------------------------------------------------------ the rule alone
def test_arm_then_confirm_in_time_gives_one_valid_emergency_request():
    trigger = EmergencyTrigger(confirm_window_s=5.0, clock_s=FakeClock())
    armed = trigger.handle(ARM)
    assert armed["type"] == "emergency_confirm" and armed["data"]["window_s"] == 5.0
    payload = trigger.handle(_confirm(armed["data"]["confirm_id"], "smoke"))
    validate(payload)
    assert (payload["schema"], payload["source"], payload["kind"], payload["reason"]) == (
        "aclm/emergency_request/v1", "gcs", "engine_out", "smoke")


@pytest.mark.parametrize("request_", [
    {"type": "emergency_request", "kind": "engine_out"},  # a single click: no confirmation at all
    {"type": "emergency_request", "kind": "engine_out", "confirmed": True},  # the page's word is not enough
    {"type": "emergency_request", "step": "confirm", "kind": "engine_out", "confirm_id": "made-up"},
])
def test_an_unconfirmed_request_is_refused(request_):
    trigger = EmergencyTrigger(clock_s=FakeClock())
    with pytest.raises(TriggerRefused) as refused:
        trigger.handle(json.dumps(request_))
    assert refused.value.name == "UNCONFIRMED" and "arm" in str(refused.value)
    assert refused.value.event()["type"] == "emergency_request_error"


def test_a_confirmation_is_single_use_expires_and_names_its_kind():
    clock = FakeClock()
    trigger = EmergencyTrigger(confirm_window_s=5.0, dedup_window_s=0.0, clock_s=clock)
    late = trigger.handle(ARM)["data"]["confirm_id"]
    clock.now_s += 5.1
    with pytest.raises(TriggerRefused, match="arm again"):
        trigger.handle(_confirm(late))
    used = trigger.handle(ARM)["data"]["confirm_id"]
    trigger.handle(_confirm(used))
    with pytest.raises(TriggerRefused, match="arm again"):  # a replayed confirmation
        trigger.handle(_confirm(used))
    with pytest.raises(TriggerRefused) as bad_kind:
        trigger.handle(json.dumps({"type": "emergency_request", "step": "arm", "kind": "fuel_exhaustion"}))
    assert bad_kind.value.name == "INVALID_MESSAGE"


def test_a_second_confirmed_request_within_the_dedup_window_is_not_sent():
    clock = FakeClock()
    trigger = EmergencyTrigger(dedup_window_s=5.0, clock_s=clock)
    first, second = (trigger.handle(ARM)["data"]["confirm_id"] for _ in range(2))  # two tabs
    trigger.handle(_confirm(first))
    clock.now_s += 2.0
    with pytest.raises(TriggerRefused) as dup:
        trigger.handle(_confirm(second))
    assert dup.value.name == "DUPLICATE" and "2.0 s ago" in str(dup.value)
    clock.now_s += 3.5
    assert trigger.handle(_confirm(trigger.handle(ARM)["data"]["confirm_id"]))["kind"] == "engine_out"


# ------------------------------------------------------------------ the node on a real graph
@pytest.fixture
def gcs_graph():
    """gcs_web_node on its own domain (any free port, a short dedup window) and a probe that
    records ``emergency/request``; yields (harness, node, records)."""
    pytest.importorskip("rclpy")
    from rclpy.parameter import Parameter
    from ros_domains import fresh_domain_id
    from ros_testing import RosHarness

    from aclm_msgs_json.ros.qos import RELIABLE_QOS
    from aclm_planner.nodes.gcs_web_node import GcsWebNode

    h = RosHarness(domain_id=fresh_domain_id())
    node = GcsWebNode(context=h.context, parameter_overrides=[Parameter("port", value=0),
                                                              Parameter("emergency_dedup_s", value=0.5)])
    h.add(node)
    records = h.record("emergency/request", RELIABLE_QOS, expect="emergency_request")
    # the probe must have matched the node's publisher before anything is sent
    assert h.spin_until(lambda: node.emergency_request_pub.get_subscription_count() >= 1, 10)
    try:
        yield h, node, records
    finally:
        node.destroy_node()
        h.close()


def _page(node) -> tuple[str, str]:
    """The WebSocket URL with the token, and the page's origin, from the URL the node announces."""
    url = node.state.current["info"]["url"]
    base, token = url.split("/?token=")
    return f"{base}/ws?token={token}", base


async def _exchange(ws_url: str, origin: str, steps: list[str | None], tag: str = "confirmed") -> list[dict]:
    """Connect as the page, skip the snapshot, and send ``steps`` in turn: each text is sent and
    its answer collected; ``None`` arms and confirms (the confirm_id from the arm's answer) with
    the reason ``"{tag} {step index}"``."""
    answers = []
    async with aiohttp.ClientSession() as http, http.ws_connect(ws_url, origin=origin) as ws:
        while json.loads((await ws.receive(timeout=10)).data)["type"] != "track":
            pass  # config, then the snapshot, which ends with the track
        for text in steps:
            if text is None:
                await ws.send_str(ARM)
                armed = json.loads((await ws.receive(timeout=10)).data)
                assert armed["type"] == "emergency_confirm", armed
                text = _confirm(armed["data"]["confirm_id"], f"{tag} {len(answers)}")
            await ws.send_str(text)
            answers.append(json.loads((await ws.receive(timeout=10)).data))
    return answers


def test_a_confirmed_trigger_publishes_exactly_one_valid_emergency_request(gcs_graph):
    h, node, records = gcs_graph
    ws_url, origin = _page(node)
    assert "token=" in ws_url and origin.startswith("http://127.0.0.1:")
    # confirmed, then a second confirmation at once (a double click, another tab): de-duplicated
    answers = asyncio.run(_exchange(ws_url, origin, [None, None]))
    assert answers[0]["type"] == "emergency_request_sent" and answers[0]["data"]["reason"] == "confirmed 0"
    assert answers[1]["type"] == "emergency_request_error" and answers[1]["data"]["error_name"] == "DUPLICATE"
    sent_at = time.monotonic()
    assert h.spin_until(lambda: len(records) >= 1, 10), "no emergency/request published"
    # after the window, one more: had the duplicate been published, it would have come before this one
    h.spin_until(lambda: time.monotonic() > sent_at + 0.6, 5)
    assert asyncio.run(_exchange(ws_url, origin, [None], tag="later"))[0]["type"] == "emergency_request_sent"
    assert h.spin_until(lambda: len(records) >= 2, 10)
    assert [r["reason"] for r in records] == ["confirmed 0", "later 0"]
    assert len(h.raw["emergency/request"]) == 2
    for r in records:
        validate(r)
        assert (r["source"], r["kind"]) == ("gcs", "engine_out")
    assert node.counts["emergency_requests_sent"] == 2 and node.counts["emergency_requests_refused"] == 1


def test_an_unconfirmed_trigger_publishes_nothing_and_the_page_gets_an_error(gcs_graph):
    h, node, records = gcs_graph
    ws_url, origin = _page(node)
    single_click = json.dumps({"type": "emergency_request", "kind": "engine_out", "reason": "unconfirmed"})
    forged = _confirm("guessed-id", "forged")
    answers = asyncio.run(_exchange(ws_url, origin, [single_click, forged, None]))
    assert [(a["type"], a["data"].get("error_name")) for a in answers] == [
        ("emergency_request_error", "UNCONFIRMED"), ("emergency_request_error", "UNCONFIRMED"),
        ("emergency_request_sent", None)]
    assert h.spin_until(lambda: len(records) >= 1, 10)
    assert [r["reason"] for r in records] == ["confirmed 2"]  # the refused two never came before it
    assert node.counts["emergency_requests_refused"] == 2


def test_a_trigger_from_a_foreign_origin_publishes_nothing_and_is_counted(gcs_graph):
    h, node, records = gcs_graph
    ws_url, origin = _page(node)

    async def hostile() -> int:
        async with aiohttp.ClientSession() as http:
            try:  # a hostile page that somehow learned the token still has its own Origin
                async with http.ws_connect(ws_url, origin="http://evil.example") as ws:
                    await ws.send_str(ARM)
                    return 101
            except aiohttp.WSServerHandshakeError as exc:
                return exc.status

    assert asyncio.run(hostile()) == 403
    assert asyncio.run(_exchange(ws_url, origin, [None]))[0]["type"] == "emergency_request_sent"
    assert h.spin_until(lambda: len(records) >= 1, 10)
    assert [r["reason"] for r in records] == ["confirmed 0"]
    assert node.counts["refused_origin"] == 1 and node.counts["emergency_requests_refused"] == 0
    assert node.diag.level == "warn" and node.diag.values["refused_origin"] == 1
    assert "evil.example" in node.diag.values["last_refusal"]
    assert "token=" not in str(node.diag.values)  # diagnostics name the page, never its token
