"""planner_node's view of live traffic: the newest ``traffic/tracks``, and when a change matters.

No ROS import (payloads are plain dicts). :class:`TrafficWatch` keeps the newest picture;
:meth:`~TrafficWatch.picture` gives the planner a :class:`TrafficPicture` at a plan's start time
(None, with the reason, when there is no picture or its clock is more than ``max_age_s`` from
the plan's: a replay on a recording's clock, a dead receiver); :meth:`~TrafficWatch.conflict`
tells whether the newest picture breaks the last final plan's separation *from now on*: the hard
minimum now violated (from ``hard_after_s`` after now on), or the minima lost where that plan kept
them, however long the plan has been flown (the picture is predicted from now, on the plan's clock:
:meth:`TrafficPicture.retimed`). Replans are at least
``replan_interval_s`` apart, so a flickering track cannot keep the planner busy.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from aclm_airspace.live.prediction import TrafficPicture
from aclm_airspace.live.snapshot import tracks_from_message
from aclm_planner.validate import path_separation

__all__ = ["TrafficWatch", "FlownPlan"]


@dataclass(frozen=True)
class FlownPlan:
    """The final plan being flown: its path (local frame), start time (s, state stamp), the glide's
    ground-speed function, whether it kept the minima when planned, and its emergency id."""

    path: Any
    t_start_s: float
    ground_speed_kt: Any
    minima_kept: bool
    emergency_id: str


class TrafficWatch:
    def __init__(self, max_age_s: float = 10.0, replan_interval_s: float = 10.0):
        self.max_age_s, self.replan_interval_s = float(max_age_s), float(replan_interval_s)
        self.stamp_s: float | None = None
        self.tracks: list = []
        self.last_replan_s = -float("inf")

    def update(self, payload: dict) -> None:
        """Take a validated ``traffic_tracks`` payload."""
        self.stamp_s, self.tracks = tracks_from_message(payload)

    def picture(self, planner, t_ref_s: float) -> tuple[TrafficPicture | None, str]:
        """(picture at ``t_ref_s`` or None, why none / how many tracks)."""
        if self.stamp_s is None:
            return None, "no traffic picture received"
        gap = abs(t_ref_s - self.stamp_s)
        if gap > self.max_age_s:
            return None, (f"traffic picture {gap:.0f} s from the state's time (traffic_max_age_s "
                          f"{self.max_age_s:g}): unused")
        return planner.traffic_picture(self.tracks, t_ref_s), f"{len(self.tracks)} traffic tracks"

    def conflict(self, planner, plan: FlownPlan, now_s: float) -> str | None:
        """The reason to replan ``plan`` at ``now_s``, or None (also None within replan_interval_s)."""
        if now_s - self.last_replan_s < self.replan_interval_s:
            return None
        if self.stamp_s is None or abs(now_s - self.stamp_s) > self.max_age_s or not self.tracks:
            return None  # no picture, or one too old (or too new) to judge the plan by now
        # predicted from now, on the plan's clock (a plan flown for minutes is judged, not skipped
        # because its start is older than max_age_s; the uncertainty grows from now, not from its start)
        elapsed = max(0.0, now_s - plan.t_start_s)
        pic = planner.traffic_picture(self.tracks, now_s).retimed(elapsed)
        if not len(pic):
            return None
        sep = path_separation(plan.path.segments, pic, plan.ground_speed_kt, from_t_s=elapsed)
        if not sep.hard_kept:
            return "traffic now breaks the hard minimum of the plan being flown: " + sep.describe()
        if plan.minima_kept and not sep.minima_kept:
            return "traffic now comes within the minima of the plan being flown: " + sep.describe()
        return None
