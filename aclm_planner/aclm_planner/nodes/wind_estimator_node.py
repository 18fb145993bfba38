"""``wind_estimator_node``: the wind from the flight itself, on ``wind/estimate``.

Thin adapter around :class:`aclm_planner.inflight.wind_estimator.WindEstimator`. Every
``aircraft/state`` that carries ``heading_deg`` and ``ground_speed_mps`` (with the required
``airspeed_mps`` and ``course_deg``) is one sample; at most every ``publish_period_s`` the filtered
wind, its 1-sigma uncertainty and whether it has converged go out on ``wind/estimate``
(``aclm/wind_estimate/v1``, latched: a planner that starts late reads the newest at once).
States without heading or ground speed are skipped with one warning; a sample the filter
refuses (non-finite, time going back) is reported on ``/diagnostics`` and skipped.
"""
from __future__ import annotations

import time
from typing import Any

from rclpy.node import Node
from std_msgs.msg import String

from aclm_msgs_json import encode, make
from aclm_msgs_json.convert import kt_to_mps, mps_to_kt
from aclm_msgs_json.ros.node_support import Diagnostics, WarnOnce, declare, run_node
from aclm_msgs_json.ros.qos import LATCHED_QOS, STATE_QOS
from aclm_planner.inflight.wind_estimator import WindEstimator, WindSampleError
from aclm_planner.nodes.inputs import flight_clock_s
from aclm_planner.nodes.parameters import StateStream, declare_stream_parameters


class WindEstimatorNode(Node):
    def __init__(self, **node_kwargs: Any) -> None:
        """``node_kwargs`` go to rclpy's Node (``context``, ``namespace``, ``parameter_overrides``)."""
        super().__init__("wind_estimator", **node_kwargs)
        d = declare
        self.period_s = d(self, "publish_period_s", 1.0, "Publish wind/estimate at most this often, seconds",
                          min_value=0.05, max_value=60.0)
        self.estimator = WindEstimator(
            sample_std_kt=d(self, "sample_std_kt", 15.0, "Noise of one wind sample (gusts, sensors), kt, 1-sigma",
                            min_value=0.1, max_value=50.0),
            drift_kt_per_sqrt_s=d(self, "drift_kt_per_sqrt_s", 0.3,
                                  "Random-walk drift of the true wind, kt per sqrt(s)", min_value=0.001,
                                  max_value=10.0),
            converged_std_kt=d(self, "converged_std_kt", 2.5,
                               "Converged once the 1-sigma uncertainty per component is at most this, kt",
                               min_value=0.1, max_value=20.0),
            min_samples=d(self, "min_samples", 30, "Converged only after this many samples", min_value=1,
                          max_value=100000))
        self.max_future_stamp_s = declare_stream_parameters(self).max_future_stamp_s
        self._warn_once = WarnOnce(self)
        self._states = StateStream(self._warn_once, max_future_s=self.max_future_stamp_s)
        self.diag = Diagnostics(self)
        self.pub = self.create_publisher(String, "wind/estimate", LATCHED_QOS)
        self.create_subscription(String, "aircraft/state", self._on_state, STATE_QOS)
        self._last_pub = -1e9
        self.published = 0
        self.diag.set("warn", "no state with heading and ground speed yet")

    def _on_state(self, msg: String) -> None:
        state = self._states.accept(msg)
        if state is None:
            return
        if "heading_deg" not in state or "ground_speed_mps" not in state:
            self._warn_once("no_heading", "aircraft/state without heading_deg or ground_speed_mps: "
                            "no wind can be estimated from it")
            return
        try:
            # filtered on the vehicle's clock (a simulator may run faster than the wall clock); the
            # estimate is stamped with the state's wall-clock stamp, which planner_node ages it by
            est = self.estimator.update(flight_clock_s(state), mps_to_kt(float(state["ground_speed_mps"])),
                                        float(state["course_deg"]), mps_to_kt(float(state["airspeed_mps"])),
                                        float(state["heading_deg"]))
        except WindSampleError as exc:
            self.diag.set("warn", f"sample refused: {exc}")
            return
        now = time.monotonic()
        if now - self._last_pub < self.period_s:
            return
        self._last_pub = now
        self.pub.publish(encode(make("wind_estimate", source="wind_estimator", stamp_s=float(state["stamp_s"]),
                                     wind={"speed_mps": kt_to_mps(est.speed_kt), "from_deg": est.from_deg},
                                     std_mps=kt_to_mps(est.std_kt), samples=est.samples,
                                     converged=est.converged)))
        self.published += 1
        self.diag.set("ok" if est.converged else "warn",
                      f"wind {est.speed_kt:.1f} kt from {est.from_deg:.0f} deg +- {est.std_kt:.1f} kt"
                      + ("" if est.converged else " (not converged)"), samples=est.samples)


def main(args: list[str] | None = None) -> None:
    run_node(WindEstimatorNode, args)


if __name__ == "__main__":
    main()
