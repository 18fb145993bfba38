"""Independent plan validator: is a planned path flyable, descending, clear and aligned?

It reads only the shared path representation (:mod:`aclm_planner.paths` data classes) and
recomputes every point itself (its own arc formula), so an error in the search, the
Dubins code or the path builder cannot hide in both. It never imports ``search``,
``search_expand``, ``dubins`` or ``dubins_csc``.

Checks (each a :class:`Check` with a human detail; the plan is valid iff all pass):

==================  ========================================================================
``finite``          at least one segment; every number finite
``starts_at_state`` first point within ``POS_TOL_FT`` and course within ``COURSE_TOL_DEG``
                    of the aircraft state
``continuity``      consecutive segments join: position ``POS_TOL_FT``, course
                    ``COURSE_TOL_DEG``, altitude ``ALT_TOL_FT`` (course continuous, no jumps)
``never_climbs``    every gamma >= 0 and every altitude at or below its predecessor
``turn_radius``     every arc radius >= the aircraft's R - ``RADIUS_TOL_FT``
``approach_fix``    the final-approach start E lies on the runway centreline (cross-track
                    <= ``XTRACK_TOL_FT``), ``FIX_MIN_FT`` .. d_f + 2R + ``FIX_EXTRA_FT`` before
                    the threshold, course within ``COURSE_TOL_DEG`` of the runway heading,
                    and its steady glide angle to the threshold (less the height of the speed
                    change at E) in [gamma_bg, gamma_FE](chi_t) +- ``GAMMA_TOL_DEG``
``ends_at_runway``  the last point is the threshold (``END_TOL_FT``) on the runway heading,
                    crossing it between the elevation and ``TCH_MAX_FT`` above it
                    (+- ``ALT_END_TOL_FT``); the approach-fix glide angle above is measured
                    to that crossing point
``glide_feasible``  every straight's steady glide (gamma without the height of its speed change,
                    ``Segment.energy_ft``) in [gamma_bg, gamma_FE] of its course +- tol
``energy_closure``  kinetic energy closes: at every segment end, the height the plan charges
                    for its speed changes (sum of ``energy_ft``) is at most
                    ``ENERGY_DEFICIT_FT`` less than (v^2 - v_0^2) / 2g recomputed here from the
                    airspeeds (v_0 the start airspeed), and at the threshold at most
                    ``ENERGY_SURPLUS_FT`` more (an unclaimed slow-down: arrives high)
``airspeed``        every segment's airspeed within [v_bg, v_FE] of the airframe
``outside_nofly``   no point (every ``NOFLY_STEP_FT``) inside a prohibited polyhedron,
                    exact membership ``scenario.nofly.contains(lat, lon, alt_ft)``
``traffic_separation``  only when a traffic picture is given: no point (every
                    ``TRAFFIC_STEP_S`` of flight, whole path to the threshold) inside the hard
                    minimum of a predicted track (from ``minima.hard_after_s`` on); the detail and
                    :attr:`ValidationReport.separation` give the minimum predicted separation
                    and whether the separation minima were kept. Its own clock: the time of
                    each point from the segment airspeeds through the given ground-speed
                    function, and the prediction of :mod:`aclm_airspace.live.prediction`
                    (numpy), not the planner's compiled term.
==================  ========================================================================
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aclm_airspace.live.prediction import NM_FT, Separation, TrafficPicture
from aclm_planner.paths import FlightPath, Segment
from aclm_planner.units import FT_TO_M, G0_MS2, NM_TO_FT, SI_KT_TO_FT_S

__all__ = ["Check", "ValidationReport", "RunwayGeometry", "validate_plan", "path_separation", "POS_TOL_FT",
           "COURSE_TOL_DEG", "ENERGY_DEFICIT_FT", "ENERGY_SURPLUS_FT"]

POS_TOL_FT = 1.0
COURSE_TOL_DEG = 0.5
ALT_TOL_FT = 1.0
RADIUS_TOL_FT = 1.0
XTRACK_TOL_FT = 30.0
FIX_MIN_FT = 1000.0
FIX_EXTRA_FT = 700.0
GAMMA_TOL_DEG = 0.05
END_TOL_FT = 30.0
ALT_END_TOL_FT = 20.0
#: Highest threshold-crossing height (ft above the elevation) a plan may aim at (search: 50 ft).
TCH_MAX_FT = 50.0
NOFLY_STEP_FT = 50.0
#: time step of the traffic-separation samples (s): 1 s of a glide is ~150 ft, the minima are miles
TRAFFIC_STEP_S = 1.0
#: Largest energy deficit (ft) a plan may carry: height its profile owes the kinetic energy of
#: its speed changes but does not charge. 25 ft: the planner charges v^2/2g less its polar
#: correction (aclm_planner.glide.energy), which for an acceleration across the whole
#: [v_bg, v_FE] band of c182_jsbsim (80 -> 100 kt) is 22 ft; anything beyond is a plan error.
ENERGY_DEFICIT_FT = 25.0
#: Largest energy surplus (ft) at the threshold (the guidance bleeds it by flying faster).
ENERGY_SURPLUS_FT = 50.0
_G_FT_S2 = G0_MS2 / FT_TO_M
_KT_TO_FT_S = SI_KT_TO_FT_S
D_FINAL_FT = NM_TO_FT


@dataclass(frozen=True)
class Check:
    name: str
    passed: bool
    detail: str


@dataclass(frozen=True)
class ValidationReport:
    """``valid`` iff every check passed; ``checks`` in the order of the module table;
    ``separation`` the closest predicted approach to traffic (None when no picture was given)."""

    valid: bool
    checks: tuple[Check, ...]
    separation: Separation | None = None

    def failed(self) -> list[str]:
        return [c.name for c in self.checks if not c.passed]

    def as_message(self) -> dict:
        """``common/v1#/$defs/validity`` payload."""
        return {"valid": bool(self.valid),
                "checks": [{"name": c.name, "passed": bool(c.passed), "detail": c.detail[:2000]}
                           for c in self.checks]}


@dataclass(frozen=True)
class RunwayGeometry:
    """Landing runway end in the local frame: threshold ``x_ft, y_ft`` (east/north ft),
    ``elevation_ft`` (MSL) and landing ``heading_deg`` (true)."""

    x_ft: float
    y_ft: float
    elevation_ft: float
    heading_deg: float


def _angle_diff(a: float, b: float) -> float:
    return abs((a - b + 180.0) % 360.0 - 180.0)


def _points(seg: Segment, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The validator's own pose formula: (x, y, course, h) at distances s along seg."""
    c0 = math.radians(seg.course0_deg)
    h = seg.h0_ft - s * math.tan(math.radians(seg.gamma_deg))
    if seg.kind != "arc" or seg.turn_deg == 0.0:
        return seg.x0_ft + s * math.sin(c0), seg.y0_ft + s * math.cos(c0), np.full_like(s, seg.course0_deg), h
    turn = math.radians(seg.turn_deg)
    r = seg.length_ft / abs(turn)
    # centre on the inside of the turn, perpendicular to the start course
    nx, ny = math.cos(c0), -math.sin(c0)  # unit vector to the right of the course
    sign = 1.0 if turn > 0 else -1.0
    cx, cy = seg.x0_ft + sign * r * nx, seg.y0_ft + sign * r * ny
    phi = sign * s / r
    # rotate the start radius vector (start - centre) clockwise by phi (course increases)
    vx, vy = seg.x0_ft - cx, seg.y0_ft - cy
    x = cx + vx * np.cos(phi) + vy * np.sin(phi)
    y = cy - vx * np.sin(phi) + vy * np.cos(phi)
    return x, y, seg.course0_deg + np.degrees(phi), h


def _end(seg: Segment) -> tuple[float, float, float, float]:
    x, y, c, h = _points(seg, np.array([seg.length_ft]))
    return float(x[0]), float(y[0]), float(c[0]), float(h[0])


def _steady_gamma_deg(seg: Segment) -> float:
    """The segment's steady glide angle (deg): its descent less the height of its speed change."""
    drop = seg.length_ft * math.tan(math.radians(seg.gamma_deg)) - seg.energy_ft
    return math.degrees(math.atan2(drop, seg.length_ft))


def _energy_closure(segs: tuple[Segment, ...], start_airspeed_kt: float | None) -> Check:
    """``energy_closure``: the heights the plan charges for speed changes against v^2/2g.

    Required at the end of segment i: (v_i^2 - v_0^2) / 2g (the kinetic energy is a state, so
    only the end speeds count); charged: the sum of ``energy_ft`` up to i. Deficit = required -
    charged (> 0: the plan assumes energy the aircraft does not have and arrives low).
    """
    v0 = segs[0].airspeed_kt if start_airspeed_kt is None else float(start_airspeed_kt)
    if not (math.isfinite(v0) and v0 > 0):
        return Check("energy_closure", False, f"start airspeed {v0!r} kt is not a positive number")
    v = np.array([s.airspeed_kt for s in segs]) * _KT_TO_FT_S
    required = (v * v - (v0 * _KT_TO_FT_S) ** 2) / (2.0 * _G_FT_S2)
    deficit = required - np.cumsum([s.energy_ft for s in segs])
    worst = int(np.argmax(deficit))
    end = float(deficit[-1])
    ok = float(deficit[worst]) <= ENERGY_DEFICIT_FT and -end <= ENERGY_SURPLUS_FT
    return Check("energy_closure", ok, f"kinetic energy at the threshold: {-end:+.1f} ft against the plan "
                 f"(allowed -{ENERGY_DEFICIT_FT:g}..+{ENERGY_SURPLUS_FT:g}); largest deficit {deficit[worst]:.1f} ft "
                 f"after segment {worst}; {int(np.count_nonzero(np.diff(v) != 0))} speed changes")


def validate_plan(path: FlightPath, *, start: tuple[float, float, float, float], runway: RunwayGeometry,
                  turn_radius_ft: float, v_bg_kt: float, v_fe_kt: float, gamma_bg_deg, gamma_fe_deg,
                  scenario=None, d_final_ft: float = D_FINAL_FT, traffic: TrafficPicture | None = None,
                  ground_speed_kt=None, start_airspeed_kt: float | None = None,
                  gamma_ref_deg=None) -> ValidationReport:
    """Validate ``path`` against the aircraft, the runway and the prohibited airspace.

    Parameters
    ----------
    path : FlightPath, local frame (ft).
    start : (x_ft, y_ft, course_deg, h_ft) aircraft state in the local frame.
    runway : RunwayGeometry of the landing runway end.
    turn_radius_ft, v_bg_kt, v_fe_kt : aircraft limits (R, [v_bg, v_FE]).
    gamma_bg_deg, gamma_fe_deg : callables course_deg -> deg (GlideModel methods).
    scenario : provides ``frame.to_geodetic`` and ``nofly.contains``; None skips the no-fly check
        (the check is then reported as failed, never silently passed).
    traffic : TrafficPicture in the same local frame, t = 0 at the path's start; None: no
        ``traffic_separation`` check (no traffic input at all), an empty picture: checked, passes.
    ground_speed_kt : callable(course_deg (N,), airspeed_kt (N,)) -> kt, the wind triangle; needed
        with ``traffic`` (without it the check fails: the path's clock is unknown).
    start_airspeed_kt : true airspeed at the start (kt) for the energy closure; None = the
        first segment's.
    gamma_ref_deg : callable course_deg -> deg, the glide at v_ref (GlideModel method), or None.
        Given, the lower edge of the glide window of a course is the shallower of the glides at
        v_bg and at v_ref: into a headwind above ~16 kt (c182_jsbsim) the faster v_ref glides
        shallower over the ground than v_bg (25 kt on course 290: 8.115 against 8.305 deg), and
        every angle between the two is flown at a speed between them.
    """
    gamma_lo_deg = gamma_bg_deg if gamma_ref_deg is None else \
        (lambda c: np.minimum(gamma_bg_deg(c), gamma_ref_deg(c)))
    checks: list[Check] = []
    segs = path.segments
    nums = [v for s in segs for v in (s.x0_ft, s.y0_ft, s.course0_deg, s.length_ft, s.turn_deg, s.h0_ft,
                                      s.gamma_deg, s.airspeed_kt)]
    finite = bool(segs) and all(math.isfinite(v) for v in nums) and all(s.length_ft >= 0 for s in segs)
    checks.append(Check("finite", finite, f"{len(segs)} segments" + ("" if finite else ", non-finite values")))
    if not finite:
        return ValidationReport(False, tuple(checks))

    # start
    s0 = segs[0]
    dpos = math.hypot(s0.x0_ft - start[0], s0.y0_ft - start[1])
    dc = _angle_diff(s0.course0_deg, start[2])
    dh = abs(s0.h0_ft - start[3])
    ok = dpos <= POS_TOL_FT and dc <= COURSE_TOL_DEG and dh <= ALT_TOL_FT
    checks.append(Check("starts_at_state", ok, f"offset {dpos:.2f} ft, course {dc:.3f} deg, alt {dh:.2f} ft"))

    # continuity
    worst: tuple[float, ...] = (0.0, 0.0, 0.0)
    bad = -1
    for i in range(len(segs) - 1):
        x, y, c, h = _end(segs[i])
        n = segs[i + 1]
        e = (math.hypot(n.x0_ft - x, n.y0_ft - y), _angle_diff(n.course0_deg, c), abs(n.h0_ft - h))
        worst = tuple(max(a, b) for a, b in zip(worst, e))
        if bad < 0 and (e[0] > POS_TOL_FT or e[1] > COURSE_TOL_DEG or e[2] > ALT_TOL_FT):
            bad = i
    checks.append(Check("continuity", bad < 0, f"max gap {worst[0]:.3f} ft, {worst[1]:.4f} deg, {worst[2]:.3f} ft"
                        + ("" if bad < 0 else f"; first break after segment {bad}")))

    # never climbs
    min_gamma = min(s.gamma_deg for s in segs)
    rises = [i for i in range(len(segs) - 1) if segs[i + 1].h0_ft > _end(segs[i])[3] + 1e-6]
    ok = min_gamma >= -1e-9 and not rises
    detail = f"min gamma {min_gamma:.4f} deg" + (f", rises at {rises[:5]}" if rises else "")
    checks.append(Check("never_climbs", ok, detail))

    # turn radius
    radii = [s.length_ft / math.radians(abs(s.turn_deg)) for s in segs if s.kind == "arc" and s.turn_deg != 0]
    rmin = min(radii) if radii else math.inf
    checks.append(Check("turn_radius", rmin >= turn_radius_ft - RADIUS_TOL_FT,
                        f"min radius {rmin:.1f} ft vs R = {turn_radius_ft:.1f} ft ({len(radii)} arcs)"))

    # approach fix and runway end
    hdg = runway.heading_deg
    ux, uy = math.sin(math.radians(hdg)), math.cos(math.radians(hdg))
    if path.approach_index < len(segs):
        e_seg = segs[path.approach_index]
        ex, ey, ec, eh = e_seg.x0_ft, e_seg.y0_ft, e_seg.course0_deg, e_seg.h0_ft
    else:
        ex, ey, ec, eh = _end(segs[-1])
    rx, ry = runway.x_ft - ex, runway.y_ft - ey
    along = rx * ux + ry * uy
    xtrack = abs(-rx * uy + ry * ux)
    lx, ly, lc, lh = _end(segs[-1])
    # glide from E to the path's own threshold-crossing point (z .. z + TCH_MAX_FT)
    # steady glide: the height the final's speed change at E spends (or gives back) is not glide
    final_energy = sum(s.energy_ft for s in segs[path.approach_index:])
    gam = math.degrees(math.atan2(eh - max(lh, runway.elevation_ft) - final_energy, max(along, 1e-6)))
    g_lo, g_hi = float(gamma_lo_deg(hdg)), float(gamma_fe_deg(hdg))
    ok = (xtrack <= XTRACK_TOL_FT and FIX_MIN_FT <= along <= d_final_ft + 2 * turn_radius_ft + FIX_EXTRA_FT
          and _angle_diff(ec, hdg) <= COURSE_TOL_DEG + 0.5
          and g_lo - GAMMA_TOL_DEG <= gam <= g_hi + GAMMA_TOL_DEG)
    checks.append(Check("approach_fix", ok, f"{along:.0f} ft before threshold, cross-track {xtrack:.1f} ft, "
                        f"course error {_angle_diff(ec, hdg):.2f} deg, glide {gam:.3f} deg in "
                        f"[{g_lo:.3f}, {g_hi:.3f}]"))
    dend = math.hypot(lx - runway.x_ft, ly - runway.y_ft)
    finals_straight = all(s.kind == "straight" and _angle_diff(s.course0_deg, hdg) <= COURSE_TOL_DEG + 0.5
                          for s in segs[path.approach_index:])
    tch = lh - runway.elevation_ft
    ok = dend <= END_TOL_FT and -ALT_END_TOL_FT <= tch <= TCH_MAX_FT + ALT_END_TOL_FT and finals_straight
    checks.append(Check("ends_at_runway", ok, f"end {dend:.1f} ft from threshold, {lh - runway.elevation_ft:+.1f} ft "
                        f"above it, final straight and aligned: {finals_straight}"))

    # glide feasibility of straights (one vectorised call per bound) and airspeed schedule
    idx = [i for i, s in enumerate(segs) if s.kind == "straight" and s.length_ft > 1.0]
    worst_g = ""
    ok = True
    if idx:
        courses = np.array([segs[i].course0_deg % 360.0 for i in idx])
        lo_all = np.atleast_1d(np.asarray(gamma_lo_deg(courses), dtype=float))
        hi_all = np.atleast_1d(np.asarray(gamma_fe_deg(courses), dtype=float))
        for i, lo, hi in zip(idx, lo_all, hi_all):
            steady = _steady_gamma_deg(segs[i])
            if not lo - GAMMA_TOL_DEG <= steady <= hi + GAMMA_TOL_DEG:
                ok = False
                worst_g = worst_g or f"segment {i}: steady gamma {steady:.3f} not in [{lo:.3f}, {hi:.3f}]"
    checks.append(Check("glide_feasible", ok, worst_g or "every straight within [gamma_bg, gamma_FE]"))
    checks.append(_energy_closure(segs, start_airspeed_kt))
    vs = [s.airspeed_kt for s in segs]
    ok = min(vs) >= v_bg_kt - 1e-6 and max(vs) <= v_fe_kt + 1e-6
    checks.append(Check("airspeed", ok, f"airspeed {min(vs):.2f}..{max(vs):.2f} kt within [{v_bg_kt}, {v_fe_kt}] kt"))

    # prohibited airspace, exact membership
    if scenario is None or getattr(scenario, "nofly", None) is None:
        checks.append(Check("outside_nofly", False, "no scenario given: prohibited airspace not checked"))
    else:
        xs, ys, hs = [], [], []
        for s in segs:
            n_steps = max(1, int(math.ceil(s.length_ft / NOFLY_STEP_FT)))
            x_s, y_s, _, h_s = _points(s, np.linspace(0.0, s.length_ft, n_steps + 1))
            xs.append(x_s)
            ys.append(y_s)
            hs.append(h_s)
        px, py, ph = np.concatenate(xs), np.concatenate(ys), np.concatenate(hs)
        lat, lon = (np.asarray(a) for a in scenario.frame.to_geodetic(px * FT_TO_M, py * FT_TO_M))
        inside = np.zeros(len(px), dtype=np.bool_)
        cand = np.ones(len(px), dtype=np.bool_)
        bounds = getattr(scenario.nofly, "latlon_bounds", None)
        if callable(bounds) and len(scenario.nofly):  # exact pre-filter: the prisms' lat/lon box
            la0, la1, lo0, lo1 = bounds()
            m = 1e-4  # deg (~10 m): edges straight in the frame bulge far less in lat/lon
            cand = (lat >= la0 - m) & (lat <= la1 + m) & (lon >= lo0 - m) & (lon <= lo1 + m)
        if cand.any():
            inside[cand] = np.asarray(scenario.nofly.contains(lat[cand], lon[cand], ph[cand]), dtype=bool)
        n_in = int(np.count_nonzero(inside))
        checks.append(Check("outside_nofly", n_in == 0, f"{n_in} of {len(px)} points inside prohibited airspace "
                            f"({int(cand.sum())} near it tested exactly)"))
    separation = None
    if traffic is not None:
        if ground_speed_kt is None:
            checks.append(Check("traffic_separation", False, "no ground-speed function: the path's clock is unknown"))
        else:
            separation = path_separation(segs, traffic, ground_speed_kt)
            mins = traffic.minima
            checks.append(Check("traffic_separation", separation.hard_kept,
                                separation.describe() + f" (minima {mins.horizontal_nm:g} NM / "
                                f"{mins.vertical_ft:g} ft, hard {mins.hard_horizontal_nm:g} NM / "
                                f"{mins.hard_vertical_ft:g} ft from {mins.hard_after_s:g} s on)"))
    return ValidationReport(all(c.passed for c in checks), tuple(checks), separation)


def path_separation(segs, traffic: TrafficPicture, ground_speed_kt, from_t_s: float = 0.0) -> Separation:
    """Closest predicted approach of the path ``segs`` (from ``from_t_s`` s after its start on; the
    whole path by default) to ``traffic``, on the validator's own clock (see the module table)."""
    ts, xs, ys, hs = [], [], [], []
    t0 = 0.0
    for s in segs:
        vg_kt = float(np.asarray(ground_speed_kt(np.array([s.course0_deg % 360.0]), np.array([s.airspeed_kt])))[0])
        if s.kind == "arc" and s.turn_deg != 0.0:  # the course turns: the ground speed at its middle
            mid = (s.course0_deg + 0.5 * s.turn_deg) % 360.0
            vg_kt = float(np.asarray(ground_speed_kt(np.array([mid]), np.array([s.airspeed_kt])))[0])
        vg = max(vg_kt, 1.0) * NM_FT / 3600.0
        dur = s.length_ft / vg
        n = max(1, int(math.ceil(dur / TRAFFIC_STEP_S)))
        x, y, _, h = _points(s, np.linspace(0.0, s.length_ft, n + 1))
        ts.append(t0 + np.linspace(0.0, dur, n + 1))
        xs.append(x)
        ys.append(y)
        hs.append(h)
        t0 += dur
    t, x, y, h = (np.concatenate(v) for v in (ts, xs, ys, hs))
    keep = t >= from_t_s
    return traffic.separation(t[keep], x[keep], y[keep], h[keep])
