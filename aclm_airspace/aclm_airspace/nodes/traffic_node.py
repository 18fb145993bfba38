"""``traffic_node``: the live traffic picture from ADS-B receivers on this machine.

Inputs (each off when its parameter is 0 / empty): dump1090's SBS-1 text (``sbs_port``, TCP
30003) and Beast binary (``beast_port``, TCP 30005) on ``host`` (127.0.0.1), and MAVLink
``ADSB_VEHICLE`` from an autopilot link (``mavlink_url``, e.g. ``udpin:127.0.0.1:14560``).
Decoding, plausibility checks and age-out are :mod:`aclm_airspace.live`; the feeds run in
their own threads and hand observations over through a queue, drained by the publish timer.

Outputs, every ``publish_period_s``:

- ``traffic/tracks`` (``aclm/traffic_tracks/v1``, reliable, keep last 1): every airborne track
  with identity, position, altitude, velocity, age and source, and the drop counts of the
  feeds and of the track table (bad frames, CRC failures, absurd values, stale / aged out);
- ``traffic/markers`` (``visualization_msgs/MarkerArray``): a sphere per track and a 60 s
  velocity arrow, in ``marker_frame_id`` = local east/north/up metres about
  (``frame_lat0_deg``, ``frame_lon0_deg``) (the scenario frame's origin to overlay
  ``airspace/markers``; 0, 0 = the first track's position);
- ``traffic/state`` (latched ``aclm/node_state/v1``) and ``/diagnostics``: which inputs are
  connected. A receiver that is not running (no dump1090 on this machine) is not a failure:
  the node stays ready, publishes an empty picture and says "no ADS-B source connected" once
  (republished when a feed connects or drops), while the feed retries quietly.

``stamp``: ``arrival`` (live: observations are timed on receipt, the picture's clock is the
wall clock) or ``message`` (replays: the message times, and the picture's clock is the newest
message time seen).
"""
from __future__ import annotations

import math
import threading
import time
from collections import Counter, deque
from typing import Any

from geometry_msgs.msg import Point
from rclpy.node import Node
from std_msgs.msg import ColorRGBA, String
from visualization_msgs.msg import Marker, MarkerArray

from aclm_airspace.frames import LocalFrame
from aclm_airspace.live.feeds import MavlinkAdsbFeed, TcpFeed
from aclm_airspace.live.snapshot import tracks_message
from aclm_airspace.live.tracks import TrackTable
from aclm_msgs_json import PlanErrorCode, encode
from aclm_msgs_json.convert import ft_to_m
from aclm_msgs_json.ros.node_support import Diagnostics, NodeState, declare, run_node
from aclm_msgs_json.ros.qos import RELIABLE_QOS

_MAX_QUEUE = 100_000
#: feed counters that are not drops (traffic/tracks ``dropped`` counts data, not connection attempts)
_NOT_DROPS = frozenset(("lines", "messages", "connections", "connect_failures", "open_failures", "beast_frames",
                        "modes_adsb"))


class TrafficNode(Node):
    def __init__(self, **node_kwargs: Any) -> None:
        """``node_kwargs`` go to rclpy's Node (``context``, ``namespace``, ``parameter_overrides``)."""
        super().__init__("traffic", **node_kwargs)
        self.host = declare(self, "host", "127.0.0.1", "Host of the dump1090 TCP outputs (this machine only)")
        self.sbs_port = declare(self, "sbs_port", 30003, "SBS-1 BaseStation TCP port (0 = off)",
                                min_value=0, max_value=65535)
        self.beast_port = declare(self, "beast_port", 0, "Beast binary TCP port (0 = off; dump1090: 30005)",
                                  min_value=0, max_value=65535)
        self.mavlink_url = declare(self, "mavlink_url", "",
                                   "pymavlink URL of an autopilot link carrying ADSB_VEHICLE ('' = off), "
                                   "e.g. udpin:127.0.0.1:14560")
        self.stamp = declare(self, "stamp", "arrival",
                             "Observation clock: 'arrival' (live) or 'message' (replays keep the recording's clock)")
        self.max_age_s = declare(self, "max_age_s", 30.0, "Tracks without a position for longer are aged out, s",
                                 min_value=1.0, max_value=600.0)
        self.period_s = declare(self, "publish_period_s", 1.0, "Period of traffic/tracks and traffic/markers, s",
                                min_value=0.05, max_value=10.0)
        self.frame_id = declare(self, "marker_frame_id", "aclm_enu", "Frame of the markers (local ENU metres)")
        self.lat0 = declare(self, "frame_lat0_deg", 0.0, "Marker frame origin latitude (0, 0 = first track)",
                            min_value=-90.0, max_value=90.0)
        self.lon0 = declare(self, "frame_lon0_deg", 0.0, "Marker frame origin longitude", min_value=-180.0,
                            max_value=180.0)
        self.diag = Diagnostics(self)
        self.state = NodeState(self, "traffic/state")
        if self.stamp not in ("arrival", "message"):
            self.state.set("failed", False, f"stamp must be 'arrival' or 'message', got {self.stamp!r}",
                           PlanErrorCode.INVALID_MESSAGE)
            raise ValueError(f"stamp must be 'arrival' or 'message', got {self.stamp!r}")
        self.table = TrackTable(max_age_s=self.max_age_s)
        self._queue: deque = deque(maxlen=_MAX_QUEUE)
        self._overflow = 0
        self._lock = threading.Lock()
        self._newest_s = -math.inf
        self.frame = LocalFrame(self.lat0, self.lon0) if (self.lat0, self.lon0) != (0.0, 0.0) else None
        self.tracks_pub = self.create_publisher(String, "traffic/tracks", RELIABLE_QOS)
        self.marker_pub = self.create_publisher(MarkerArray, "traffic/markers", RELIABLE_QOS)
        self.feeds: list[Any] = []
        if self.sbs_port:
            self.feeds.append(TcpFeed("sbs", self.host, self.sbs_port, self._sink, self.stamp).start())
        if self.beast_port:
            self.feeds.append(TcpFeed("beast", self.host, self.beast_port, self._sink, self.stamp).start())
        if self.mavlink_url:
            self.feeds.append(MavlinkAdsbFeed(self.mavlink_url, self._sink).start())
        self.published = 0
        self._last_ids: set[int] = set()
        self.create_timer(self.period_s, self._publish)
        self._connected = ""
        self._report_inputs(0)

    def _sink(self, obs) -> None:
        """Called from the feed threads: queue the observation (bounded; overflow counted)."""
        with self._lock:
            if len(self._queue) == self._queue.maxlen:
                self._overflow += 1
            self._queue.append(obs)

    def _now(self) -> float:
        return time.time() if self.stamp == "arrival" else self._newest_s

    def _publish(self) -> None:
        with self._lock:
            batch = list(self._queue)
            self._queue.clear()
        for obs in batch:
            if self.stamp == "message" and math.isfinite(obs.t_s):
                self._newest_s = max(self._newest_s, obs.t_s)
            self.table.update(obs, self._now() if self.stamp == "arrival" else None)
        now = self._now()
        if not math.isfinite(now):
            self._report_inputs(0)
            return  # nothing received yet on the message clock: no picture time to publish
        self.table.age_out(now)
        tracks = self.table.airborne(now)
        dropped = Counter(self.table.dropped)
        for f in self.feeds:
            dropped.update({k: v for k, v in f.counts.items() if k not in _NOT_DROPS})
        if self._overflow:
            dropped["queue_overflow"] = self._overflow
        msg = tracks_message(tracks, max(now, 0.0), self.max_age_s, dict(dropped))
        self.tracks_pub.publish(encode(msg))
        self.marker_pub.publish(self._markers(tracks))
        self.published += 1
        self._report_inputs(len(tracks), accepted=self.table.accepted,
                            **{f"dropped_{k}": v for k, v in dropped.items()})

    def _report_inputs(self, n_tracks: int, **values: Any) -> None:
        """State and diagnostics from the feeds' status: no receiver is an empty picture, said once.

        ``traffic/state`` is republished only when a feed connects or disconnects (its ``info``
        changes); a receiver that is not running keeps the node ready and its picture empty.
        """
        statuses = [f.status() for f in self.feeds]
        live = [text for ok, text in statuses if ok]
        inputs = "; ".join(text for _, text in statuses) or "no input configured (sbs_port, beast_port, mavlink_url)"
        detail = f"reading {'; '.join(live)}" if live else f"no ADS-B source connected: empty traffic picture; {inputs}"
        failures = {f"{getattr(f, 'kind', 'mavlink')}_connect_failures": f.counts["connect_failures"]
                    for f in self.feeds if f.counts["connect_failures"]}
        self.diag.set("ok", f"{n_tracks} tracks; {detail}", tracks=n_tracks, inputs=inputs, **failures, **values)
        connected = ",".join(text.split(" ", 1)[0] for ok, text in statuses if ok) or "none"
        if connected != self._connected:  # logged on a change only: a missing receiver is one line, not a loop
            self._connected = connected
            self.get_logger().info(detail)
        self.state.set("active", True, detail, inputs=len(self.feeds), connected=connected)

    def _markers(self, tracks) -> MarkerArray:
        out = MarkerArray()
        if self.frame is None and tracks:
            self.frame = LocalFrame(tracks[0].lat_deg, tracks[0].lon_deg)
        stamp = self.get_clock().now().to_msg()
        ids: set[int] = set()
        for t in tracks:
            x, y = self.frame.to_local(t.lat_deg, t.lon_deg)
            z = ft_to_m(t.alt_ft)
            mid = int(t.icao24, 16)
            ids.add(mid)
            for ns, mtype in (("traffic_tracks", Marker.SPHERE), ("traffic_velocity", Marker.ARROW)):
                m = Marker(ns=ns, id=mid, type=mtype, action=Marker.ADD)
                m.header.frame_id, m.header.stamp = self.frame_id, stamp
                m.pose.orientation.w = 1.0
                m.color = ColorRGBA(r=1.0, g=0.85, b=0.0, a=0.9)
                m.text = t.callsign or t.icao24
                if mtype == Marker.SPHERE:
                    m.pose.position = Point(x=float(x), y=float(y), z=float(z))
                    m.scale.x = m.scale.y = m.scale.z = 500.0
                elif t.has_velocity:
                    v = t.ground_speed_kt * 0.514444 * 60.0
                    c = math.radians(t.course_deg)
                    m.scale.x, m.scale.y, m.scale.z = 80.0, 160.0, 160.0
                    m.points = [Point(x=float(x), y=float(y), z=float(z)),
                                Point(x=float(x + v * math.sin(c)), y=float(y + v * math.cos(c)),
                                      z=float(z + (t.vertical_rate_fpm or 0.0) * 0.3048))]
                else:
                    continue
                out.markers.append(m)
        for gone in self._last_ids - ids:
            for ns in ("traffic_tracks", "traffic_velocity"):
                out.markers.append(Marker(ns=ns, id=gone, action=Marker.DELETE))
        self._last_ids = ids
        return out

    def destroy_node(self) -> bool:
        for f in self.feeds:
            f.stop(timeout_s=1.0)
        return super().destroy_node()


def main(args: list[str] | None = None) -> None:
    run_node(TrafficNode, args)


if __name__ == "__main__":
    main()
