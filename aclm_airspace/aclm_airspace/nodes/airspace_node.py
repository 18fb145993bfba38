"""``airspace_node``: serves a compiled airspace scenario on the ROS graph.

- ``airspace/cost_query`` → ``airspace/cost_reply`` (correlated by ``request_id``): batched
  points in, ``g_a``, ``eta``, ``kappa``, the two proximity costs, no-fly membership and
  region membership out. A malformed query that still names a ``request_id`` gets a reply
  with ``ok=false`` and the reason, so a waiting client is never left hanging.
- ``airspace/markers`` (latched ``visualization_msgs/MarkerArray``): corridors and no-fly
  prisms as line lists, traffic cells above a threshold as a cube list, in the frame
  ``marker_frame_id`` = local east/north/up metres about the scenario frame's origin
  (``aclm_airspace.frames.LocalFrame``; RViz fixed frame = that id).
- ``airspace/summary`` (latched): what is loaded and the provenance of every layer.
- ``airspace/layers`` (latched ``aclm/airspace_layers/v1``): the same layers in WGS84 for a map
  (prohibited areas and corridors as polygons, traffic density per column;
  :mod:`aclm_airspace.layers`), as the ground-station page draws them.
- ``airspace/state`` (latched ``aclm/node_state/v1``): ready once the scenario is loaded.

The planner does not query through this node: it calls the same library in-process.
"""
from __future__ import annotations

import time
from typing import Any

import numpy as np
from geometry_msgs.msg import Point
from rclpy.node import Node
from std_msgs.msg import ColorRGBA, String
from visualization_msgs.msg import Marker, MarkerArray

from aclm_airspace.layers import map_layers
from aclm_msgs_json import MessageError, PlanErrorCode, decode, encode, make
from aclm_msgs_json.codec import parse_json
from aclm_msgs_json.convert import ft_to_m
from aclm_msgs_json.ros.node_support import Diagnostics, NodeState, declare, run_node
from aclm_msgs_json.ros.qos import LATCHED_QOS, RELIABLE_QOS
from aclm_msgs_json.units import FT_TO_M, M_TO_FT


def _prism_lines(frame: Any, prism: Any) -> list[Point]:
    x, y = frame.to_local(np.asarray(prism.lat_deg), np.asarray(prism.lon_deg))
    z0, z1 = ft_to_m(prism.floor_ft), ft_to_m(prism.ceiling_ft)
    pts: list[Point] = []
    n = len(x)
    for i in range(n):
        j = (i + 1) % n
        for z in (z0, z1):  # floor and ceiling edges
            pts += [Point(x=float(x[i]), y=float(y[i]), z=z), Point(x=float(x[j]), y=float(y[j]), z=z)]
        pts += [Point(x=float(x[i]), y=float(y[i]), z=z0), Point(x=float(x[i]), y=float(y[i]), z=z1)]
    return pts


class AirspaceNode(Node):
    def __init__(self, **node_kwargs: Any) -> None:
        """``node_kwargs`` go to rclpy's Node (``context``, ``namespace``, ``parameter_overrides``)."""
        super().__init__("airspace", **node_kwargs)
        self.scenario_name = declare(self, "scenario", "dc",
                                     "Scenario: 'dc'/'paris' (embedded), 'ggs-reference' or a manifest/compiled path")
        self.traffic_threshold = declare(self, "traffic_marker_threshold", 0.05,
                                         "Traffic cells with kappa above this are drawn as markers (0..1)",
                                         min_value=0.0, max_value=1.0)
        self.max_points = declare(self, "max_query_points", 10000, "Largest batch a cost query may carry",
                                  min_value=1, max_value=10000)
        self.frame_id = declare(self, "marker_frame_id", "aclm_enu",
                                "Frame of the markers: local east/north/up metres about the scenario origin")
        self.diag = Diagnostics(self)
        self.state = NodeState(self, "airspace/state")
        self.state.set("configuring", False, "loading the scenario", PlanErrorCode.NOT_READY)
        from aclm_airspace.scenario import load_scenario

        t0 = time.monotonic()
        self.scenario = load_scenario(self.scenario_name)
        self.load_time_s = time.monotonic() - t0
        self.reply_pub = self.create_publisher(String, "airspace/cost_reply", RELIABLE_QOS)
        self.marker_pub = self.create_publisher(MarkerArray, "airspace/markers", LATCHED_QOS)
        self.summary_pub = self.create_publisher(String, "airspace/summary", LATCHED_QOS)
        self.layers_pub = self.create_publisher(String, "airspace/layers", LATCHED_QOS)
        self.create_subscription(String, "airspace/cost_query", self._on_query, RELIABLE_QOS)
        self.queries = 0
        self.rejected = 0
        self.marker_pub.publish(self.build_markers())
        self.summary_pub.publish(encode(self.build_summary()))
        self.layers_pub.publish(encode(map_layers(self.scenario)))
        self.diag.set("ok", f"scenario {self.scenario_name!r} loaded in {self.load_time_s:.2f} s")
        self.get_logger().info(f"scenario {self.scenario_name!r} loaded in {self.load_time_s:.2f} s")
        self.state.set("active", True, f"scenario {self.scenario_name!r} loaded", scenario=self.scenario_name)

    # ------------------------------------------------------------------ queries
    def _reply_error(self, request_id: str, code: PlanErrorCode, message: str) -> None:
        self.rejected += 1
        self.reply_pub.publish(encode(make("airspace_cost_reply", request_id=request_id[:64], ok=False,
                                           error_code=int(code), error_msg=message[:2000])))

    def _on_query(self, msg: String) -> None:
        try:
            query = decode(msg, expect="airspace_cost_query")
        except MessageError as exc:
            request_id = _lenient_request_id(msg.data)
            self.get_logger().warning(f"rejecting cost query {request_id or '(no request_id)'}: {exc}")
            if request_id:
                code = PlanErrorCode.QUERY_TOO_LARGE if exc.field == "$.points" and exc.rule == "maxItems" \
                    else PlanErrorCode.INVALID_MESSAGE
                self._reply_error(request_id, code, str(exc))
            return
        points = np.asarray(query["points"], dtype=float)
        if len(points) > self.max_points:
            self._reply_error(query["request_id"], PlanErrorCode.QUERY_TOO_LARGE,
                              f"{len(points)} points exceed max_query_points={self.max_points}")
            return
        self.queries += 1
        self.publish_reply(query["request_id"], points)

    def publish_reply(self, request_id: str, points: np.ndarray) -> None:
        cost = self.scenario.point_cost(points[:, 0], points[:, 1], points[:, 2] * M_TO_FT)
        reply = make("airspace_cost_reply", request_id=request_id, ok=True, error_code=0, error_msg="",
                     g_a=_floats(cost.g_a), eta=_floats(cost.eta), kappa=_floats(cost.kappa),
                     xi_corridor=_floats(cost.xi_corridor), xi_nofly=_floats(cost.xi_nofly),
                     in_nofly=[bool(v) for v in cost.in_nofly], in_region=[bool(v) for v in cost.in_region])
        self.reply_pub.publish(encode(reply))

    # ------------------------------------------------------------------ latched outputs
    def build_markers(self) -> MarkerArray:
        scn = self.scenario
        markers = MarkerArray()
        stamp = self.get_clock().now().to_msg()

        def marker(ns: str, mid: int, mtype: int, rgba: tuple) -> Marker:
            m = Marker(ns=ns, id=mid, type=mtype, action=Marker.ADD)
            m.header.frame_id = self.frame_id
            m.header.stamp = stamp
            m.pose.orientation.w = 1.0
            m.color = ColorRGBA(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])
            return m

        for ns, pset, rgba in (("nofly", scn.nofly, (1.0, 0.1, 0.1, 0.9)),
                               ("corridors", scn.corridors, (1.0, 0.6, 0.0, 0.8))):
            for i, prism in enumerate(pset.prisms):
                m = marker(ns, i, Marker.LINE_LIST, rgba)
                m.scale.x = 30.0
                m.points = _prism_lines(scn.frame, prism)
                m.text = prism.name
                markers.markers.append(m)
        grid = scn.traffic
        values = np.asarray(grid.values)
        idx = np.argwhere(values > self.traffic_threshold)
        if len(idx):
            m = marker("traffic", 0, Marker.CUBE_LIST, (0.2, 0.4, 1.0, 0.5))
            lat = grid.lat0_deg + (idx[:, 0] + 0.5) * grid.dlat_deg
            lon = grid.lon0_deg + (idx[:, 1] + 0.5) * grid.dlon_deg
            alt_m = (grid.alt0_ft + (idx[:, 2] + 0.5) * grid.dalt_ft) * FT_TO_M
            x, y = scn.frame.to_local(lat, lon)
            m.scale.x = float(grid.dlon_deg * 111320.0 * np.cos(np.radians(lat.mean())))
            m.scale.y = float(grid.dlat_deg * 111320.0)
            m.scale.z = float(ft_to_m(grid.dalt_ft))
            for xi, yi, zi, v in zip(x, y, alt_m, values[values > self.traffic_threshold]):
                m.points.append(Point(x=float(xi), y=float(yi), z=float(zi)))
                m.colors.append(ColorRGBA(r=float(v), g=0.2, b=float(1.0 - v), a=0.15 + 0.6 * float(v)))
            markers.markers.append(m)
        return markers

    def build_summary(self) -> dict:
        scn = self.scenario
        r = scn.region
        layers = [{"name": name, "provenance": prov, "detail": detail[:500]}
                  for name, prov, detail in scn.layer_provenance()]
        return make("airspace_summary", stamp_s=time.time(), scenario=str(scn.name)[:500],
                    region={"lat_min_deg": r.lat_min_deg, "lat_max_deg": r.lat_max_deg, "lon_min_deg": r.lon_min_deg,
                            "lon_max_deg": r.lon_max_deg, "alt_max_msl_m": ft_to_m(r.alt_max_ft)},
                    layers=layers,
                    counts={"nofly_prisms": len(scn.nofly), "corridor_prisms": len(scn.corridors),
                            "traffic_nonzero_fraction": float(scn.traffic.nonzero_fraction()),
                            "traffic_mean": float(scn.traffic.mean()), "load_time_s": self.load_time_s,
                            # what the ADS-B filters dropped and kept (state-vector inputs only)
                            **{f"adsb_{k}": float(v) for k, v in (scn.traffic.meta.get("filter") or {}).items()}})


def _floats(values: Any) -> list[float]:
    return [float(v) for v in np.asarray(values, dtype=float)]


def _lenient_request_id(text: str) -> str:
    """Best-effort ``request_id`` of a rejected query, so its sender still gets an answer."""
    try:
        payload = parse_json(text)  # the same bounds as decode: size, depth, digits, surrogates
    except MessageError:
        return ""
    rid = payload.get("request_id") if isinstance(payload, dict) else None
    return rid if isinstance(rid, str) and 0 < len(rid) <= 64 else ""


def main(args: list[str] | None = None) -> None:
    run_node(AirspaceNode, args)


if __name__ == "__main__":
    main()
