"""Gradient-guided search ([P] II-A / IV-B; docs/ALGORITHM.md 3-4), driver around the numba kernel.

State s = (x, y, h, chi) in the local frame (ft east/north, ft MSL, local course deg) - the
WGS84 (lat, lon) of [P] Eq. 1 is recovered at the end. Actions dchi in {-30, -15, 0, +15,
+30} deg, so headings are the lattice chi_0 + 15 k (the 5-deg ``DISCRETIZE_HDG`` is a
duplicate tolerance only). Minimum leg l_min = 2 R tan 15 = 1607.695 ft; above 1000 ft MSL,
when the creating leg had no airspace cost and the look-ahead at the node is 0, legs grow
to l_min + 0.1 (h - 1000) ft. Fly-by geometry: the turn happens at the parent vertex, the
two tangent stubs d_c = R tan(|dchi|/2) replaced by the arc R|dchi| at gamma_turn(chi_parent,
dchi) (docs/ALGORITHM.md 3.4); straights at gamma_opt(chi') (gamma_bg if limited reachability).

f = g + sigma H, g = sum over legs of w_a(leg start) * integral of g_a dt (s),
H = w . [h_d1, h_d2, h_chi, h_p, h_a]; prunes: h' < h_N, the reach prune with r_id = 9000
ft, prohibited samples (Xi_n > 0.5) on legs and look-ahead rays; duplicates dropped;
greedy best-first with the goal test on pop, at most ``max_expansions`` (20000) pops.

Paper-vs-code choices (docs/ALGORITHM.md 11.1 numbering):

1. w_a **off** by default (``altitude_weight="off"``: w_a = 1, exposure counts at every altitude,
   as sigma_a counts it). [P]'s linear ramp in (dh - 1000)/500 and the code's square remain
   options. Measured alone on the same 200 seeded cases (docs/benchmarks/ablation/): the search
   plan's mean sigma_a falls from 5.61 to 4.82 s (ggs-reference) and from 2.54 to 1.94 s (dc);
   w_a = 0 near the fix made the search blind to the arrival flows it then flies through.
2. w_a applies when **g_a(s_N) > 0** as [P] (code: kappa(s_N) > 0; only with a ramp).
3. g is the sum of per-leg integrals each weighted by w_a at the leg's start (**code**):
   [P]'s w_a(s) times the whole history makes g shrink to 0 as the path descends, which is
   not a path cost; the code is clearly right here.
4. Suppression sigma = 0 iff **g_a(s_0) > 0 and h_0 - h < 500 ft** as [P] (code also needs ga > 0).
5. **One weight vector per campaign** as [P]: airspace [0.2, 0.2, 0.1, 0, 0.5], joint
   [0.1, 0.1, 0.05, 0.5, 0.25] with w_gp = 0.0925 (the code switches per node).
6. Look-ahead dive angles gamma_bg^site + {0, 5, 10} deg as [P] (code: thirds up to 10 deg).
7. Prohibited zones are **hard constraints** on legs and at the start, as the code, checked on
   every leg (the code skips legs with w_a = 0), plus the validator's exact test; in the
   look-ahead a prohibited ray is a cost (g_a = 1), not a prune (``lookahead_prohibited``).
15. The path ends on s_N's centreline: the final-turn Dubins ends at E (on the final, at
   most d_f - 1500 ft past the fix), then a straight final that crosses the threshold at
   ``THRESHOLD_CROSSING_HEIGHT_FT`` = 50 ft (the reference glides to z itself, which leaves
   no margin: a flight a few feet low touches down short). The kernel's final-glide window
   is measured to that crossing point, and the final turn's straight is re-angled so the
   final glide aims at the middle of [gamma_bg, gamma_FE](chi_t) (the kernel: anywhere in
   the window, an edge when re-angled), see :meth:`SearchRun._final_connection`. The fix
   s_N itself (h_N = z + d_f tan gamma_bg, docs/ALGORITHM.md 6.2) is unchanged.
16. h_chi's ratio is clipped at 1 always (code: unclipped above 1.1, a bug); h_d1 unclipped.
17. Leg times (g) use the **ground speed** on the leg's course, not the airspeed.
Other choices: time in g and metrics from ground speed; a turn at the root is flown as an
arc from s_0 (the code turns instantly there; its first-leg altitude bug is moot);
the final turn picks the shortest CSC with its straight at gamma_opt of its own course,
re-angled within [gamma_bg, gamma_FE] when that brings the final glide into its window
(the reference fails the goal test instead: an extension, flyable by construction);
duplicate detection is an O(1) hash of (cell of ``cell_ft`` = 1296 ft - the area of the
reference's hexagon of circumradius l_min/2 -, heading index, altitude bin of
Delta h_disc / 2 = 765 ft, so two nodes merged differ by less than the reference's +-765 ft
tolerance; bins of 1530 ft merged too much and starved the goal region on the shipped
case) covering open and closed nodes (the reference scans both lists linearly);
h_p clips w_p1 at 1 (the code exits); NaN f counts as inf; courses in the local frame are
used for the glide tables (meridian convergence < 0.5 deg in the region: < 0.005 deg of
gamma). Legs are integrated every ``step_ft`` (default: a quarter of the finest node
spacing of the heatmaps, ~117 ft on the reference grids), not every 7.6 ft.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from aclm_planner.dubins.baseline import append_final_approach, csc_segments
from aclm_planner.glide.tables import tables_for
from aclm_planner.kernels import search_expand as K
from aclm_planner.kernels.dubins_csc import shortest_csc
from aclm_planner.kernels.grid_lookup import pack_scenario
from aclm_planner.kernels.traffic_separation import no_traffic
from aclm_planner.paths import FT_PER_S_PER_KT, FlightPath, PathBuilder
from aclm_planner.problem import SiteProblem, airspeed_for_gamma_kt
from aclm_planner.risk.traffic import TrafficCost
from aclm_planner.sites.approach import THRESHOLD_CROSSING_HEIGHT_FT as TCH_FT
from aclm_planner.units import FT_TO_M, NM_TO_FT

__all__ = ["CAMPAIGN_WEIGHTS", "GROUND_RISK_WEIGHT", "SearchOptions", "PackedAirspace", "SearchRun",
           "GradientSearch", "SearchStatus"]

CAMPAIGN_WEIGHTS = {"airspace": (0.2, 0.2, 0.1, 0.0, 0.5), "joint": (0.1, 0.1, 0.05, 0.5, 0.25)}
GROUND_RISK_WEIGHT = {"airspace": 0.0, "joint": 0.0925}
FT_PER_DEG_LAT = 111_000.0 / FT_TO_M


class SearchStatus(IntEnum):
    """State of a search run, as the kernel returns it (``search_expand.run`` keeps the ints)."""

    RUNNING = 0
    GOAL = 1
    ITERATION_LIMIT = 2
    OPEN_LIST_EXHAUSTED = 3

    @property
    def label(self) -> str:
        """Lower-case name, as the planner's messages write it (``"iteration_limit"``)."""
        return self.name.lower()


ALTITUDE_WEIGHTS = {"linear": K.WA_LINEAR, "square": K.WA_SQUARE, "off": K.WA_OFF}
WA_CONDITIONS = ("airspace_cost", "traffic")
WEIGHT_SWITCHES = ("campaign", "per_node")
LOOKAHEAD_DIVES = ("paper", "code")
FINAL_REANGLES = ("middle", "window", "none")


@dataclass(frozen=True)
class SearchOptions:
    """Tunables of one search run; each paper-vs-code choice of the module docstring is one field.

    max_expansions : pops before the run gives up (MAX_ITER, 20000).
    step_ft : leg integration step, ft (None = a quarter of the finest Xi node spacing).
    cell_ft : duplicate cell, ft (None = 1296 ft, the reference hexagon's area).
    chunk_pops : pops between deadline checks.
    lookahead_dive : "paper" (gamma_bg + 0/5/10 deg) or "code" (gamma_bg + thirds up to 10 deg).
    lookahead_dive_step_deg : the "paper" dive step (5 deg).
    alt_bin_ft : altitude bin of the duplicate test, ft (None = Delta h_disc / 2 = 765 ft; the code's
        tolerance corresponds to bins of 1530 ft).
    altitude_weight : shape of w_a: "off" (w_a = 1, the default, measured best), "linear" ([P])
        or "square" (code).
    altitude_weight_condition : w_a applies if "airspace_cost" g_a(s_N) > 0 ([P]) or "traffic"
        kappa(s_N) > 0 (code).
    weight_switch : "campaign" (one weight vector, [P]) or "per_node" (code: the airspace vector
        wherever h_p = 0).
    crossing_height_ft : threshold-crossing height the final glide aims at (50 ft; the code 0).
    final_reangle : "middle" (the final-turn straight re-angled so the final glide is mid-window),
        "window" (re-angled only to reach the window) or "none" (the code: the goal test fails).
    lookahead_prohibited : a look-ahead ray ending in prohibited airspace "penalise"s the child
        (that ray counts g_a = 1; the default, measured better) or "prune"s it (the code: a hidden
        constraint 2.6 NM ahead that emptied the open list at the root near P-56); the leg's own
        samples stay a hard constraint either way.
    heuristic_scale : factor on every heuristic weight (sigma H), 1 = the campaign's weights; < 1
        lets the exposure g lead, > 1 the heuristics (a portfolio member, not a method change).
    """

    max_expansions: int = 20000
    step_ft: float | None = None
    cell_ft: float | None = None
    chunk_pops: int = 500
    lookahead_dive: str = "paper"
    lookahead_dive_step_deg: float = 5.0
    alt_bin_ft: float | None = None
    altitude_weight: str = "off"
    altitude_weight_condition: str = "airspace_cost"
    weight_switch: str = "campaign"
    crossing_height_ft: float = TCH_FT
    final_reangle: str = "middle"
    heuristic_scale: float = 1.0
    lookahead_prohibited: str = "penalise"

    def __post_init__(self) -> None:
        for name, allowed in (("altitude_weight", tuple(ALTITUDE_WEIGHTS)),
                              ("altitude_weight_condition", WA_CONDITIONS), ("weight_switch", WEIGHT_SWITCHES),
                              ("lookahead_dive", LOOKAHEAD_DIVES), ("final_reangle", FINAL_REANGLES),
                              ("lookahead_prohibited", ("prune", "penalise"))):
            if getattr(self, name) not in allowed:
                raise ValueError(f"SearchOptions.{name} must be one of {allowed}, got {getattr(self, name)!r}")
        if not (isinstance(self.max_expansions, int) and self.max_expansions >= 1):
            raise ValueError(f"SearchOptions.max_expansions must be an int >= 1, got {self.max_expansions!r}")
        if not (0.0 <= self.crossing_height_ft <= TCH_FT):
            raise ValueError(f"SearchOptions.crossing_height_ft must be in 0..{TCH_FT:g} ft (the validator's "
                             f"band), got {self.crossing_height_ft!r}")
        if not (math.isfinite(self.heuristic_scale) and self.heuristic_scale >= 0):
            raise ValueError(f"SearchOptions.heuristic_scale must be >= 0, got {self.heuristic_scale!r}")
        for name in ("step_ft", "cell_ft", "alt_bin_ft"):
            v = getattr(self, name)
            if v is not None and not (math.isfinite(v) and v > 0):
                raise ValueError(f"SearchOptions.{name} must be > 0 ft or None, got {v!r}")


class PackedAirspace:
    """Scenario grids and frame packed for the kernel (built once per scenario)."""

    def __init__(self, scenario):
        self.scenario = scenario
        self.grids, self.vals, self.fp = pack_scenario(scenario)
        w = scenario.weights
        self.weights = (float(w.kappa), float(w.corridor), float(w.nofly))
        lat_c = math.radians(scenario.frame.lat0_deg)
        spacing = []
        for name in ("corridor_xi", "nofly_xi"):
            g = getattr(scenario, name, None)
            if g is not None and g.kind == "node":
                for d, s in ((g.dlat_deg, 1.0), (g.dlon_deg, math.cos(lat_c))):
                    if d > 0:
                        spacing.append(d * FT_PER_DEG_LAT * s)
        self.auto_step_ft = max(25.0, 0.25 * min(spacing)) if spacing else 100.0

    def cost(self, x_ft: float, y_ft: float, h_ft: float, weights=None) -> tuple[float, float]:
        """(g_a, Xi_n) at one local point, through the kernel's own look-ups.

        ``weights`` (w_kappa, w_u, w_n) default to the scenario's; (1, 0, 0) gives kappa.
        """
        cfg = np.zeros(K.C_N)
        cfg[K.C_WK], cfg[K.C_WU], cfg[K.C_WN] = self.weights if weights is None else weights
        return K._cost(cfg, self.grids, self.vals[0], self.vals[1], self.vals[2], self.fp, x_ft, y_ft, h_ft)


def course_tables(glide, limited: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """1-deg tables (361,) of the straight angle used, gamma_bg, gamma_FE, and the turn table (72, 49)."""
    t = tables_for(glide)
    return (t.tab_bg if limited else t.tab_ref), t.tab_bg, t.tab_fe, t.tg


class SearchRun:
    """One resumable search to one site. ``advance(n)`` pops up to n nodes; see :class:`GradientSearch`."""

    def __init__(self, packed: PackedAirspace, problem: SiteProblem, weights, w_gp: float, opts: SearchOptions,
                 traffic: TrafficCost | None = None):
        p, g = problem, problem.glide
        self.problem, self.packed, self.opts = p, packed, opts
        # live traffic (empty arrays = none: the kernel then adds nothing, the search is unchanged)
        self.tr, self.tp = (traffic.tr, traffic.tp) if traffic is not None else no_traffic()
        r = p.turn_radius_ft
        lmin = 2.0 * r * math.tan(math.radians(15.0))
        gamma_t = float(g.gamma_turn_nominal_deg)
        cfg = np.zeros(K.C_N)
        cfg[K.C_R], cfg[K.C_LMIN], cfg[K.C_ADAPT_FLOOR], cfg[K.C_ADAPT_SLOPE] = r, lmin, 1000.0, 0.1
        dh_disc = 10.0 * math.floor(12.0 * lmin * math.tan(math.radians(gamma_t)) / 10.0)  # 1530 ft
        cfg[K.C_DH_DISC] = opts.alt_bin_ft or 0.5 * dh_disc
        cfg[K.C_RID] = 3.0 * r
        cfg[K.C_HN], cfg[K.C_XN], cfg[K.C_YN], cfg[K.C_CHIN] = p.hN_ft, p.xN_ft, p.yN_ft, p.chiN_deg
        cfg[K.C_NX], cfg[K.C_NY] = math.sin(math.radians(p.chiN_deg)), math.cos(math.radians(p.chiN_deg))
        # the final glide aims at the threshold-crossing point (threshold, z + TCH), not at z
        self.tch_ft = float(opts.crossing_height_ft)
        cfg[K.C_XT], cfg[K.C_YT], cfg[K.C_ZT], cfg[K.C_H0] = p.xt_ft, p.yt_ft, p.zt_ft + self.tch_ft, p.h0_ft
        d_opt = max(p.h0_ft - p.hN_ft, 1.0) / math.tan(math.radians(gamma_t))
        dmin0 = float(shortest_csc(p.x0_ft, p.y0_ft, p.chi0_deg, p.xN_ft, p.yN_ft, p.chiN_deg, r)[1])
        if math.hypot(p.x0_ft - p.xN_ft, p.y0_ft - p.yN_ft) < 3 * r:
            dmin0 = math.hypot(p.x0_ft - p.xN_ft, p.y0_ft - p.yN_ft)
        cfg[K.C_DOPT], cfg[K.C_DL], cfg[K.C_DU] = d_opt, 0.5 * NM_TO_FT, 0.5 * (d_opt + dmin0)
        cfg[K.C_TAN_GOPT_SITE] = math.tan(math.radians(p.gamma_opt_site_deg))
        cfg[K.C_CMIN], cfg[K.C_CMAX] = self._course_normaliser(d_opt)
        traffic_only = (1.0, 0.0, 0.0) if opts.altitude_weight_condition == "traffic" else None
        g_n, _ = packed.cost(p.xN_ft, p.yN_ft, p.hN_ft, traffic_only)
        g_0, xi0 = packed.cost(p.x0_ft, p.y0_ft, p.h0_ft)
        self.start_xi_nofly = float(xi0)
        cfg[K.C_GN_POS], cfg[K.C_G0_POS] = float(g_n > 0), float(g_0 > 0)
        cfg[K.C_W1:K.C_WA + 1] = np.asarray(weights, dtype=float) * opts.heuristic_scale
        cfg[K.C_STEP] = opts.step_ft or packed.auto_step_ft
        cfg[K.C_LOOK], cfg[K.C_GBG_SITE] = 10.0 * lmin, p.gamma_bg_site_deg
        cfg[K.C_LOOK_DG] = (opts.lookahead_dive_step_deg if opts.lookahead_dive == "paper"
                            else (10.0 - p.gamma_bg_site_deg) / 3.0)
        cfg[K.C_WA_MODE] = ALTITUDE_WEIGHTS[opts.altitude_weight]
        cfg[K.C_PER_NODE] = float(opts.weight_switch == "per_node" and w_gp > 0)
        cfg[K.C_AW1:K.C_AWA + 1] = np.asarray(CAMPAIGN_WEIGHTS["airspace"]) * opts.heuristic_scale
        cfg[K.C_REANGLE] = float(opts.final_reangle != "none")
        cfg[K.C_LOOK_PRUNE] = float(opts.lookahead_prohibited == "prune")
        cfg[K.C_CELL] = opts.cell_ft or lmin / 2.0 * math.sqrt(1.5 * math.sqrt(3.0))
        cfg[K.C_WK], cfg[K.C_WU], cfg[K.C_WN] = packed.weights
        cfg[K.C_JOINT] = float(w_gp > 0)
        cfg[K.C_ETAW] = 4.0 / 27.0 * d_opt * cfg[K.C_TAN_GOPT_SITE] / p.h0_ft
        cfg[K.C_HCROSS], cfg[K.C_SUPP], cfg[K.C_WA_LO], cfg[K.C_WA_HI] = 5000.0, 500.0, 1000.0, 1500.0
        cfg[K.C_EMAX] = NM_TO_FT - 1500.0
        cfg[K.C_GBG_N], cfg[K.C_GVFE_N] = float(g.gamma_bg_deg(p.chiN_deg)), float(g.gamma_fe_deg(p.chiN_deg))
        cfg[K.C_CHI0], cfg[K.C_DF], cfg[K.C_X0], cfg[K.C_Y0] = p.chi0_deg, NM_TO_FT, p.x0_ft, p.y0_ft
        cfg[K.C_SEP_STEP], cfg[K.C_MAX_EXP] = 10.0, opts.max_expansions
        self.cfg = cfg
        # per-course tables on the heading lattice
        courses = (p.chi0_deg + 15.0 * np.arange(24)) % 360.0
        gs = np.array([p.straight_gamma_deg(c) for c in courses])
        self.tan_gs = np.tan(np.radians(gs))
        v_s = np.array([airspeed_for_gamma_kt(g, c, gg) for c, gg in zip(courses, gs)])
        self.vg_s = np.asarray(g.ground_speed_kt(courses, v_s), dtype=np.float64) * FT_PER_S_PER_KT
        dchis = np.array([-30.0, -15.0, 15.0, 30.0])
        tt = np.asarray(g.gamma_turn_deg(courses[:, None], dchis[None, :]), dtype=np.float64)
        self.tan_gt = np.zeros((24, 5))
        self.tan_gt[:, [0, 1, 3, 4]] = np.tan(np.radians(tt))
        self.tab_s, self.tab_bg, self.tab_vfe, self.tg = course_tables(g, p.limited)
        # search state
        cap = 5 * opts.max_expansions + 16
        self.nf = np.zeros((cap, 9))
        self.ni = np.zeros((cap, 4), dtype=np.int64)
        self.hf = np.zeros(cap)
        self.hi = np.zeros(cap, dtype=np.int64)
        self.keys = np.full(1 << int(math.ceil(math.log2(2 * cap))), -1, dtype=np.int64)
        self.st = np.zeros(5, dtype=np.int64)
        self.out = np.zeros(16)
        self.nf[0, :3] = p.x0_ft, p.y0_ft, p.h0_ft
        self.ni[0] = 0, -1, 2, 0
        gr, v = packed.grids, packed.vals
        self.nf[0, 7] = K._lookahead(cfg, gr, v[0], v[1], v[2], packed.fp, p.x0_ft, p.y0_ft, p.h0_ft, p.chi0_deg)
        K._hash_insert(self.keys, K.root_key(cfg, p.x0_ft, p.y0_ft, p.h0_ft))
        self.st[0] = 1
        K._push(self.hf, self.hi, self.st, 0.0, 0)
        self.status = SearchStatus.RUNNING
        self.goals: list[tuple[int, np.ndarray]] = []  # (goal node, its final-turn record), in pop order

    def _course_normaliser(self, d_opt: float) -> tuple[float, float]:
        p = self.problem
        r_bg = max(p.h0_ft - p.hN_ft, 1.0) / math.tan(math.radians(p.gamma_bg_site_deg))
        half = 1.1 * r_bg
        gx, gy = np.meshgrid(np.linspace(p.x0_ft - half, p.x0_ft + half, 100),
                             np.linspace(p.y0_ft - half, p.y0_ft + half, 100))
        c = math.radians(p.chiN_deg)
        rho = np.maximum(0.0, (gx - p.xN_ft) * math.sin(c) + (gy - p.yN_ft) * math.cos(c))
        d = np.maximum(np.hypot(gx - p.xN_ft, gy - p.yN_ft), 1.0)
        val = d_opt * rho / d
        return float(val.min()), float(val.max())

    @property
    def expansions(self) -> int:
        """Pops so far (the reference's closed-list size)."""
        return int(self.st[2])

    def advance(self, max_pops: int) -> SearchStatus:
        """Pop up to ``max_pops`` nodes; return the status.

        Each goal found is appended to :attr:`goals`; :meth:`resume` continues the same search
        after a goal (the anytime mode), so later goals come from the same tree.
        """
        if self.status != SearchStatus.RUNNING:
            return self.status
        pk = self.packed
        status = K.run(self.cfg, pk.grids, pk.vals[0], pk.vals[1], pk.vals[2], pk.vals[3], pk.fp,
                       self.tan_gs, self.vg_s, self.tan_gt, self.tab_s, self.tab_bg, self.tab_vfe, self.tg,
                       self.nf, self.ni, self.hf, self.hi, self.keys, self.st, self.out, int(max_pops),
                       self.tr, self.tp)
        self.status = SearchStatus(int(status))
        if self.status == SearchStatus.GOAL:
            self.goals.append((int(self.st[4]), self.out.copy()))
        return self.status

    def resume(self, pop_limit: int | None = None) -> bool:
        """After a goal, let :meth:`advance` look for the next one; False if the run is spent
        (pop limit reached or open list empty), and the status stays as it was.

        ``pop_limit`` raises the run's pop limit (``max_expansions`` is the failure criterion of a
        search that has found nothing; an anytime search that has found a plan may go on).
        """
        if pop_limit is not None and pop_limit > self.cfg[K.C_MAX_EXP]:
            # the node store holds 5 children per pop of max_expansions; the kernel stops (status
            # 2) when it is full, so a raised limit stays safe
            self.cfg[K.C_MAX_EXP] = float(pop_limit)
        if self.status != SearchStatus.GOAL or self.st[2] >= self.cfg[K.C_MAX_EXP] or self.st[1] == 0:
            return False
        self.status = SearchStatus.RUNNING
        self.st[3] = 0
        return True

    def node_chain(self, goal: int = -1) -> list[int]:
        """Node ids root..goal of the ``goal``-th solution (default: the latest)."""
        chain, n = [], self.goals[goal][0]
        while n >= 0:
            chain.append(n)
            n = int(self.ni[n, 1])
        return chain[::-1]

    def path(self, goal: int = -1) -> FlightPath:
        """The ``goal``-th solution (default: the latest) as a FlightPath: fly-by legs, final-turn
        Dubins, final approach."""
        if not self.goals:
            raise RuntimeError(f"no solution (status {self.status.label})")
        p = self.problem
        chain = self.node_chain(goal)
        o = self.goals[goal][1]
        pulled = float(o[0])
        b = self._legs(chain, pulled)
        final_gamma = self._final_connection(b, o)
        append_final_approach(p, b, self.tch_ft)
        meta = {"nodes": len(chain), "final_turn_pull_back_ft": pulled,
                "final_turn_straight_gamma_deg": final_gamma, "final_turn_e_shift_ft": float(o[1]),
                "expansions": self.expansions, "vertices": [(float(self.nf[i, 0]), float(self.nf[i, 1]),
                                                              float(self.nf[i, 2])) for i in chain]}
        return b.build("search", meta)

    def prefix(self, node: int) -> PathBuilder:
        """The tree's legs from the root to ``node`` (fly-by turns, the last leg flown to the node's
        vertex), as an open PathBuilder positioned at the node: the start of a completion."""
        chain, n = [], int(node)
        while n >= 0:
            chain.append(n)
            n = int(self.ni[n, 1])
        return self._legs(chain[::-1], 0.0)

    def node_poses(self) -> tuple[np.ndarray, np.ndarray]:
        """Every node created so far: ``(poses, g)``, poses (n, 4) = x_ft, y_ft, course_deg, h_ft of
        the node's vertex (local frame), g (n,) its cumulative cost; row = node id."""
        n = int(self.st[0])
        poses = np.empty((n, 4))
        poses[:, 0:2] = self.nf[:n, 0:2]
        poses[:, 2] = (self.problem.chi0_deg + 15.0 * self.ni[:n, 0]) % 360.0
        poses[:, 3] = self.nf[:n, 2]
        return poses, self.nf[:n, 4].copy()

    def _legs(self, chain: list[int], pulled_ft: float) -> PathBuilder:
        """Fly the lattice legs of ``chain`` (root first); the last straight stops ``pulled_ft``
        before the last vertex (where a final turn begins)."""
        p, g = self.problem, self.problem.glide
        r = p.turn_radius_ft
        b = p.path_builder()
        prev_len, prev_dc, prev_course = 0.0, 0.0, p.chi0_deg
        for idx in chain[1:]:
            dchi = -30.0 + 15.0 * int(self.ni[idx, 2])
            dc = r * math.tan(math.radians(abs(dchi)) / 2.0)
            straight = max(0.0, prev_len - prev_dc - dc)
            gam = p.straight_gamma_deg(prev_course)
            b.straight(straight, gam, airspeed_for_gamma_kt(g, prev_course, gam), "leg")
            if dchi != 0.0:  # the kernel's own (exact) lattice turn angle
                kp = int(self.ni[int(self.ni[idx, 1]), 0])
                gt = math.degrees(math.atan(self.tan_gt[kp, int(self.ni[idx, 2])]))
                b.arc(r, dchi, gt, g.v_ref_kt, "turn")
            prev_course = (p.chi0_deg + 15.0 * int(self.ni[idx, 0])) % 360.0
            b.c = prev_course  # snap the lattice course (round-off)
            prev_len, prev_dc = float(self.nf[idx, 3]), dc
        gam = p.straight_gamma_deg(prev_course)
        b.straight(max(0.0, prev_len - prev_dc - pulled_ft), gam, airspeed_for_gamma_kt(g, prev_course, gam), "leg")
        return b

    def _final_connection(self, b: PathBuilder, o: np.ndarray) -> float:
        """Append the final-turn CSC (kernel geometry ``o[3:7]``) with its straight re-angled so
        that the final glide E -> crossing point aims at the **middle** of [gamma_bg, gamma_FE](chi_t).

        The kernel accepted the goal with a final glide somewhere in that window (at an edge
        when it had to re-angle); an edge leaves the guidance no authority on that side (it can
        only steepen by flying faster, never gain height), so the straight's angle is moved,
        within its own [gamma_bg, gamma_FE], to the value whose final glide is closest to the
        window's middle angle. That final glide stays in the window: the reachable end
        heights are an interval that already met it. Returns the straight's angle (deg).
        """
        p = self.problem
        d1, ls, d2, psi, g_k = float(o[3]), float(o[4]), float(o[5]), float(o[6]), float(o[14])
        saved = (len(b.segments), b.x, b.y, b.c, b.h, b.v)
        csc_segments(p, b, d1, ls, d2, psi, straight_gamma=g_k)
        if ls <= 1.0 or self.opts.final_reangle != "middle":
            return g_k
        t = tables_for(p.glide)
        dist = max(p.final_distance_ft(b.x, b.y), 1.0)
        mid = 0.5 * (t.bg(p.chiN_deg) + t.fe(p.chiN_deg))
        h_target = p.zt_ft + self.tch_ft + dist * math.tan(math.radians(mid))
        tan_new = math.tan(math.radians(g_k)) + (b.h - h_target) / ls
        g_new = min(max(math.degrees(math.atan(tan_new)), t.bg(psi)), t.fe(psi))
        del b.segments[saved[0]:]
        b.x, b.y, b.c, b.h, b.v = saved[1:]
        csc_segments(p, b, d1, ls, d2, psi, straight_gamma=g_new)
        return g_new


class GradientSearch:
    """The search for one scenario and campaign; ``start(problem)`` begins a resumable run.

    Use (``scenario`` a loaded scenario, ``problem`` a :class:`~aclm_planner.problem.SiteProblem`)::

        gs = GradientSearch(scenario, "airspace")
        run = gs.start(problem)
        while run.advance(500) == 0:   # check the deadline between chunks
            ...
    """

    def __init__(self, scenario, campaign: str = "airspace", options: SearchOptions | None = None):
        if campaign not in CAMPAIGN_WEIGHTS:
            raise ValueError(f"campaign must be one of {sorted(CAMPAIGN_WEIGHTS)}, got {campaign!r}")
        self.campaign = campaign
        self.weights = CAMPAIGN_WEIGHTS[campaign]
        self.w_gp = GROUND_RISK_WEIGHT[campaign]
        self.options = options or SearchOptions()
        self.packed = PackedAirspace(scenario)

    def start(self, problem: SiteProblem, options: SearchOptions | None = None,
              traffic: TrafficCost | None = None) -> SearchRun:
        """A new run to ``problem`` with this search's options, or ``options`` (same packed airspace);
        ``traffic`` adds the separation cost term and prunes legs that break the hard minimum."""
        return SearchRun(self.packed, problem, self.weights, self.w_gp, options or self.options, traffic)
