"""Risk metrics for evaluation: sigma_a, sigma_g, sigma_t and the relative difference epsilon.

docs/ALGORITHM.md 8 / [P] Eqs. (risks, total_risk, relative_error):

* ``sigma_a`` (airspace exposure, s at g_a = 1) = integral over the manoeuvre (start to
  the approach-fix end point E, i.e. T(s_N)) of the point airspace cost
  ``g_a = w_kappa kappa + w_u Xi_u + w_n Xi_n``, trapezoid rule on samples uniform in time,
  ``dt = 0.05 s``. Infinite if any sample has ``Xi_n > 0.5`` (the reference hard
  constraint, docs/ALGORITHM.md 4.1). No altitude weight w_a.
* ``sigma_g`` (ground exposure, s at eta = 1) = the same integral of the normalised
  population density eta, ``dt = 0.5 s``, with eta = 0 at samples at or above
  ``h_cross = 5000 ft MSL``.
* ``sigma_t = a sigma_a + (1 - a) sigma_g`` with ``a = 0.9075`` (= 1 - w_gp).
* ``epsilon = |s1 - s2| / max(s1, s2)``; "comparable" when <= 0.02, and 0/0 is comparable
  (docs/ALGORITHM.md 8 [AMB]/[REC]).

Times come from the **ground speed** along the path, one sampler for search and Dubins paths
alike: the sampler of :func:`aclm_planner.paths.sample_uniform_time` (dense points every
20 ft, V_g from the glide model's wind triangle, samples uniform in time), positions
converted to WGS84 and looked up in the scenario's grids. :meth:`RiskEvaluator.sigma_a` and
:meth:`~RiskEvaluator.sigma_g` run it compiled (:mod:`aclm_planner.kernels.risk_integrals`: same
formulas, the kernel's frame inverse within 5e-11 deg of ``LocalFrame`` and its grid
replicas; the figures agree with the numpy path to ~1e-7 relative, tested), every sample
at the full rate - no coarser sampling, no per-cell shortcut. The numpy methods
(:meth:`~RiskEvaluator.geodetic`, :meth:`~RiskEvaluator.airspace_cost`, ...) stay as the reference.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from aclm_planner.glide.model import GlideModel
from aclm_planner.kernels import risk_integrals as RK
from aclm_planner.kernels.grid_lookup import masks_for, pack_scenario
from aclm_planner.paths import FT_PER_S_PER_KT, Segment
from aclm_planner.risk.traffic import TrafficCost
from aclm_planner.units import FT_TO_M

__all__ = ["RiskMetrics", "RiskEvaluator", "Comparison", "compare", "trapezoid", "TOTAL_RISK_A",
           "DT_AIRSPACE_S", "DT_GROUND_S", "H_CROSS_FT", "NOFLY_HARD_THRESHOLD", "TRAFFIC_HARD_COST_S"]

TOTAL_RISK_A = 0.9075  #: a of sigma_t = a sigma_a + (1 - a) sigma_g
DT_AIRSPACE_S = 0.05  #: sampling step of sigma_a, s
DT_GROUND_S = 0.5  #: sampling step of sigma_g, s
H_CROSS_FT = 5000.0  #: ground risk ignored at and above this altitude (ft MSL)
NOFLY_HARD_THRESHOLD = 0.5  #: Xi_n above which a sample is prohibited
TRAFFIC_HARD_COST_S = 1e6  #: traffic cost added to a path that enters the hard traffic minimum, s


@dataclass(frozen=True)
class RiskMetrics:
    """Risk of one path, seconds: ``sigma_a_s``, ``sigma_g_s``, ``sigma_t_s`` (inf = prohibited).

    ``traffic_s``: the live-traffic cost (:mod:`aclm_planner.risk.traffic`; >= TRAFFIC_HARD_COST_S
    when the hard minimum is violated, 0 without traffic). It enters the objective, never the sigma
    figures.
    """

    sigma_a_s: float
    sigma_g_s: float
    sigma_t_s: float
    traffic_s: float = 0.0

    def objective(self, campaign: str) -> float:
        """The figure a campaign minimises: sigma_a (airspace) or sigma_t (joint), plus the traffic cost."""
        base = self.sigma_t_s if campaign == "joint" else self.sigma_a_s
        return base + self.traffic_s if self.traffic_s else base

    def as_message(self) -> dict:
        """``common/v1#/$defs/risk`` payload (finite values only; inf is never published)."""
        return {"sigma_a_s": float(self.sigma_a_s), "sigma_g_s": float(self.sigma_g_s),
                "sigma_t_s": float(self.sigma_t_s)}


def trapezoid(values: np.ndarray, t_s: np.ndarray) -> float:
    """Trapezoid integral of ``values`` (N,) over times ``t_s`` (N,), seconds."""
    if len(values) < 2:
        return 0.0
    return float(np.sum(0.5 * (values[1:] + values[:-1]) * np.diff(t_s)))


@dataclass(frozen=True)
class Comparison:
    """``epsilon`` and the verdict "comparable" | "first_better" | "second_better"."""

    epsilon: float
    verdict: str


def compare(sigma_1: float, sigma_2: float, threshold: float = 0.02) -> Comparison:
    """Relative difference rule of [P]: epsilon = |s1 - s2| / max(s1, s2).

    >>> compare(0.0, 0.0).verdict, compare(10.0, 10.1).verdict, compare(1.0, 2.0).verdict
    ('comparable', 'comparable', 'first_better')
    """
    if math.isinf(sigma_1) and math.isinf(sigma_2):
        return Comparison(0.0, "comparable")
    if math.isinf(sigma_1) or math.isinf(sigma_2):
        return Comparison(1.0, "first_better" if math.isinf(sigma_2) else "second_better")
    top = max(sigma_1, sigma_2)
    eps = 0.0 if top <= 0.0 else abs(sigma_1 - sigma_2) / top
    if eps <= threshold:
        return Comparison(eps, "comparable")
    return Comparison(eps, "first_better" if sigma_1 < sigma_2 else "second_better")


class RiskEvaluator:
    """Evaluates sigma_a / sigma_g / sigma_t of paths in one scenario and wind.

    Parameters
    ----------
    scenario : aclm_airspace.scenario.Scenario
        Provides ``frame`` (LocalFrame), ``traffic``, ``corridor_xi``, ``nofly_xi``,
        ``population`` (RegularGrid) and ``weights`` (CostWeights).
    ground_speed_kt : callable(course_deg (N,), airspeed_kt (N,)) -> (N,) kt
        Usually ``GlideModel.ground_speed_kt``.
    traffic : TrafficCost or None
        Live traffic (t = 0 at the path's start): adds its cost to :meth:`objective` and
        :meth:`metrics` (``traffic_s``). None or empty: no traffic term at all (kept, so that the
        planner can hand the same picture to the search and the validator).
    """

    def __init__(self, scenario, ground_speed_kt: Callable[[np.ndarray, np.ndarray], np.ndarray | float],
                 fine_step_ft: float = 20.0, traffic: TrafficCost | None = None):
        self.scenario = scenario
        self.traffic = traffic
        self._has_traffic = traffic is not None and len(traffic) > 0
        self.ground_speed_kt = ground_speed_kt
        self.fine_step_ft = fine_step_ft  # dense step of the time profile (arc chord error < 0.02 ft)
        self._packed = _packed(scenario)
        self._last: tuple[tuple, tuple] | None = None  # (segments, profile) of the last path

    def coarse(self, step_ft: float = 200.0) -> RiskEvaluator:
        """A twin whose time profile uses dense points every ``step_ft`` (cached): for ranking
        candidate paths only - arcs of R = 3000 ft are then chords within 1.7 ft - never for the
        reported figures."""
        twin = getattr(self, "_coarse", None)
        if twin is None or twin.fine_step_ft != step_ft:
            twin = RiskEvaluator(self.scenario, self.ground_speed_kt, fine_step_ft=step_ft, traffic=self.traffic)
            self._coarse = twin
        return twin

    def _ground_speed(self, course_deg: np.ndarray, airspeed_kt: np.ndarray) -> np.ndarray:
        """Ground speed (kt): the glide model's wind triangle compiled when it is the standard one."""
        owner = getattr(self.ground_speed_kt, "__self__", None)
        wind = getattr(owner, "wind", None)
        if getattr(self.ground_speed_kt, "__func__", None) is _STANDARD_GS and wind is not None:
            vg, ok = RK.wind_triangle_speed(course_deg, airspeed_kt, float(wind.speed_kt), float(wind.from_deg))
            if ok:
                return vg
        return np.asarray(self.ground_speed_kt(course_deg, airspeed_kt), dtype=float)

    def profile(self, segments: tuple[Segment, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(t_s, x_ft, y_ft, h_ft) at the dense points of ``segments`` (the sampler's time profile)."""
        if self._last is not None and self._last[0] is segments:  # sigma_a then sigma_g of one path
            return self._last[1]
        key = segments
        segments = tuple(segments)
        x, y, h, ds, cm, vm = RK.dense_points(RK.pack_segments(segments), float(self.fine_step_ft))
        if len(x) and len(segments):
            vg = self._ground_speed(cm, vm) * FT_PER_S_PER_KT
            t = RK.cumulative_time(ds, np.ascontiguousarray(vg))
        else:
            t = x = y = h = np.zeros(0)
        self._last = (key, (t, x, y, h))
        return t, x, y, h

    # -- point costs -------------------------------------------------------------------------
    def geodetic(self, x_ft: np.ndarray, y_ft: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Local (east, north) ft -> (lat_deg, lon_deg) arrays."""
        lat, lon = self.scenario.frame.to_geodetic(np.asarray(x_ft) * FT_TO_M, np.asarray(y_ft) * FT_TO_M)
        return np.asarray(lat, dtype=float), np.asarray(lon, dtype=float)

    def airspace_cost(self, lat: np.ndarray, lon: np.ndarray, alt_ft: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(g_a (N,), Xi_n (N,)) from the scenario grids."""
        scn = self.scenario
        w = scn.weights
        xi_n = np.asarray(scn.nofly_xi.lookup(lat, lon, alt_ft), dtype=float)
        g_a = (w.kappa * np.asarray(scn.traffic.lookup(lat, lon, alt_ft), dtype=float)
               + w.corridor * np.asarray(scn.corridor_xi.lookup(lat, lon, alt_ft), dtype=float)
               + w.nofly * xi_n)
        return g_a, xi_n

    def population(self, lat: np.ndarray, lon: np.ndarray) -> np.ndarray:
        """eta (N,), normalised population density (0..1)."""
        grid = self.scenario.population
        if grid is None:
            return np.zeros(len(lat))
        return np.asarray(grid.lookup(lat, lon, np.zeros(len(lat))), dtype=float)

    # -- integrals ---------------------------------------------------------------------------
    def sigma_a(self, segments: tuple[Segment, ...], dt_s: float = DT_AIRSPACE_S) -> float:
        """Airspace exposure (s) along ``segments``; inf if any sample has Xi_n > 0.5."""
        t, x, y, h = self.profile(segments)
        pk, w = self._packed, self.scenario.weights
        return float(RK.airspace_integral(t, x, y, h, float(dt_s), pk.grids, *pk.vals[:3], *pk.occ, pk.fp,
                                          float(w.kappa), float(w.corridor), float(w.nofly), NOFLY_HARD_THRESHOLD))

    def sigma_g(self, segments: tuple[Segment, ...], dt_s: float = DT_GROUND_S) -> float:
        """Ground exposure (s) along ``segments``; eta = 0 at h >= 5000 ft MSL."""
        t, x, y, h = self.profile(segments)
        pk = self._packed
        return float(RK.ground_integral(t, x, y, h, float(dt_s), pk.grids, pk.vals[3], pk.fp, H_CROSS_FT))

    def traffic_cost(self, segments: tuple[Segment, ...]) -> float:
        """The traffic cost (s) along ``segments``; 0 without traffic; :data:`TRAFFIC_HARD_COST_S` added
        if the hard minimum is violated (finite, unlike a prohibited area's inf: such a path is then
        refused by the validator's ``traffic_separation`` check, and reported as that)."""
        if not self._has_traffic or self.traffic is None:
            return 0.0
        cost, hard = self.traffic.cost(*self.profile(segments))
        return cost + TRAFFIC_HARD_COST_S if hard else cost

    def objective(self, segments: tuple[Segment, ...], campaign: str, dt_a_s: float = DT_AIRSPACE_S,
                  traffic_segments: tuple[Segment, ...] | None = None) -> float:
        """The campaign's figure (sigma_a; sigma_t for "joint", sigma_g at 10 dt_a) plus the traffic
        cost along ``traffic_segments`` (default ``segments``; the planner passes the whole path, final
        approach included: traffic on the final matters, though sigma_a ends at the approach fix)."""
        if campaign != "joint":
            base = self.sigma_a(segments, dt_a_s)
            return base + self.traffic_cost(traffic_segments or segments) if self._has_traffic else base
        return self.metrics(segments, dt_a_s, max(DT_GROUND_S, 10 * dt_a_s), traffic_segments).objective(campaign)

    def metrics(self, segments: tuple[Segment, ...], dt_a_s: float = DT_AIRSPACE_S,
                dt_g_s: float = DT_GROUND_S, traffic_segments: tuple[Segment, ...] | None = None) -> RiskMetrics:
        """sigma_a, sigma_g and sigma_t of ``segments`` (usually ``path.manoeuvre().segments``), the
        traffic cost along ``traffic_segments`` (default ``segments``)."""
        sa = self.sigma_a(segments, dt_a_s)
        sg = self.sigma_g(segments, dt_g_s)
        traffic = self.traffic_cost(traffic_segments or segments) if self._has_traffic else 0.0
        return RiskMetrics(sa, sg, TOTAL_RISK_A * sa + (1.0 - TOTAL_RISK_A) * sg, traffic)


@dataclass(frozen=True)
class _Packed:
    """A scenario's grids for the compiled sampler: (4, 11) parameters, values, Xi masks, frame."""

    grids: np.ndarray
    vals: tuple
    occ: tuple
    fp: np.ndarray


_PACKED: dict[int, tuple[object, _Packed]] = {}
_STANDARD_GS = GlideModel.ground_speed_kt  # _GlideBase's wind triangle (GlideModel, ReferenceGlideTables)


def _packed(scenario) -> _Packed:
    hit = _PACKED.get(id(scenario))
    if hit is not None and hit[0] is scenario:
        return hit[1]
    grids, vals, fp = pack_scenario(scenario)
    pk = _Packed(grids, vals, (masks_for(vals[1]), masks_for(vals[2])), fp)
    if len(_PACKED) > 8:
        _PACKED.clear()
    _PACKED[id(scenario)] = (scenario, pk)
    return pk
