"""Deadline and multi-site driver: site ranking, Dubins baseline first, then the search.

``Planner(scenario, airframe, campaign).plan(state, wind, deadline_s=3.0, should_cancel=None,
on_provisional=None)``:

1. Input checks (never an exception): NaN / non-finite state, state outside the scenario
   region, wind beyond the glide model, deadline <= 0 -> no plan, the matching
   ``PlanErrorCode``; a start with Xi_n(s_0) > 0 or inside a prohibited polyhedron ->
   ``NEAR_PROHIBITED`` (-2).
2. Sites ranked by utility (:func:`aclm_planner.sites.selection.rank_sites`), whose reachability
   test is the only one: the planner plans to exactly the ranked sites; none ranked ->
   ``NO_REACHABLE_SITE`` with every site and its reason.
3. The minimum-risk Dubins baseline to the best site (or the first ranked site where it is
   valid), in milliseconds; if valid it is handed to ``on_provisional(result)`` at once.
4. The anytime search (:class:`AnytimeOptions`), best site first: the primary search tree and
   the portfolio's trees, each resumed after every goal for later, lower-risk goals; a rescue
   tree where none found a plan; then tail shortcuts of the best plan. Every goal is scored
   on the campaign objective and validated; each valid plan better than every earlier one
   goes to ``on_provisional`` as it appears. The improvement budget is counted in search pops
   (deterministic: the same state gives the same plan) with a wall-clock cap; alternates in
   descending utility only where no tree found a plan. Polled in chunks for the deadline and
   ``should_cancel()``.
5. Choice: the lower-risk **valid** candidate of {best search plan, Dubins path to the same
   site} on the campaign's objective (sigma_a; sigma_t in the joint campaign); ties go to
   the search. The other valid candidate is the ``alternative``.

Outcomes (values = reference exit flags): 0 best site, 1 alternate site (the search
succeeded at a later site), 2 Dubins fallback (the search failed everywhere or ran out of
time; the fallback goes to the **best** site, docs/ALGORITHM.md 3.10 [REC]), -1 no reachable
site / no Dubins path, -2 near prohibited airspace (start or every Dubins candidate),
-3 open list exhausted and no Dubins path. A plan is returned only if the validator
passed it (``error_code == NONE``).
"""
from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any, NamedTuple

from aclm_airspace.compiled import Scenario
from aclm_airspace.live.prediction import TrafficPicture
from aclm_msgs_json.error_codes import PlanErrorCode, PlanOutcome
from aclm_planner.glide.aircraft import Airframe, load_airframe
from aclm_planner.glide.base import GlideBase
from aclm_planner.glide.model import GlideModel, GlideModelError, Wind
from aclm_planner.paths import FlightPath
from aclm_planner.planning.build import build_problem, runway_geometry, to_local
from aclm_planner.planning.result import CandidatePath, PlanResult, TrafficVerdict, path_waypoints, traffic_verdict
from aclm_planner.planning.traffic_choice import FamilyChoice, separating_candidates
from aclm_planner.risk.metrics import RiskEvaluator
from aclm_planner.risk.traffic import TrafficCost
from aclm_planner.search.completion import completion_nodes
from aclm_planner.search.driver import GradientSearch, SearchOptions, SearchStatus
from aclm_planner.sites.runways import RunwayEnd
from aclm_planner.sites.selection import SelectionOptions, SiteRanking, SiteSelectionError, rank_sites
from aclm_planner.state import AircraftState
from aclm_planner.validate import path_separation, validate_plan

__all__ = ["Planner", "PlanResult", "CandidatePath", "AircraftState", "AnytimeOptions", "SINGLE_SHOT", "MarginPlan"]

#: failures that planning without the traffic cannot change (bad input, no site, cancelled)
_NOT_TRAFFIC_FAILURES = (PlanErrorCode.INVALID_MESSAGE, PlanErrorCode.STATE_OUTSIDE_REGION,
                         PlanErrorCode.WIND_OUT_OF_RANGE, PlanErrorCode.START_IN_PROHIBITED,
                         PlanErrorCode.NO_REACHABLE_SITE, PlanErrorCode.CANCELED)
SELECT_DT_S = 0.5  #: time step of the risk used to choose among Dubins candidates (final figures use 0.05 s)
#: dense step (ft) of the time profile of that choice (the final figures use 20 ft): the choice
#: only ranks candidates, and the profile, not the integral, was most of the baseline's time
SELECT_STEP_FT = 200.0
#: seconds of the deadline kept for the tree completion when no tree reached a goal (24
#: completions take ~0.1 s on an idle core)
COMPLETION_RESERVE_S = 0.3
#: share of the deadline the traffic-aware Dubins family may take (sites enumerated in rank
#: order until then; planning/traffic_choice.py), the rest is the search's. 0.3 cut the
#: enumeration short in 68 of 200 benchmark cases on a loaded machine, 6 of 18 failing ones then
#: had a member keeping the minima at a later site; in that run the search's plan kept the
#: minima in 17 of 200 (docs/traffic.md)
FAMILY_SHARE = 0.5
#: planning sink margins of the steeper traffic-aware families, tried in order (within the
#: family's share of the deadline) when no member at the airframe's margin keeps the minima. A
#: steeper planned glide is a shorter path flown at the same airspeeds, so it arrives earlier;
#: the guidance flies it down with flaps. By the traffic oracle on the benchmark's 83 failing
#: cases, 0.15 and 0.30 keep the minima in 6 more (as many as 0.10-0.30 every 0.05); 0.45 in 3
#: more, but flown in JSBSim (smooth air, 7 kt, 99 cases) a 0.45 plan crossed the threshold
#: 105-243 ft high, a 0.30 plan 54-72 ft (docs/traffic.md, "Steeper families")
TRAFFIC_SINK_MARGINS = (0.15, 0.30)


#: least deadline (s) a later margin of :meth:`Planner.plan_with_margins` gets
MIN_MARGIN_DEADLINE_S = 0.2


class MarginPlan(NamedTuple):
    """What :meth:`Planner.plan_with_margins` planned: the last ``result`` (valid if any margin
    gave a plan), the planning sink ``margin`` it was made with, the margins ``tried`` (as given,
    None for the planner's own) and the wall-clock ``elapsed_s`` of them all."""

    result: PlanResult
    margin: float
    tried: list
    elapsed_s: float


@dataclass(frozen=True)
class AnytimeOptions:
    """How the planner uses its time after the first search plan (anytime search).

    budget_pops : search pops (all runs of the call) after the first valid search plan, after
        which no further improvement is sought - the deterministic budget: the same state gives the
        same plan on any machine load, unless the wall-clock cap below ends it first.
    budget_s : wall-clock cap of the improvement, s after the call (and never past the
        deadline); before any search plan exists the search may use the whole deadline.
    continue_after_goal : keep popping the same search tree for later, lower-risk goals.
    max_goals_per_run : goals taken from one search tree at most.
    portfolio : further SearchOptions run at the same site, in order, while the budget lasts
        (and, if the first run failed, to find a search plan at all); None = the primary options
        with each of ``DEFAULT_PORTFOLIO_OVERRIDES``; () = none.
    rescue : SearchOptions overrides of the primary options, each run at a site where the
        primary (and portfolio) found no search plan, before the next site is tried; default:
        the look-ahead's prohibited rays as prunes (the code) - the two settings fail on
        different states.
    late_trees : portfolio trees that the shared improvement budget never reached (the trees
        before them kept finding goals, and each goal renews a tree's share) still run, each
        with one share (``budget_pops / (1 + len(portfolio))``) of its own, while the wall-clock
        cap allows. The trees of the shared budget find the same plans as without them; the
        tree completion and the tail shortcuts then start from the best of all trees.
    tail_shortcuts : cut points of the local refinement of the best search plan (its tail from a
        segment end replaced by the minimum-risk Dubins path from there); 0 = none.
    shortcut_keep : fraction of the plan's manoeuvre segments a tail shortcut keeps at least
        (0.5: the first half stays the search's own).
    completion_nodes : tree completion: this many nodes of a site's search trees are continued
        by the minimum-risk Dubins path from the node; 0 = none. Where no tree reached a goal at
        any ranked site it is the last resort before the Dubins fallback, at the fallback's site.
    completion_when : "always" (also as an improvement of the site's search plans, before the
        tail shortcuts; docs/benchmarks/plan_quality.md section 6) or "no_goal" (the last resort only).
    """

    budget_pops: int = 40000
    budget_s: float = 3.0
    continue_after_goal: bool = True
    max_goals_per_run: int = 64
    portfolio: tuple[SearchOptions, ...] | None = None
    tail_shortcuts: int = 8
    shortcut_keep: float = 0.5
    completion_nodes: int = 24
    completion_when: str = "always"
    rescue: tuple[tuple[tuple[str, Any], ...], ...] = ((("altitude_weight", "linear"),),)
    late_trees: bool = True

    def __post_init__(self) -> None:
        if not (math.isfinite(self.budget_s) and self.budget_s > 0):
            raise ValueError(f"AnytimeOptions.budget_s must be > 0 s, got {self.budget_s!r}")
        if self.budget_pops < 1:
            raise ValueError(f"AnytimeOptions.budget_pops must be >= 1, got {self.budget_pops!r}")
        if self.completion_nodes < 0 or self.completion_when not in ("no_goal", "always"):
            raise ValueError(f"AnytimeOptions: completion_nodes >= 0 and completion_when in ('no_goal', 'always') "
                             f"required, got {self.completion_nodes!r}, {self.completion_when!r}")
        if self.max_goals_per_run < 1:
            raise ValueError(f"AnytimeOptions.max_goals_per_run must be >= 1, got {self.max_goals_per_run!r}")


#: Default portfolio: the variants of the primary options that found the best plans where the
#: primary did not (issue 11 measurements, docs/benchmarks/plan_quality.md)
DEFAULT_PORTFOLIO_OVERRIDES: tuple[dict, ...] = ({"altitude_weight": "square"}, {"heuristic_scale": 0.5},
                                                 {"lookahead_dive": "code"}, {"heuristic_scale": 0.25})

#: One search, first goal only: the method as published (no anytime improvement).
SINGLE_SHOT = AnytimeOptions(budget_pops=1, budget_s=1e9, continue_after_goal=False, portfolio=(), tail_shortcuts=0,
                             rescue=(), completion_nodes=0)


class Planner:
    """Contingency landing planner for one scenario, airframe and campaign.

    Parameters
    ----------
    scenario : aclm_airspace Scenario (frame, grids, nofly, region, sites).
    airframe : name or Airframe for the polar-based GlideModel.
    campaign : "airspace" or "joint" (weights of docs/ALGORITHM.md 9.1).
    runways : runway ends to choose from (default: the scenario's site source).
    glide_factory : callable(Wind) -> glide model (default GlideModel(airframe, wind));
        e.g. ``lambda w: ReferenceGlideTables(ref_dir, w)`` for the paper's exact tables.
    search_options, selection_options : tunables.
    """

    def __init__(self, scenario: Scenario, airframe: str | Airframe = "c182_paper", campaign: str = "airspace", *,
                 runways: Sequence[RunwayEnd] | None = None, glide_factory: Callable[[Wind], GlideBase] | None = None,
                 search_options: SearchOptions | None = None, selection_options: SelectionOptions | None = None,
                 anytime: AnytimeOptions | None = None, warm: bool = True) -> None:
        self.scenario = scenario
        self.airframe = load_airframe(airframe) if isinstance(airframe, str) else airframe
        self.campaign = campaign
        self.search = GradientSearch(scenario, campaign, search_options)
        #: a glide model of the caller's (e.g. the paper's reference tables) carries its own sink: the
        #: airframe's planning margin does not reach it, so no copy with another margin is made
        self.own_glide_model = glide_factory is not None
        self.glide_factory = glide_factory or (lambda wind: GlideModel(self.airframe, wind))
        self.selection_options = selection_options
        self.anytime = anytime or AnytimeOptions()
        pf = self.anytime.portfolio
        self._portfolio = (tuple(replace(self.search.options, **o) for o in DEFAULT_PORTFOLIO_OVERRIDES)
                           if pf is None else tuple(pf))
        self.runways = list(runways) if runways is not None else _default_runways(scenario)
        self._glides: dict[tuple[float, float], GlideBase] = {}
        self._with_margin: dict[float, Planner] = {}
        self.ready = False
        if warm:
            self.warm_up()

    # -- set-up --------------------------------------------------------------------------------
    def glide(self, wind: Wind) -> GlideBase:
        key = (round(float(wind.speed_kt), 6), round(float(wind.from_deg), 6))
        if key not in self._glides:
            self._glides[key] = self.glide_factory(wind)
        return self._glides[key]

    def with_sink_margin(self, margin: float) -> Planner:
        """This planner if it plans with ``margin`` (a fraction of the sink) already, else a planner
        like it whose airframe's ``planning_sink_margin`` is ``margin``: same scenario, campaign,
        runways and options, no warm-up (the process's compiled kernels are shared; ~0.2 s to
        build), cached per margin (to 1e-4).

        The margin is part of the airframe a planner is built with, so an in-flight replan with the
        sink excess the flight has measured (:mod:`aclm_planner.inflight.sink_excess`) and the
        traffic-aware family's steeper glides (:data:`TRAFFIC_SINK_MARGINS`) plan with such a copy.
        Raises the airframe's ``AirframeError`` for a margin outside [0, MAX_PLANNING_SINK_MARGIN), and
        ValueError for a planner with its own glide model (``glide_factory``): a copy would plan with the
        airframe's polar instead, another model than the caller chose.
        """
        if abs(self.airframe.planning_sink_margin - margin) < 1e-9:
            return self
        if self.own_glide_model:
            raise ValueError(f"this planner plans with its own glide model ({self.glide_factory!r}), whose sink "
                             f"the airframe's planning margin does not change: no plan with sink margin {margin:g}")
        key = round(float(margin), 4)
        if key not in self._with_margin:
            self._with_margin[key] = Planner(
                self.scenario, airframe=replace(self.airframe, planning_sink_margin=float(margin)),
                campaign=self.campaign, runways=self.runways, search_options=self.search.options,
                selection_options=self.selection_options, anytime=self.anytime, warm=False)
        return self._with_margin[key]

    def plan_with_margins(self, state, wind: Wind, margins: Sequence[float | None], deadline_s: float = 3.0,
                          should_cancel: Callable[[], bool] | None = None, **kwargs) -> MarginPlan:
        """:meth:`plan` with each planning sink margin of ``margins`` in turn (a ladder, largest
        first; None: this planner's own) until one gives a valid plan or ``should_cancel()``.

        The margins share ``deadline_s``: the first has all of it, each later one what is left, at
        least :data:`MIN_MARGIN_DEADLINE_S` (a margin with no reachable site fails in ~0.05 s).
        ``kwargs`` go to every :meth:`plan` call. An empty ``margins`` is this planner's own margin.
        """
        t0 = time.perf_counter()
        ladder = list(margins) or [None]
        tried: list = []
        for margin in ladder:
            planner = self if margin is None else self.with_sink_margin(margin)
            left_s = max(MIN_MARGIN_DEADLINE_S, float(deadline_s) - (time.perf_counter() - t0)) if tried else deadline_s
            tried.append(margin)
            res = planner.plan(state, wind, deadline_s=left_s, should_cancel=should_cancel, **kwargs)
            if res.valid or (should_cancel is not None and should_cancel()):
                break
        return MarginPlan(res, float(planner.airframe.planning_sink_margin), tried, time.perf_counter() - t0)

    def warm_up(self) -> None:
        """Compile the numba kernels (cached on disk) and exercise every code path once."""
        from aclm_planner.planning.build import warm_up_kernels

        warm_up_kernels(self)
        self.ready = True

    # -- planning ------------------------------------------------------------------------------
    def plan(self, state: AircraftState | Sequence[float], wind: Wind, deadline_s: float = 3.0,
             should_cancel: Callable[[], bool] | None = None,
             on_provisional: Callable[[PlanResult], None] | None = None,
             runways: Sequence[RunwayEnd] | None = None,
             traffic: TrafficPicture | None = None, site_prior: str | None = None,
             prefer_site: str | None = None) -> PlanResult:
        """Plan from ``state`` (lat_deg, lon_deg, alt_ft, course_deg) in ``wind``; never raises.

        ``runways`` restricts this call to those runway ends (default: all of ``self.runways``), e.g.
        the one site a pilot chose; the ranking still decides whether it is reachable.
        ``traffic``: live traffic in the scenario's local frame with t = 0 at ``state``
        (:meth:`traffic_picture`); its separation cost joins the search and the choice, the
        validator checks the hard minimum, and the result's ``traffic`` reports the separation.
        ``site_prior``: a runway-end label (e.g. a coverage table's precomputed site) tried first
        when the live ranking finds it reachable - a prior only: the live ranking decides which
        sites exist, and the plan is made and validated from the live state. With a prior, the
        site tried first (and the Dubins fallback's site) is the prior's; ``outcome`` stays relative
        to the live ranking. ``result.prior`` reports it: site, reachable, live_best, agreed (the
        prior is the live ranking's best site), chosen.
        ``prefer_site`` (a site label, e.g. ``"KDCA 22"``): an in-flight replan keeps its site if it
        is still reachable - the same mechanism as ``site_prior`` (which wins if both are given).
        """
        t0 = time.perf_counter()
        sites = self.runways if runways is None else list(runways)
        try:
            site_prior = site_prior or prefer_site
            res = self._plan(state, wind, deadline_s, should_cancel, on_provisional, t0, sites, traffic, site_prior)
            if traffic is not None and len(traffic) and res.chosen is None and res.outcome is not None \
                    and res.error_code not in _NOT_TRAFFIC_FAILURES:
                res = self._without_traffic(state, wind, deadline_s, should_cancel, on_provisional, t0, sites,
                                            traffic, res, site_prior)
        except Exception as exc:  # the last line of defence: a status, never an exception
            res = PlanResult(None, PlanErrorCode.UNKNOWN, f"internal planner error: {type(exc).__name__}: {exc}")
        res.planning_time_s = time.perf_counter() - t0
        res.wind = wind if isinstance(wind, Wind) else None
        return res

    def _without_traffic(self, state, wind, deadline_s, should_cancel, on_provisional, t0, runways, traffic,
                         refused, site_prior=None):
        """No plan keeps the hard traffic minimum: plan as if there were no traffic (same deadline,
        counted from the first call: the Dubins baseline comes in milliseconds) rather than leave the
        aircraft without a plan; the result says so and gives that plan's separation."""
        res = self._plan(state, wind, deadline_s, should_cancel, on_provisional, t0, runways, None, site_prior)
        if res.chosen is None or res.chosen.path is None:
            res.traffic = refused.traffic
            return res
        sep = path_separation(res.chosen.path.segments, traffic, self.glide(wind).ground_speed_kt)
        res.traffic = TrafficVerdict(sep, False, "separation not achievable: no path keeps the hard minimum "
                                                 f"({refused.message[:300]}); plan made without the traffic: "
                                                 + sep.describe()
                                     + (f"; {refused.traffic_family['summary']}" if refused.traffic_family else ""))
        res.traffic_family = refused.traffic_family
        res.message = "traffic: no plan keeps the hard minimum, planned without it; " + res.message
        return res

    def traffic_picture(self, tracks, t_ref_s: float, **kwargs) -> TrafficPicture:
        """The :class:`TrafficPicture` of ``tracks`` (aclm_airspace.live Track list) at ``t_ref_s``
        in this planner's frame (``kwargs``: ``errors``, ``minima``)."""
        return TrafficPicture.from_tracks(list(tracks), self.scenario.frame.to_local, t_ref_s, **kwargs)

    def _plan(self, state, wind, deadline_s, should_cancel, on_provisional, t0, runways, traffic=None,
              site_prior=None) -> PlanResult:
        try:
            lat, lon, alt, crs = AircraftState.of(state)
        except (TypeError, ValueError) as exc:
            return PlanResult(None, PlanErrorCode.INVALID_MESSAGE, f"state is not (lat, lon, alt_ft, course): {exc}")
        if not all(math.isfinite(v) for v in (lat, lon, alt, crs)):
            return PlanResult(None, PlanErrorCode.INVALID_MESSAGE, f"state has non-finite values {lat, lon, alt, crs}")
        if not (isinstance(deadline_s, (int, float)) and math.isfinite(deadline_s) and deadline_s > 0):
            return PlanResult(None, PlanErrorCode.TIMEOUT, f"deadline {deadline_s!r} s leaves no time to plan")
        reg = getattr(self.scenario, "region", None)
        if reg is not None and not reg.contains(lat, lon):
            return PlanResult(None, PlanErrorCode.STATE_OUTSIDE_REGION,
                              f"state ({lat:.5f}, {lon:.5f}) outside the scenario region")
        if not isinstance(wind, Wind):
            return PlanResult(None, PlanErrorCode.INVALID_MESSAGE, f"wind must be a Wind, got {type(wind).__name__}")
        try:
            glide = self.glide(wind)
        except (GlideModelError, ValueError) as exc:
            return PlanResult(None, PlanErrorCode.WIND_OUT_OF_RANGE, str(exc))
        deadline = t0 + float(deadline_s)
        x0, y0 = to_local(self.scenario.frame, lat, lon)
        _, xi0 = self.search.packed.cost(x0, y0, alt)
        inside = bool(self.scenario.nofly.contains(lat, lon, alt)) if self.scenario.nofly is not None else False
        if xi0 > 0.0 or inside:
            return PlanResult(PlanOutcome.NEAR_PROHIBITED, PlanErrorCode.START_IN_PROHIBITED,
                              f"start {'inside' if inside else 'within the buffer of'} prohibited airspace "
                              f"(Xi_n = {xi0:.2f}); no plan")
        try:
            ranking = self._rank(lat, lon, alt, crs, glide, runways)
        except SiteSelectionError as exc:
            return PlanResult(None, exc.error_code, str(exc))
        dropped = [(s.label, s.reason) for s in ranking.unreachable]
        if not ranking.ranked:
            return PlanResult(PlanOutcome.UNREACHABLE, PlanErrorCode.NO_REACHABLE_SITE,
                              f"{ranking.message}; every site: " + "; ".join(f"{lab} {why}" for lab, why in dropped),
                              dropped=dropped)
        prior = _apply_prior(ranking, site_prior)
        if prior is not None:
            ranking = prior.ranking
        ev = RiskEvaluator(self.scenario, glide.ground_speed_kt,
                           traffic=None if traffic is None else TrafficCost(traffic))
        start = (lat, lon, alt, crs)
        best = ranking.ranked[0]
        baseline, base_k = self._first_dubins(ranking.ranked, start, glide, ev)
        callback_errors: list[str] = []
        on_provisional = _guarded(on_provisional, callback_errors)
        self._provisional_baseline(on_provisional, baseline, ranking.ranked[base_k], t0, wind)
        family = None
        if traffic is not None and len(traffic):  # the Dubins family ranked by separation (traffic_choice)
            family = self._separating_family(ranking, start, glide, ev, traffic, wind, runways,
                                             t0 + FAMILY_SHARE * float(deadline_s))
            if family.best is not None and _separation_key(family.best[0], self.campaign) < _separation_key(
                    baseline, self.campaign):
                baseline, base_k = family.best[0], ranking.ranked.index(family.best[1])
                self._provisional_baseline(on_provisional, baseline, family.best[1], t0, wind)
        improve = _Improver(self, start, glide, ev, t0, on_provisional, baseline)
        statuses, expansions, stop_reason = [], 0, ""
        found, found_k = None, -1
        primary = self.search.options
        variants = (primary, *self._portfolio)
        rescues = tuple(replace(primary, **dict(r)) for r in self.anytime.rescue)
        budget_end = t0 + min(float(deadline_s), self.anytime.budget_s)
        # the trees stop early enough to leave the tree completion its time (the last resort)
        search_deadline = (max(t0 + 0.5 * float(deadline_s), deadline - COMPLETION_RESERVE_S)
                           if self.anytime.completion_nodes > 0 else deadline)
        fallback_runs: tuple | None = None
        for k, site in enumerate(ranking.ranked):
            problem = build_problem(self.scenario.frame, start, site, glide)
            portfolio_queued = False
            # the primary tree; where it finds nothing, the rescue trees; once a plan exists, the
            # portfolio's trees (improvement only: a site without a plan costs at most 1 + rescues trees)
            queue = [("", primary)] + [("rescue", o) for o in rescues]
            n_tree, runs = 0, []
            while queue:
                kind, opts = queue.pop(0)
                if kind == "rescue" and improve.search is not None:
                    continue
                cap = None
                if kind == "variant" and improve.spent(budget_end):
                    if not self.anytime.late_trees or time.perf_counter() >= budget_end:
                        break
                    kind, cap = "late", self._tree_share_pops  # a tree the budget never reached: one share
                run = self.search.start(problem, opts, traffic=ev.traffic)
                runs.append(run)
                status, reason = self._drive(run, improve, site, problem, search_deadline, budget_end,
                                             should_cancel, cap_pops=cap)
                expansions += run.expansions
                label = f"{site.label} ({kind} {n_tree})" if kind else site.label
                statuses.append((label, f"{len(run.goals)} goals" if run.goals else status, run.expansions))
                n_tree += 1
                if reason:
                    stop_reason = reason
                    break
                if improve.search is not None and not portfolio_queued:
                    queue += [("variant", o) for o in variants[1:]]
                    portfolio_queued = True
            if k == base_k:  # only the fallback's site is kept (a node store is ~10 MB per tree)
                fallback_runs = (site, problem, runs)
            if (improve.search is not None and not stop_reason and self.anytime.completion_nodes > 0
                    and self.anytime.completion_when == "always"):
                improve.complete(runs, site, problem, self.anytime.completion_nodes, budget_end)
            if improve.search is not None:
                if self.anytime.tail_shortcuts > 0 and time.perf_counter() < budget_end:  # not a pop budget
                    improve.refine(site, problem, self.anytime.tail_shortcuts, budget_end)
                found, found_k = improve.search, k
                break
            if stop_reason:
                break
        if (found is None and stop_reason != "cancelled" and fallback_runs is not None
                and self.anytime.completion_nodes > 0):
            # no tree reached a goal anywhere: complete the trees of the site the Dubins fallback
            # would fly to, so the fallback is the better of the completions and the baseline there
            site, problem, runs = fallback_runs
            improve.complete(runs, site, problem, self.anytime.completion_nodes, deadline)
            if improve.search is not None:
                found, found_k = improve.search, base_k
                statuses.append((f"{site.label} (completion)", "completed", 0))
        if stop_reason == "cancelled":
            return PlanResult(None, PlanErrorCode.CANCELED, "planning cancelled", baseline=baseline, site=best,
                              expansions=expansions, search_status=statuses)
        if found is None and improve.invalid is not None:
            found = improve.invalid
        res = self._decide(ranking, baseline, base_k, found, found_k, statuses, expansions, stop_reason, start,
                           glide, ev)
        if family is not None and family.best is not None:
            res = _prefer_separation(res, *family.best, self.campaign)
        res.trace, res.dropped = improve.trace, dropped
        if traffic is not None:
            res.traffic = traffic_verdict(res, traffic)
            if family is not None:
                res.traffic_family = family.as_dict()
                steeper_chosen = family.best is not None and res.chosen is family.best[0] and family.sink_margin
                if not res.traffic.minima_kept or steeper_chosen:  # the family's count is part of the reason
                    res.traffic = replace(res.traffic, reason=f"{res.traffic.reason}; {family.describe()}")
        if prior is not None:
            res.prior = prior.report(res)
        if callback_errors:  # reported, never silently dropped; the plan itself is unaffected
            res.message += f"; {len(callback_errors)} on_provisional call(s) raised, first: {callback_errors[0]}"
        return res

    def _rank(self, lat: float, lon: float, alt: float, crs: float, glide: GlideBase, runways) -> SiteRanking:
        """:func:`rank_sites` of ``runways`` from the state in ``glide``, in the scenario's region, with
        this planner's selection options; raises its ``SiteSelectionError``."""
        kwargs = {"options": self.selection_options} if self.selection_options is not None else {}
        return rank_sites(lat, lon, alt, glide, runways, course_deg=crs, region=getattr(self.scenario, "region", None),
                          **kwargs)

    def _separating_family(self, ranking: SiteRanking, start, glide, ev, traffic: TrafficPicture, wind: Wind,
                           runways, deadline: float) -> FamilyChoice:
        """The traffic-aware Dubins family (:func:`separating_candidates`) at the ranked sites; while
        none of its members keeps the minima and ``deadline`` (perf_counter) allows, the family
        again planned with each steeper glide of :data:`TRAFFIC_SINK_MARGINS` (its own ranking:
        fewer sites are reachable). The first steeper family whose chosen member keeps the minima
        provides ``best`` (its site as ranked here); the counts stay the first family's, the
        steeper ones are in ``steeper``."""
        family = separating_candidates(self, ranking.ranked, start, glide, ev, traffic, self.campaign,
                                       deadline=deadline)
        steeper = []
        lat, lon, alt, crs = start
        for margin in TRAFFIC_SINK_MARGINS:
            if family.n_minima_kept or time.perf_counter() >= deadline or self.own_glide_model:
                break  # (a glide model of the caller's has no margin to steepen: with_sink_margin)
            if margin <= self.airframe.planning_sink_margin:
                continue
            steep = self.with_sink_margin(margin)
            g = steep.glide(wind)
            try:
                ranked = self._rank(lat, lon, alt, crs, g, runways).ranked
            except SiteSelectionError:
                break
            fam = separating_candidates(steep, ranked, start, g, RiskEvaluator(self.scenario, g.ground_speed_kt,
                                                                               traffic=TrafficCost(traffic)),
                                        traffic, self.campaign, deadline=deadline,
                                        note=f"; planned with sink margin {margin:.2f}: an earlier arrival")
            steeper.append((margin, fam.n_sites, fam.n_members, fam.n_minima_kept))
            best = fam.best
            sep = best[0].validity.separation if best is not None else None
            if best is not None and sep is not None and sep.minima_kept:
                site = next((s for s in ranking.ranked if s.label == best[1].label), None)
                if site is not None:  # a site reachable with a steeper glide is reachable without
                    return replace(family, best=(best[0], site), steeper=tuple(steeper), sink_margin=margin,
                                   elapsed_s=family.elapsed_s + fam.elapsed_s)
            family = replace(family, elapsed_s=family.elapsed_s + fam.elapsed_s)
        return replace(family, steeper=tuple(steeper))

    @staticmethod
    def _provisional_baseline(on_provisional, baseline, site, t0, wind) -> None:
        """Hand a valid Dubins baseline to ``on_provisional`` (the plan to fly while the search runs)."""
        if baseline is not None and baseline.valid and on_provisional is not None:
            on_provisional(PlanResult(_site_outcome(site), PlanErrorCode.NONE, "provisional Dubins baseline",
                                      chosen=baseline, baseline=baseline, site=site,
                                      method_reason="provisional: the Dubins baseline while the search runs",
                                      planning_time_s=time.perf_counter() - t0, wind=wind))

    def _first_dubins(self, ranked, start, glide, ev) -> tuple[CandidatePath | None, int]:
        """The Dubins baseline at the best site, or at the first ranked site where it is valid.

        Every ranked site is reachable (the ranking's Dubins test), so a baseline that fails at
        the best site (prohibited airspace on every word, or refused by the validator) moves
        on down the ranking rather than giving up on a reachable runway. Returns (candidate,
        its index in ``ranked``); the best site's (possibly invalid) candidate if none is valid.
        """
        first = self._dubins(ranked[0], start, glide, ev)
        if first is not None and first.valid:
            return first, 0
        for k, site in enumerate(ranked[1:], start=1):
            cand = self._dubins(site, start, glide, ev)
            if cand is not None and cand.valid:
                return cand, k
        return first, 0

    @property
    def _tree_share_pops(self) -> int:
        """One tree's share of the improvement budget: budget_pops / (1 + len(portfolio))."""
        return self.anytime.budget_pops // (1 + len(self._portfolio))

    def _drive(self, run, improve, site, problem, deadline, budget_end, should_cancel,
               cap_pops: int | None = None) -> tuple[str, str]:
        """Run one search to completion, the budget or the deadline; hand every goal to ``improve``.

        Returns (final status name, stop reason: "" | "deadline" | "cancelled"). After a goal the
        run resumes (anytime) while the final-plan budget lasts; before any search plan exists
        the search may use the whole deadline. ``cap_pops``: a late tree's own pop budget, in
        place of the shared one (the wall-clock cap still holds).
        """
        chunk, goals_left = self.search.options.chunk_pops, self.anytime.max_goals_per_run
        done_before = improve.pops
        share = self._tree_share_pops

        def spent() -> bool:
            if cap_pops is None:
                return improve.spent(budget_end)
            return run.expansions >= cap_pops or time.perf_counter() >= budget_end

        while True:
            status = run.advance(chunk)
            improve.pops = done_before + run.expansions
            if status == SearchStatus.GOAL:
                improve.offer(run, site, problem)
                goals_left -= 1
                # each tree of the portfolio gets an equal share of the improvement budget
                limit = run.expansions + share if cap_pops is None else cap_pops
                if not (self.anytime.continue_after_goal and goals_left > 0 and not spent()
                        and run.resume(pop_limit=limit)):
                    return "goal", ""
                continue
            if status != SearchStatus.RUNNING:
                return status.label, ""
            if should_cancel is not None and should_cancel():
                return "cancelled", "cancelled"
            if time.perf_counter() >= deadline:
                return "deadline", "deadline"
            if improve.search is not None and spent():
                return "budget", ""

    def _decide(self, ranking, baseline, base_k, found, found_k, statuses, expansions, stop_reason, start, glide, ev):
        obj = self.campaign
        ranked = ranking.ranked
        trail = "; ".join(f"{lab}: {st} after {n} expansions" for lab, st, n in statuses)
        if found is not None and found.valid:
            site = ranked[found_k]
            dub = baseline if found_k == base_k else self._dubins(site, start, glide, ev)
            cands = [c for c in (found, dub) if c is not None and c.valid and math.isfinite(c.risk.objective(obj))]
            chosen = min(cands, key=lambda c: (c.risk.objective(obj), c.method != "search"))
            other = next((c for c in cands if c is not chosen), None)
            outcome = _site_outcome(site)
            name = ("sigma_t" if obj == "joint" else "sigma_a") + (" + traffic cost" if ev.traffic is not None
                                                                    and len(ev.traffic) else "")
            why = (f"{chosen.method} has the lower {name} ({chosen.risk.objective(obj):.2f} s vs "
                   f"{other.risk.objective(obj):.2f} s)" if other else f"only valid candidate: {chosen.method}")
            return PlanResult(outcome, PlanErrorCode.NONE, f"{site.label}: {why}", chosen=chosen, alternative=other,
                              baseline=dub, search=found, site=site, method_reason=why, expansions=expansions,
                              search_status=statuses)
        # no valid search path (limit, exhausted, deadline, or refused by the validator): Dubins fallback
        why = f"search failed ({trail or stop_reason})"
        if found is not None:
            why += f"; its path was rejected by the validator ({', '.join(found.validity.failed())})"
        base_site = ranked[base_k]
        if baseline is not None and baseline.valid and math.isfinite(baseline.risk.objective(obj)):
            return PlanResult(PlanOutcome.DUBINS_FALLBACK, PlanErrorCode.NONE,
                              f"{base_site.label}: Dubins fallback; {why}", chosen=baseline, baseline=baseline,
                              search=found, site=base_site, method_reason=f"Dubins fallback: {why}",
                              expansions=expansions, search_status=statuses)
        dub_msg = baseline.reason if baseline is not None else "no Dubins solution"
        all_prohibited = baseline is not None and math.isinf(baseline.risk.sigma_a_s)
        refused = baseline is not None and not all_prohibited and not baseline.valid
        if refused:
            dub_msg += f" (refused by the validator: {', '.join(baseline.validity.failed())})"
        if stop_reason == "deadline":
            code, outcome = PlanErrorCode.TIMEOUT, PlanOutcome.UNREACHABLE
        elif all_prohibited or "prohibited" in dub_msg:
            code, outcome = PlanErrorCode.NO_VALID_PATH, PlanOutcome.NEAR_PROHIBITED
        elif statuses and all(st == "open_list_exhausted" for _, st, _ in statuses):
            code, outcome = PlanErrorCode.OPEN_LIST_EXHAUSTED, PlanOutcome.OPEN_LIST_EXHAUSTED
        elif refused:
            code, outcome = PlanErrorCode.VALIDATION_FAILED, PlanOutcome.UNREACHABLE
        else:
            code, outcome = PlanErrorCode.NO_VALID_PATH, PlanOutcome.UNREACHABLE
        tried = ", ".join(s.label for s in ranked)
        return PlanResult(outcome, code, f"no valid plan to any of the {len(ranked)} reachable sites ({tried}): "
                          f"{why}; Dubins: {dub_msg}", baseline=baseline, search=found, site=base_site,
                          expansions=expansions, search_status=statuses)

    def _dubins(self, site, start, glide, ev) -> CandidatePath | None:
        from aclm_planner.dubins.baseline import min_risk_dubins

        problem = build_problem(self.scenario.frame, start, site, glide)
        obj = self.campaign
        res = min_risk_dubins(problem, _selection_risk(ev, obj))
        if res.path is None:
            return None if not res.candidates else CandidatePath(
                "dubins", None, _inf_risk(), _no_report(res.reason), res.reason, site.label)
        return self._candidate("dubins", res.path, site, problem, start, glide, ev, res.reason)

    def _candidate(self, method, path, site, problem, start, glide, ev, reason) -> CandidatePath:
        risk = ev.metrics(path.manoeuvre().segments, traffic_segments=path.segments)
        report = validate_plan(path, start=(problem.x0_ft, problem.y0_ft, problem.chi0_deg, problem.h0_ft),
                               runway=runway_geometry(problem), turn_radius_ft=glide.turn_radius_ft,
                               v_bg_kt=glide.v_bg_kt, v_fe_kt=glide.v_fe_kt, gamma_bg_deg=glide.gamma_bg_deg,
                               gamma_fe_deg=glide.gamma_fe_deg, gamma_ref_deg=glide.gamma_ref_deg,
                               scenario=self.scenario,
                               traffic=None if ev.traffic is None else ev.traffic.picture,
                               ground_speed_kt=glide.ground_speed_kt)
        wps = path_waypoints(path, self.scenario.frame, glide.ground_speed_kt)
        return CandidatePath(method, path, risk, report, reason, site.label, wps)


class _Improver:
    """The best search candidate of one ``plan()`` call; publishes every strictly better valid plan.

    A goal is scored on the campaign objective first (one compiled risk integral); only a goal
    that beats the best search plan so far is built into a full candidate and validated. A
    valid one that also beats every plan published so far (the Dubins baseline included) goes
    to ``on_provisional`` at once. ``trace`` lists (seconds since the call, method, objective)
    of each plan that became the best, for the budget curve of the benchmark.
    """

    def __init__(self, planner, start, glide, ev, t0, on_provisional, baseline):
        self.planner, self.start, self.glide, self.ev = planner, start, glide, ev
        self.t0, self.on_provisional, self.baseline = t0, on_provisional, baseline
        obj = planner.campaign
        base_ok = baseline is not None and baseline.valid and math.isfinite(baseline.risk.objective(obj))
        self.published = baseline.risk.objective(obj) if base_ok else math.inf
        self.trace: list[tuple[float, str, float]] = []
        if base_ok:
            self.trace.append((time.perf_counter() - t0, "dubins", self.published))
        self.search: CandidatePath | None = None
        self.search_obj = math.inf
        self.invalid: CandidatePath | None = None
        self.pops = 0  # search pops so far, all runs
        self.first_plan_pops: int | None = None  # pops when the first valid search plan was found

    def spent(self, budget_end: float) -> bool:
        """The improvement budget is used up: pops since the first search plan (deterministic) or
        the wall-clock cap."""
        if self.first_plan_pops is None:
            return time.perf_counter() >= budget_end
        return (self.pops - self.first_plan_pops >= self.planner.anytime.budget_pops
                or time.perf_counter() >= budget_end)

    def offer(self, run, site, problem) -> None:
        self._consider(run.path(), site, problem,
                       f"gradient-guided search, goal {len(run.goals)} after {run.expansions} expansions")

    def refine(self, site, problem, n_cuts: int, budget_end: float) -> None:
        """Tail shortcuts of the best search plan: keep its first segments, fly the rest as the
        minimum-risk Dubins path from there (a local optimisation of the found path).

        Cut points are segment ends after the first ``shortcut_keep`` of the manoeuvre's segments
        (so that much of the plan stays the search's own; a cut near the start would make it a
        Dubins path from almost s_0), ``n_cuts`` of them spread evenly; each variant is scored and
        validated like a goal.
        """
        best = self.search
        assert best is not None and best.path is not None  # refine() follows an offered goal
        segs = best.path.manoeuvre().segments
        first = max(1, math.ceil(len(segs) * self.planner.anytime.shortcut_keep))
        if len(segs) - first < 1:
            return
        step = max(1, (len(segs) - first) // n_cuts)
        for i in range(len(segs) - 1, first - 1, -step):
            if time.perf_counter() >= budget_end:
                return
            self._with_dubins_tail(segs[:i], site, problem, dict(best.path.meta, tail_shortcut_segment=i),
                                   f"{best.reason}; tail from segment {i} by the minimum-risk Dubins")

    def complete(self, runs, site, problem, n_nodes: int, budget_end: float) -> None:
        """Tree completion where no search tree reached a goal: the search's own path to each of
        ``n_nodes`` promising tree nodes, then the minimum-risk Dubins path from that node
        (analytic expansion, in the spirit of Nav2's hybrid A*). Nodes are chosen by
        :func:`completion_nodes` over every tree of the site; each joined path is scored and
        validated like a goal.
        """
        for run_i, run in enumerate(runs):
            poses, g = run.node_poses()
            for node in completion_nodes(poses, g, problem, max(1, n_nodes // len(runs))):
                if time.perf_counter() >= budget_end:
                    return
                b = run.prefix(int(node))
                meta = {"completed_from_node": int(node), "tree": run_i, "expansions": run.expansions,
                        "nodes": len(b.segments)}
                self._with_dubins_tail(tuple(b.segments), site, problem, meta,
                                       f"search tree {run_i} to node {int(node)} ({run.expansions} expansions, no "
                                       f"goal), then the minimum-risk Dubins")

    def _with_dubins_tail(self, head, site, problem, meta: dict, reason: str) -> None:
        """``head`` (segments from s_0) continued by the minimum-risk Dubins path from its end."""
        from aclm_planner.dubins.baseline import min_risk_dubins

        if head:  # the tail starts where the head ends, at the head's airspeed (energy-true)
            x, y, c, h = head[-1].end()
            sub = replace(problem, x0_ft=x, y0_ft=y, chi0_deg=c, h0_ft=h, airspeed0_kt=head[-1].airspeed_kt)
        else:
            sub = problem
        tail = min_risk_dubins(sub, _selection_risk(self.ev, self.planner.campaign)).path
        if tail is None:
            return
        word = tail.meta.get("candidate", "")
        joined = FlightPath(tuple(head) + tuple(tail.segments), "search", len(head) + tail.approach_index,
                            dict(meta, tail=word))
        self._consider(joined, site, problem, f"{reason} ({word})")

    def _consider(self, path, site, problem, reason: str) -> None:
        obj = self.ev.objective(path.manoeuvre().segments, self.planner.campaign, traffic_segments=path.segments)
        if not obj < self.search_obj:
            return
        cand = self.planner._candidate("search", path, site, problem, self.start, self.glide, self.ev, reason)
        if not cand.valid:
            if self.invalid is None:
                self.invalid = cand
            return
        self.search, self.search_obj = cand, obj
        if self.first_plan_pops is None:
            self.first_plan_pops = self.pops
        if obj < self.published:
            self.published = obj
            self.trace.append((time.perf_counter() - self.t0, "search", obj))
            if self.on_provisional is not None:
                outcome = _site_outcome(site)
                why = f"provisional: search plan {obj:.2f} s, better than every earlier plan"
                self.on_provisional(PlanResult(outcome, PlanErrorCode.NONE, why, chosen=cand,
                                               alternative=self.baseline, baseline=self.baseline, search=cand,
                                               site=site, method_reason=why,
                                               planning_time_s=time.perf_counter() - self.t0, wind=self.glide.wind))


def _separation_key(cand: CandidatePath | None, campaign: str) -> tuple:
    """Order of candidates under traffic: valid first, then minima kept, hard minimum kept, objective."""
    if cand is None or not cand.valid:
        return (1, 1, 1, math.inf)
    sep = cand.validity.separation
    kept, hard = (sep.minima_kept, sep.hard_kept) if sep is not None else (True, True)
    return (0, int(not kept), int(not hard), cand.risk.objective(campaign))


def _prefer_separation(res: PlanResult, family_best: CandidatePath, site, campaign: str) -> PlanResult:
    """The traffic-aware Dubins candidate instead of the chosen plan when it keeps more separation
    (minima kept where the chosen plan loses them, or the hard minimum): separation before
    sigma_a; the chosen plan becomes the alternative."""
    if res.error_code == PlanErrorCode.CANCELED or \
            _separation_key(family_best, campaign)[:3] >= _separation_key(res.chosen, campaign)[:3]:
        return res
    why = (f"traffic-aware Dubins keeps more separation than the {res.chosen.method} plan "
           f"({family_best.risk.objective(campaign):.2f} s vs {res.chosen.risk.objective(campaign):.2f} s)"
           if res.chosen is not None else "traffic-aware Dubins: the only valid candidate")
    return replace(res, outcome=_site_outcome(site), error_code=PlanErrorCode.NONE, message=f"{site.label}: {why}",
                   chosen=family_best, alternative=res.chosen, baseline=family_best, site=site, method_reason=why)


def _site_outcome(site) -> PlanOutcome:
    """BEST_SITE for the live ranking's first site (rank 1), else ALTERNATE_SITE - also when a
    site prior made another site the first one tried."""
    return PlanOutcome.BEST_SITE if getattr(site, "rank", None) in (None, 1) else PlanOutcome.ALTERNATE_SITE


@dataclass
class _Prior:
    """A site prior applied to one ranking (``Planner.plan(site_prior=...)``)."""

    label: str
    live_best: str  # the live ranking's best site, before the prior
    reachable: bool  # the prior's site is among the live reachable sites
    ranking: SiteRanking  # the ranking with the prior's site moved first

    def report(self, res: PlanResult) -> dict:
        chosen = res.site.label if res.valid and res.site is not None else ""
        return {"site": self.label, "reachable": self.reachable, "live_best": self.live_best,
                "agreed": self.label == self.live_best, "chosen": chosen}


def _apply_prior(ranking, label: str | None) -> _Prior | None:
    """The ranking with the site labelled ``label`` tried first, if it is reachable (else unchanged)."""
    if not label:
        return None
    ranked = list(ranking.ranked)
    k = next((i for i, s in enumerate(ranked) if s.label == label), None)
    if k is not None:
        ranked.insert(0, ranked.pop(k))
    return _Prior(label, ranking.ranked[0].label, k is not None, replace(ranking, ranked=ranked))


def _selection_risk(ev: RiskEvaluator, campaign: str) -> Callable:
    """The score that ranks Dubins candidates: the campaign objective on the coarse profile."""
    coarse = ev.coarse(SELECT_STEP_FT)
    return lambda segments: coarse.objective(segments, campaign, SELECT_DT_S)


def _guarded(callback: Callable[[PlanResult], None] | None, errors: list[str]) -> Callable | None:
    """``callback`` with its exceptions caught and recorded in ``errors``: a consumer's bug (a
    publisher gone, a malformed message) must not cost the emergency its plan."""
    if callback is None:
        return None

    def call(result: PlanResult) -> None:
        try:
            callback(result)
        except Exception as exc:  # noqa: BLE001 - recorded and reported in the final result
            errors.append(f"{type(exc).__name__}: {exc}")

    return call


def _inf_risk():
    from aclm_planner.risk.metrics import RiskMetrics

    return RiskMetrics(math.inf, math.inf, math.inf)


def _no_report(reason: str):
    from aclm_planner.validate import Check, ValidationReport

    return ValidationReport(False, (Check("prohibited", False, reason),))


def _default_runways(scenario) -> list:
    if getattr(scenario, "runways", None) is not None:
        return list(scenario.runways)
    from aclm_planner.sites.runways import load_runway_ends

    return load_runway_ends(scenario.sites, region=scenario.region)
