"""``gcs_web_node``: the ground-station map page on 127.0.0.1, live over a WebSocket.

Thin adapter: :class:`aclm_planner.gcs.board.GcsBoard` keeps what the page shows and checks
every choice; :class:`aclm_planner.gcs.server.GcsServer` (aiohttp, own thread and loop) serves
the page, the vendored Leaflet and the events. Subscribes ``airspace/layers``,
``airspace/summary``, ``sites/ranked``, ``emergency``, ``aircraft/state``, ``plan``,
``plan/status``, ``handoff/status``, ``handoff/state``, ``traffic/tracks`` (live ADS-B, drawn with
each track's velocity vector and predicted position band); publishes a pilot's choice on
``plan/choice`` (``aclm/plan_choice/v1``) once the board accepted it. A refused choice, or a
malformed request, is answered on the page with its code and message, and nothing is published.
The page's confirmed engine-failure trigger (:mod:`aclm_planner.gcs.emergency_trigger`: arm, then
confirm within a few seconds) publishes one ``emergency/request`` (``aclm/emergency_request/v1``).

Only the page itself may talk to the node (:mod:`aclm_planner.gcs.access`): its own Host and
Origin, and the token made at each start. ``gcs/state`` (latched ``aclm/node_state/v1``) carries
the page's URL with that token (``info.url``); each refused request is logged (at most one line a
second) and counted on ``/diagnostics`` (``refused_host``, ``refused_origin``, ``refused_token``).
"""
from __future__ import annotations

import threading
from typing import Any

from rclpy.node import Node
from std_msgs.msg import String

from aclm_msgs_json import MessageError, PlanErrorCode, decode, encode
from aclm_msgs_json.ros.node_support import Diagnostics, NodeState, declare, publish_if_alive, run_node
from aclm_msgs_json.ros.qos import EMERGENCY_SUB_QOS, LATCHED_QOS, NODE_STATE_QOS, RELIABLE_QOS, STATE_QOS
from aclm_planner.gcs.access import Refusal
from aclm_planner.gcs.board import KIND_SCHEMAS, ChoiceRefused, GcsBoard
from aclm_planner.gcs.emergency_trigger import REQUEST_TYPE, EmergencyTrigger, TriggerRefused, request_type
from aclm_planner.gcs.server import GcsServer

#: (message kind, topic, QoS) of every subscription.
TOPICS = (("layers", "airspace/layers", LATCHED_QOS), ("summary", "airspace/summary", LATCHED_QOS),
          ("sites", "sites/ranked", LATCHED_QOS), ("emergency", "emergency", EMERGENCY_SUB_QOS),
          ("state", "aircraft/state", STATE_QOS), ("plan", "plan", LATCHED_QOS),
          ("plan_status", "plan/status", RELIABLE_QOS), ("handoff_status", "handoff/status", RELIABLE_QOS),
          ("handoff_state", "handoff/state", NODE_STATE_QOS), ("traffic", "traffic/tracks", RELIABLE_QOS))


class GcsWebNode(Node):
    def __init__(self, **node_kwargs: Any) -> None:
        """``node_kwargs`` go to rclpy's Node (``context``, ``namespace``, ``parameter_overrides``)."""
        super().__init__("gcs_web", **node_kwargs)
        host = declare(self, "host", "127.0.0.1", "Address served: loopback only (127.0.0.1, localhost, ::1)")
        # 0 by default: a fixed, well-known port is one guess fewer for a hostile page
        port = declare(self, "port", 0, "TCP port of the page (0 = any free port; the URL is on gcs/state)",
                       min_value=0, max_value=65535)
        tile_url = declare(self, "tile_url", "", "Base-map tile URL template ({z}/{x}/{y}); '' = vector layers "
                                                 "only (offline)")
        attribution = declare(self, "tile_attribution", "", "Attribution text of the base map")
        track_points = declare(self, "track_points", 3000, "Aircraft positions kept for the track of a new page",
                               min_value=1, max_value=100000)
        chooser = declare(self, "chooser", "gcs_web", "Who the page's choices are from (plan_choice.chooser)")
        confirm_s = declare(self, "emergency_confirm_s", 5.0, "Seconds the page has to confirm an engine-failure "
                                                              "trigger after arming it", min_value=1.0, max_value=60.0)
        dedup_s = declare(self, "emergency_dedup_s", 5.0, "Seconds after a sent emergency request during which "
                                                          "another is not sent", min_value=0.0, max_value=600.0)
        self.diag = Diagnostics(self)
        self.state = NodeState(self, "gcs/state")
        self.board = GcsBoard(track_points=track_points, chooser=chooser)
        self.trigger = EmergencyTrigger(confirm_window_s=confirm_s, dedup_window_s=dedup_s)
        self.choice_pub = self.create_publisher(String, "plan/choice", RELIABLE_QOS)
        self.emergency_request_pub = self.create_publisher(String, "emergency/request", RELIABLE_QOS)
        self.counts = {"choices_sent": 0, "choices_refused": 0, "bad_messages": 0, "emergency_requests_sent": 0,
                       "emergency_requests_refused": 0, "refused_host": 0, "refused_origin": 0, "refused_token": 0}
        self._counts_lock = threading.Lock()  # refusals and requests are counted on server threads
        self.server = GcsServer(self.board.snapshot, self._on_request, host=host, port=port,
                                on_refusal=self._on_refusal,
                                config={"tile_url": tile_url, "tile_attribution": attribution,
                                        "namespace": self.get_namespace(), "chooser": chooser})
        try:
            url = self.server.start()
        except OSError as exc:  # a clear one-line start failure (exit 2), not a traceback
            raise ValueError(f"cannot serve the page on {host}:{port}: {exc}; set the parameter port to a free "
                             "port, or 0 for any") from None
        for kind, topic, qos in TOPICS:
            self.create_subscription(String, topic, lambda m, k=kind: self._on_message(k, m), qos)
        self.get_logger().info(f"ground-station page on {url}")
        # diagnostics are recorded and shared widely: they name the page, never its token
        self.diag.set("ok", f"serving {self.server.base_url}", url=self.server.base_url)
        self.state.set("active", True, f"serving {url}", url=url)

    def _on_refusal(self, refusal: Refusal) -> None:
        """A request the access gate turned away (server thread): count it, say why."""
        with self._counts_lock:
            self.counts[f"refused_{refusal.kind}"] += 1
            counts = {k: self.counts[k] for k in ("refused_host", "refused_origin", "refused_token")}
        total = sum(counts.values())
        line = f"refused a request ({refusal.status}): {refusal.reason}"
        # a hostile page may retry in a loop: one line a second, every refusal counted
        self.get_logger().warning(f"{line} [{total} refused so far]", throttle_duration_sec=1.0)
        self.diag.set("warn", f"{total} requests refused; last: {line}"[:400], last_refusal=line, **counts)

    def _on_message(self, kind: str, msg: String) -> None:
        try:
            payload = decode(msg, expect=KIND_SCHEMAS[kind])
        except MessageError as exc:
            self.counts["bad_messages"] += 1
            self.get_logger().warning(f"invalid {kind} message ignored: {exc}")
            return
        event = self.board.update(kind, payload)
        if event is not None:
            self.server.broadcast(event)

    def _on_request(self, text: str) -> list[dict]:
        """A page's request (server thread): a checked choice or emergency request is published and
        broadcast; else an error for that page."""
        if request_type(text) == REQUEST_TYPE:
            return self._on_emergency_request(text)
        try:
            choice = self.board.check_choice(text)
        except ChoiceRefused as exc:
            self.counts["choices_refused"] += 1
            self.get_logger().warning(f"choice from the page refused: {exc.error_code.name}: {exc}")
            return [exc.event()]
        if not publish_if_alive(self, self.choice_pub, encode(choice)):
            return [ChoiceRefused(PlanErrorCode.NOT_READY, "node shutting down: choice not sent").event()]
        self.counts["choices_sent"] += 1
        self.get_logger().info(f"choice {choice['choice_id']}: {choice['option']} {choice['plan_id']}")
        self.server.broadcast({"type": "choice_sent", "data": choice})
        return []

    def _on_emergency_request(self, text: str) -> list[dict]:
        """The trigger's arm step answers the page; its confirm step publishes one request."""
        try:
            answer = self.trigger.handle(text)
            if answer.get("type") == "emergency_confirm":  # "arm": the confirm_id for this page alone
                return [answer]
            if not publish_if_alive(self, self.emergency_request_pub, encode(answer)):
                raise TriggerRefused("NOT_READY", "node shutting down: emergency request not sent")
        except TriggerRefused as exc:
            with self._counts_lock:
                self.counts["emergency_requests_refused"] += 1
            self.get_logger().warning(f"emergency request from the page refused: {exc.name}: {exc}")
            return [exc.event()]
        with self._counts_lock:
            self.counts["emergency_requests_sent"] += 1
        self.get_logger().warning(f"EMERGENCY REQUEST sent on emergency/request: {answer['kind']} ({answer['reason']})")
        self.server.broadcast({"type": "emergency_request_sent", "data": answer})
        return []

    def destroy_node(self) -> None:
        self.server.stop()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    run_node(GcsWebNode, args)


if __name__ == "__main__":
    main()
