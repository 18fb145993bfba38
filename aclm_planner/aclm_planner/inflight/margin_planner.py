"""A planner like another one whose airframe plans with a given sink margin (the replan margin).

A replan plans with the sink margin the flight has measured
(:func:`~aclm_planner.inflight.sink_excess.replan_margin_ladder`), not the airframe's fixed one.
The margin is part of the airframe a :class:`~aclm_planner.planning.planner.Planner` is built
with, so a replan uses a copy of the flight's planner with that margin: same scenario, campaign,
runways and search options, no warm-up (it shares the process's compiled kernels: ~0.2 s to
build). Copies are cached per planner and margin (a hundredth: the ladder's resolution). No
planner input is added.
"""
from __future__ import annotations

from dataclasses import replace
from typing import Any

__all__ = ["planner_with_sink_margin"]

_CACHE: dict[tuple[int, float], Any] = {}


def planner_with_sink_margin(planner: Any, margin: float) -> Any:
    """``planner`` itself if it plans with ``margin`` (fraction of the sink) already, else the cached
    planner like it whose airframe's ``planning_sink_margin`` is ``margin``.

    Raises the airframe's ``AirframeError`` for a margin outside [0, MAX_PLANNING_SINK_MARGIN).
    """
    from aclm_planner.planning.planner import Planner

    if abs(planner.airframe.planning_sink_margin - margin) < 1e-9:
        return planner
    key = (id(planner), round(float(margin), 4))
    if key not in _CACHE:
        _CACHE[key] = Planner(planner.scenario, airframe=replace(planner.airframe, planning_sink_margin=float(margin)),
                              campaign=planner.campaign, runways=planner.runways,
                              search_options=planner.search.options, selection_options=planner.selection_options,
                              anytime=planner.anytime, warm=False)
    return _CACHE[key]
