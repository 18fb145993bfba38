"""``site_selection_node``: ranked landing sites for the current state, on every emergency at once.

Thin adapter around :func:`aclm_planner.sites.selection.rank_sites`. On ``aircraft/state`` it
re-ranks at most every ``throttle_period_s``; on every ``emergency`` it ranks immediately from
the state at onset. The result goes on the latched ``sites/ranked`` topic: reachable sites best
first with every utility term, then the unreachable ones with the reason. ``site_selection/state``
(latched ``aclm/node_state/v1``) says it is ready once the runways are loaded. Inputs stamped more
than ``max_future_stamp_s`` ahead of this clock are refused.
"""
from __future__ import annotations

import time
from typing import Any

from rclpy.node import Node
from std_msgs.msg import String

from aclm_msgs_json import AclmError, MessageError, PlanErrorCode, decode, encode
from aclm_msgs_json.ros.node_support import Diagnostics, NodeState, WarnOnce, declare, run_node
from aclm_msgs_json.ros.qos import EMERGENCY_SUB_QOS, LATCHED_QOS, STATE_QOS
from aclm_planner.nodes.inputs import planning_inputs
from aclm_planner.nodes.parameters import StateStream, declare_planning_parameters, declare_stream_parameters
from aclm_planner.nodes.site_messages import ranked_sites_payload


class SiteSelectionNode(Node):
    def __init__(self, **node_kwargs: Any) -> None:
        """``node_kwargs`` go to rclpy's Node (``context``, ``namespace``, ``parameter_overrides``)."""
        super().__init__("site_selection", **node_kwargs)
        common = declare_planning_parameters(self, "Airframe whose glide performance decides reachability")
        self.scenario_name, self.airframe_name = common.scenario, common.airframe
        self.default_wind_kt, self.default_wind_from_deg = common.default_wind_kt, common.default_wind_from_deg
        self.throttle_s = declare(self, "throttle_period_s", 2.0,
                                  "Re-rank on aircraft/state at most this often, seconds", min_value=0.0,
                                  max_value=600.0)
        self.max_future_stamp_s = declare_stream_parameters(self).max_future_stamp_s
        from aclm_airspace.scenario import load_scenario
        from aclm_planner.glide.aircraft import load_airframe
        from aclm_planner.sites.runways import load_runway_ends

        self.diag = Diagnostics(self)
        self.state = NodeState(self, "site_selection/state")
        self.state.set("configuring", False, "loading scenario and runways", PlanErrorCode.NOT_READY)
        self.scenario = load_scenario(self.scenario_name)
        self.airframe = load_airframe(self.airframe_name)
        self.runways = load_runway_ends(self.scenario.sites, self.scenario.region)
        self.pub = self.create_publisher(String, "sites/ranked", LATCHED_QOS)
        self._warn_once = WarnOnce(self)
        self._states = StateStream(self._warn_once, max_future_s=self.max_future_stamp_s)
        self.create_subscription(String, "aircraft/state", self._on_state, STATE_QOS)
        self.create_subscription(String, "emergency", self._on_emergency, EMERGENCY_SUB_QOS)
        self._last_rank_s = -1e9
        self.rankings = 0
        self.diag.set("ok", f"{len(self.runways)} runway ends loaded", scenario=self.scenario_name)
        self.get_logger().info(f"{len(self.runways)} runway ends in scenario {self.scenario_name!r}")
        self.state.set("active", True, f"{len(self.runways)} runway ends loaded", scenario=self.scenario_name)

    def _on_state(self, msg: String) -> None:
        payload = self._states.accept(msg)
        if payload is None:
            return
        now = time.monotonic()
        if now - self._last_rank_s < self.throttle_s:
            return
        self._last_rank_s = now
        state = {k: v for k, v in payload.items() if k not in ("schema", "source", "seq")}
        self.rank_and_publish(state, "")

    def _on_emergency(self, msg: String) -> None:
        try:
            payload = decode(msg, expect="emergency")
        except MessageError as exc:
            self.get_logger().warning(f"rejecting malformed emergency: {exc}")
            return
        ahead_s = max(float(payload["stamp_s"]), float(payload["state"]["stamp_s"])) - time.time()
        if ahead_s > self.max_future_stamp_s:
            self._warn_once("future_emergency", f"rejecting emergency stamped {ahead_s:.3g} s in the future")
            return
        self._last_rank_s = time.monotonic()
        self.rank_and_publish(payload["state"], payload["emergency_id"])

    def rank_and_publish(self, state: dict, emergency_id: str) -> bool:
        from aclm_planner.glide.model import GlideModel
        from aclm_planner.sites.selection import rank_sites

        try:
            inputs = planning_inputs(state, self.scenario, self.default_wind_kt, self.default_wind_from_deg)
            glide = GlideModel(self.airframe, inputs.wind)
            ranking = rank_sites(inputs.state.lat_deg, inputs.state.lon_deg, inputs.state.alt_ft, glide,
                                 self.runways, course_deg=inputs.state.course_deg, region=self.scenario.region)
        except AclmError as exc:  # bad state, wind or region: a warning, the node keeps running
            self._warn_once(f"rank:{type(exc).__name__}", f"cannot rank sites: {exc}")
            self.diag.set("warn", f"cannot rank sites: {exc}")
            return False
        self.pub.publish(encode(ranked_sites_payload(ranking, state, time.time(), emergency_id)))
        self.rankings += 1
        best = ranking.ranked[0].label if ranking.ranked else "none reachable"
        self.diag.set("ok", f"best site {best}", reachable=len(ranking.ranked), rankings=self.rankings)
        return True


def main(args: list[str] | None = None) -> None:
    run_node(SiteSelectionNode, args)


if __name__ == "__main__":
    main()
