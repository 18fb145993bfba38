"""Traffic-aware candidates: the Dubins family at every reachable site, ranked by separation.

With live traffic the minimum-risk Dubins baseline (one site, the candidate of least sigma_a on
its manoeuvre) is often the path that meets the intruder: the benchmark places intruders on the
plan made without traffic, and that plan is usually the baseline's or close to it. Other sites,
other CSC words, S-turns, loiters (later arrival), steepened straights (earlier) and extended
finals put the aircraft elsewhere at the time the intruder passes.

:func:`separating_candidates` enumerates that family
(:func:`aclm_planner.dubins.baseline.dubins_variants`) over the ranked sites, measures each
member's closest predicted approach over the **whole** path, final approach included (the risk
evaluator's compiled time profile every 200 ft and the prediction's
:meth:`~aclm_airspace.live.prediction.TrafficPicture.separation`), and ranks them: minima kept
first, then hard minimum kept, then the campaign objective (sigma_a or sigma_t plus the traffic
cost). Only the first few in that order are validated (the validator is the expensive step, and
it measures the separation again on its own clock); the first valid one is the family's choice.
:class:`FamilyChoice` also keeps the counts - how many members, how many kept the minima by
prediction - which are the reason given when none did. The family is enumerated site by site in
rank order until a deadline; the counts say how many sites it covered.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

from aclm_airspace.live.prediction import TrafficPicture
from aclm_planner.planning.build import build_problem

if TYPE_CHECKING:
    from aclm_planner.planning.result import CandidatePath
    from aclm_planner.sites.selection import RankedSite

__all__ = ["FamilyChoice", "separating_candidates", "MAX_VALIDATED", "DETOUR_STEP_DEG"]

#: first-turn step of the family's detours (deg): 30 builds 96 detours a site (20: 144; the
#: detours are a third of the family's time)
DETOUR_STEP_DEG = 30.0
#: family members validated at most, in rank order (a validation is ~10-30 ms; ranking ~1 ms each)
MAX_VALIDATED = 12


@dataclass
class FamilyChoice:
    """Outcome of :func:`separating_candidates`.

    ``best``: the first valid member in rank order and its site (or None); ``n_members``,
    ``n_sites``: the family's size; ``n_minima_kept`` / ``n_hard_kept``: members whose predicted
    separation keeps the minima / the hard minimum (before validation); ``best_norm``: the
    largest normalised closest approach max(dh / H, dv / V) of any member (>= 1: minima kept);
    ``elapsed_s``: wall-clock time of the whole evaluation.
    """

    best: tuple[CandidatePath, RankedSite] | None
    n_members: int
    n_sites: int
    n_minima_kept: int
    n_hard_kept: int
    best_norm: float
    elapsed_s: float
    n_ranked: int = 0  #: reachable sites ranked (n_sites < n_ranked: the deadline cut the enumeration)
    #: the hold-away members (:func:`aclm_planner.dubins.baseline._holds`), enumerated only when no
    #: member of the standard family keeps the minima: sites covered, members, members keeping them
    n_hold_sites: int = 0
    n_hold_members: int = 0
    n_hold_kept: int = 0
    kept_labels: tuple[str, ...] = ()  #: the labels (site: member) of the members keeping the minima
    #: the steeper families tried after this one kept no member (planner.TRAFFIC_SINK_MARGINS):
    #: (planning sink margin, sites, members, members keeping the minima by prediction) each
    steeper: tuple[tuple[float, int, int, int], ...] = ()
    #: the planning sink margin of ``best`` when it comes from a steeper family, else None
    sink_margin: float | None = None

    def as_dict(self) -> dict:
        """The counts (for the plan result and the benchmark's rows)."""
        return {"sites": self.n_sites, "ranked_sites": self.n_ranked, "members": self.n_members,
                "minima_kept": self.n_minima_kept, "hard_kept": self.n_hard_kept, "best_norm": self.best_norm,
                "elapsed_s": self.elapsed_s, "chosen": self.best[0].site_label if self.best is not None else "",
                "hold_sites": self.n_hold_sites, "hold_members": self.n_hold_members, "hold_kept": self.n_hold_kept,
                "steeper": [list(t) for t in self.steeper], "sink_margin": self.sink_margin,
                "summary": self.describe()}

    def describe(self) -> str:
        of = f" of {self.n_ranked}" if self.n_ranked > self.n_sites else ""
        hold = ("" if not self.n_hold_sites else
                f" (holds at {self.n_hold_sites} sites: {self.n_hold_members}, {self.n_hold_kept} keep the minima)")
        steeper = "".join(f"; planned with sink margin {m:.2f}: {n} candidates at {k} sites, {kept} keep the minima"
                          for m, k, n, kept in self.steeper)
        chosen = ("" if self.sink_margin is None else
                  f"; chosen: the sink-margin {self.sink_margin:.2f} member (a steeper glide, flown down with flaps: "
                  "an earlier arrival)")
        return (f"Dubins family over {self.n_sites}{of} reachable sites: {self.n_members} candidates{hold}, "
                f"{self.n_minima_kept} keep the minima by prediction, {self.n_hard_kept} the hard minimum; "
                f"best closest approach {self.best_norm:.2f} of the minima{steeper}{chosen}")


def _norm(sep, picture: TrafficPicture) -> float:
    """Normalised closest approach max(dh / H, dv / V) (>= 1: minima kept; inf: no conflict)."""
    if sep.icao24 is None:
        return math.inf
    m = picture.minima
    return max(sep.horizontal_ft / (m.horizontal_nm * 6076.115485564304), sep.vertical_ft / m.vertical_ft)


def separating_candidates(planner, ranked, start, glide, ev, picture: TrafficPicture, campaign: str,
                          deadline: float = math.inf, max_validated: int = MAX_VALIDATED,
                          detour_step_deg: float = DETOUR_STEP_DEG, via_step_deg: float = 0.0,
                          hold_step_deg: float = 0.0, hold_radii_nm: tuple[float, ...] | None = None,
                          hold_fix_radii_nm: tuple[float, ...] | None = None, note: str = "") -> FamilyChoice:
    """The Dubins family at each of ``ranked`` (RankedSite list) ranked by separation from ``picture``.

    ``planner``: the :class:`~aclm_planner.planning.planner.Planner` (its ``_candidate`` builds
    and validates); ``start``: (lat, lon, alt_ft, course); ``ev``: the RiskEvaluator with the
    traffic cost; ``deadline``: perf_counter time after which no further site is enumerated.
    Rank key: (minima lost, hard minimum lost, objective); objective = campaign figure on the
    manoeuvre plus the traffic cost over the whole path. ``note`` ends each candidate's label.
    """
    from aclm_planner.dubins.baseline import HOLD_FIX_RADII_NM, HOLD_RADII_NM, dubins_variants, finish_dubins

    t0 = time.perf_counter()
    coarse = ev.coarse(200.0)  # ranking only (as the baseline's own choice); the chosen one is validated in full
    scored: list = []

    def score(members, site, problem) -> None:
        for label, path in members:
            sep = picture.separation(*coarse.profile(path.segments))  # compiled clock; validator's below
            scored.append((not sep.minima_kept, not sep.hard_kept, _norm(sep, picture), label, path, site, problem))

    n_sites = 0
    problems = []
    for site in ranked:
        if time.perf_counter() >= deadline:
            break
        problem = build_problem(planner.scenario.frame, start, site, glide)
        problems.append((site, problem))
        n_sites += 1
        score(dubins_variants(problem, detour_step_deg=detour_step_deg, via_step_deg=via_step_deg), site, problem)
    n_std = len(scored)
    n_hold_sites = 0
    if hold_step_deg > 0 and not any(not s[0] for s in scored):
        # no standard member keeps the minima: the hold-away routes, site by site in rank order
        radii = HOLD_RADII_NM if hold_radii_nm is None else hold_radii_nm
        fix_radii = HOLD_FIX_RADII_NM if hold_fix_radii_nm is None else hold_fix_radii_nm
        for site, problem in problems:
            if time.perf_counter() >= deadline:
                break
            n_hold_sites += 1
            score(dubins_variants(problem, extensions=(), detour_step_deg=0.0, hold_step_deg=hold_step_deg,
                                  hold_radii_nm=radii, hold_fix_radii_nm=fix_radii), site, problem)
    n_kept = sum(not s[0] for s in scored)
    n_hard = sum(not s[1] for s in scored)
    best_norm = max((s[2] for s in scored), default=0.0)
    # the objective only for the members that could be chosen: the best separation class present
    best_class = min(((s[0], s[1]) for s in scored), default=(True, True))
    top = [s for s in scored if (s[0], s[1]) == best_class]
    keyed = []
    for lost, hard_lost, norm, label, path, site, problem in top:
        obj = coarse.objective(path.manoeuvre().segments, campaign, 0.5, traffic_segments=path.segments)
        # minima lost in every member: the widest separation first, then the objective
        keyed.append(((0.0 if not lost else -min(norm, 1.0)), obj, label, path, site, problem))
    keyed.sort(key=lambda k: (k[0], k[1]))
    if top and top[0][1]:  # every member enters the hard minimum: the validator would refuse them all
        keyed = []
    best = None
    for _, obj, label, path, site, problem in keyed[:max_validated]:
        if not math.isfinite(obj):
            continue
        what = "minima kept" if not top[0][0] else "widest separation"
        cand = planner._candidate("dubins", finish_dubins(problem, path), site, problem, start, glide, ev,
                                  f"{label} (traffic-aware Dubins: {what}, of {len(scored)} candidates at {n_sites} "
                                  f"sites{note})")
        if cand.valid:
            best = (cand, site)
            break
    kept_labels = tuple(f"{s[5].label}: {s[3]}" for s in scored if not s[0])
    return FamilyChoice(best, len(scored), n_sites, n_kept, n_hard, best_norm, time.perf_counter() - t0, len(ranked),
                        n_hold_sites, len(scored) - n_std, sum(not s[0] for s in scored[n_std:]), kept_labels)
