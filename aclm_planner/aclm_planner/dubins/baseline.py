"""Minimum-risk 3-D Dubins baseline (docs/ALGORITHM.md 7; [C] ``minRiskDubins``).

Horizontal geometry: planar CSC words (RSR, RSL, LSR, LSL) at radius R in the local
frame (:mod:`aclm_planner.kernels.dubins_csc`) from the start pose s_0 to the approach fix s_N on
the runway heading. Altitude: per-segment angles from callables - arcs at
gamma_turn(chi_start, dchi) of the turn table (long turns split, :func:`turn_gamma_deg`),
straights at gamma_opt of **their own course** (or gamma_bg if limited reachability).

Per word, the altitude error ``err = dh - dh*`` (dh* = h_0 - h_N) decides:

* ``|err| <= 3 ft``: the word as built.
* too high (``err < -3 ft``): candidates that burn the excess -
  **S-turn** left and right (an intermediate waypoint m* offset by x from the middle of
  the straight, two shortest CSC legs; x found by bracketing + bisection instead of the
  reference's fixed-gain iteration on the apex angle, accepted within 5 ft),
  **steepen** (the straight alone at up to gamma_FE of its course), and **loiter** (k full
  orbits added to the first arc, the residual absorbed by the straight within
  [gamma_bg, gamma_FE]). The steepen and loiter variants are this port's additions
  (documented extension; the reference only has S-turns).
* too low (``err > 3 ft``): **slope reduction** of the straight, accepted only within
  [gamma_bg, gamma_FE] of its course, with altitudes re-propagated (fixes [BUG] 7.2).

Detour (this port's addition, a last resort): when no word and no variant meets the fix, not
even with the end moved out (the typical case: high and close with a 3000-ft turn radius, where
one orbit overshoots the excess and the straight is too short to steepen or S-turn), a first turn
of 0..360 deg either way followed by one CSC word, its angle chosen so that the path meets the fix
inside the final-glide window (the final flown steeper than the baseline's). A site that
:func:`dubins_reach` calls reachable (some word arrives at or above the fix) then gets a path:
a glider can always spend height it has, and the ranking and the baseline agree on reachability.

Goal extension (docs/ALGORITHM.md 7.2 step 2): while the start is closer than 2R to the end,
the end moves 0.1 R back along chi_t + 180 and its altitude rises by 0.1 R tan gamma_opt(chi_t).
The end altitude is then clipped into the final-glide window [gamma_bg, gamma_FE](chi_t) to
the threshold (the search's goal-test window), because h_N = z + d_f tan gamma_bg^site
uses the bearing s_0 -> threshold and can give a final shallower than best glide.
The chosen candidate has the lowest risk objective (sigma_a, or sigma_t in the joint
campaign), evaluated with a caller-supplied function (coarse dt for selection). A final
straight approach to the threshold is appended.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

from aclm_planner.glide.tables import tables_for
from aclm_planner.kernels.dubins_csc import WORDS, csc_word, shortest_csc
from aclm_planner.kernels.dubins_loss import two_leg_loss
from aclm_planner.paths import FlightPath, PathBuilder, Segment
from aclm_planner.problem import SiteProblem, airspeed_for_gamma_kt, turn_gamma_deg
from aclm_planner.units import NM_TO_FT

__all__ = ["DubinsResult", "min_risk_dubins", "dubins_variants", "finish_dubins", "csc_segments",
           "append_final_approach", "dubins_end", "dubins_reach", "ALT_MATCH_FT", "HOLD_RADII_NM",
           "HOLD_FIX_RADII_NM"]

ALT_MATCH_FT = 3.0  #: |err| band of "as built"
STURN_ACCEPT_FT = 5.0  #: S-turn acceptance band
X_MAX_FT = 40.0 * NM_TO_FT  #: largest S-turn offset tried
EXTENSION_FRACTIONS = (0.25, 0.5, 1.0, 1.5, 2.0)  #: end extensions tried (x R) when nothing meets the fix
DETOUR_STEP_DEG = 10.0  #: first-turn angle step of the last-resort detour scan (:func:`_detours`)
DETOUR_WINDOW_MARGIN_FT = 20.0  #: margin kept inside the fix's final-glide window by a detour


@dataclass
class DubinsResult:
    """``path`` (None if no Dubins solution), ``reason`` (why / what), ``candidates`` [(label, objective)]."""

    path: FlightPath | None
    reason: str
    candidates: list[tuple[str, float]] = field(default_factory=list)


def _tan(deg: float) -> float:
    return math.tan(math.radians(deg))


def csc_segments(p: SiteProblem, b: PathBuilder, d1: float, ls: float, d2: float, psi: float,
                 straight_gamma: float | None = None, extra_orbits: int = 0) -> PathBuilder:
    """Append arc (d1 + 360 k), straight (ls on psi) and arc (d2) to builder ``b``."""
    glide, r = p.glide, p.turn_radius_ft
    v_turn = glide.v_ref_kt
    turn1 = d1 + math.copysign(360.0 * extra_orbits, d1 if d1 != 0 else 1.0)
    if abs(turn1) > 1e-9:
        b.arc(r, turn1, turn_gamma_deg(glide, b.c, turn1), v_turn, "turn")
    g = p.straight_gamma_deg(psi) if straight_gamma is None else straight_gamma
    if ls > 1e-9:
        b.straight(ls, g, airspeed_for_gamma_kt(glide, psi, g), "leg")
    if abs(d2) > 1e-9:
        b.arc(r, d2, turn_gamma_deg(glide, b.c, d2), v_turn, "turn")
    return b


def append_final_approach(p: SiteProblem, b: PathBuilder, crossing_height_ft: float = 0.0) -> PathBuilder:
    """Mark E (current point) and append the straight final approach to the threshold, descending
    to ``crossing_height_ft`` above its elevation (the baseline: 0; the search: 50 ft).

    Energy-true (``b.speed_change`` set): the final's airspeed v(gamma) and its speed change at E
    are solved together, so that the steady glide at gamma plus the height of the change at E
    ends at the crossing height (:func:`final_glide_deg`)."""
    b.mark_approach()
    d = p.final_distance_ft(b.x, b.y)
    if d > 1.0:
        gamma = final_glide_deg(p, b, d, b.h - (p.zt_ft + crossing_height_ft))
        b.straight(d, gamma, airspeed_for_gamma_kt(p.glide, b.c, gamma), "final")
    return b


def final_glide_deg(p: SiteProblem, b: PathBuilder, d_ft: float, drop_ft: float) -> float:
    """Steady glide angle (deg) of a final of ``d_ft`` that loses ``drop_ft`` in all, the height of
    the speed change at its start included: the root of d tan(g) + change(v(g)) = drop, which
    increases with g (v(g) and its change grow with g). Without a
    root in [gamma_bg, gamma_FE] of the course the nearer edge, so the final ends off the crossing
    height and the validator says so (without energy accounting: the geometric atan(drop / d))."""
    if b.speed_change is None or b.v is None:
        return math.degrees(math.atan2(drop_ft, d_ft))
    t = tables_for(p.glide)
    lo, hi = t.bg(b.c), t.fe(b.c)

    def excess(g: float) -> float:  # height left over (ft) at the threshold flying the final at g
        return drop_ft - d_ft * _tan(g) - b.change_height_ft(airspeed_for_gamma_kt(p.glide, b.c, g)) - b.carry_ft

    if excess(lo) < 0.0:
        return lo
    if excess(hi) > 0.0:
        return hi
    for _ in range(40):  # bisection to 1e-12 deg of the window
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if excess(mid) > 0.0 else (lo, mid)
    return 0.5 * (lo + hi)


def _loss(segs: list[Segment]) -> float:
    return segs[0].h0_ft - segs[-1].h1_ft if segs else 0.0


def dubins_end(p: SiteProblem, extra_ft: float = 0.0) -> tuple[float, float, float, float]:
    """End pose of the Dubins baseline: (x_ft, y_ft, h_ft, goal extension ft), heading chi_N.

    The approach fix, moved back along chi_t + 180 in steps of 0.1 R while the start is closer
    than 2R to it (docs/ALGORITHM.md 7.2 step 2), its altitude raised along gamma_opt(chi_t); then
    clipped into the final-glide window [gamma_bg, gamma_FE](chi_t) to the threshold (the
    search's goal-test window): h_N = z + d_f tan gamma_bg^site uses the bearing s_0 -> threshold
    and can give a final shallower than best glide (a tailwind bearing, a headwind runway).
    ``extra_ft`` moves the end that much further out first (a longer straight-in final).
    """
    back = math.radians(p.chiN_deg + 180.0)
    step = 0.1 * p.turn_radius_ft
    g_t = p.straight_gamma_deg(p.chiN_deg)
    moved = float(extra_ft)  # an extension asked for by the caller (see min_risk_dubins)
    ex, ey = p.xN_ft + moved * math.sin(back), p.yN_ft + moved * math.cos(back)
    eh = p.hN_ft + moved * _tan(g_t)
    while math.hypot(ex - p.x0_ft, ey - p.y0_ft) < 2.0 * p.turn_radius_ft and moved < 40 * step:
        ex += step * math.sin(back)
        ey += step * math.cos(back)
        eh += step * _tan(g_t)
        moved += step
    d = max(p.final_distance_ft(ex, ey), 1.0)
    lo = p.zt_ft + d * _tan(tables_for(p.glide).bg(p.chiN_deg)) + 1.0
    hi = p.zt_ft + d * _tan(tables_for(p.glide).fe(p.chiN_deg)) - 1.0
    return ex, ey, min(max(eh, lo), max(hi, lo)), moved


def dubins_reach(p: SiteProblem, straight: str = "bg") -> tuple[float, str]:
    """Altitude to spare (ft; < 0: short) at the Dubins end pose, and the CSC word that gives it.

    The least-loss word of the four, flown with its straight at best glide gamma_bg of its
    course and its arcs at the turn table: if that word arrives at or above the end altitude
    of :func:`dubins_end`, the baseline reaches the site (slope reduction within
    [gamma_bg, gamma_FE] or S-turns absorb the rest); if no word does, no CSC path at the
    aircraft's shallowest glide does. ``(-inf, "")`` when no word exists. ``straight="ref"``
    flies the straights at gamma_opt instead (the search's nominal angle).
    """
    ex, ey, eh, _ = dubins_end(p)
    tab, r = tables_for(p.glide), p.turn_radius_ft
    best, best_word = -math.inf, ""
    for w in range(4):
        ok, d1, ls, d2, psi = csc_word(p.x0_ft, p.y0_ft, p.chi0_deg, ex, ey, p.chiN_deg, r, w)
        if not ok:
            continue
        loss = ls * _tan(tab.bg(psi) if straight == "bg" else tab.ref(psi))
        if abs(d1) > 1e-9:
            loss += r * math.radians(abs(d1)) * _tan(tab.turn(p.chi0_deg, d1))
        if abs(d2) > 1e-9:
            loss += r * math.radians(abs(d2)) * _tan(tab.turn(psi, d2))
        spare = p.h0_ft - eh - loss
        if spare > best:
            best, best_word = spare, WORDS[w]
    return best, best_word


class _Builder:
    """Builds candidate manoeuvres from s_0 to the (possibly extended) end pose."""

    def __init__(self, p: SiteProblem, extra_ft: float = 0.0):
        self.p = p
        ex, ey, eh, moved = dubins_end(p, extra_ft)
        self.end = (ex, ey, p.chiN_deg, eh)
        self.moved_ft = moved
        self.target_loss = p.h0_ft - eh

    def start(self) -> PathBuilder:
        return self.p.path_builder()

    def word(self, w: int, **kw) -> list[Segment] | None:
        p, (ex, ey, ec, _) = self.p, self.end
        ok, d1, ls, d2, psi = csc_word(p.x0_ft, p.y0_ft, p.chi0_deg, ex, ey, ec, p.turn_radius_ft, w)
        if not ok:
            return None
        return csc_segments(p, self.start(), d1, ls, d2, psi, **kw).segments

    def two_leg(self, mx: float, my: float, mc: float) -> list[Segment] | None:
        """Shortest CSC to the via pose (mx, my, mc) ft/ft/deg, then shortest CSC to the end."""
        p, (ex, ey, ec, _) = self.p, self.end
        r = p.turn_radius_ft
        w1, _, d1, l1, e1, psi1 = shortest_csc(p.x0_ft, p.y0_ft, p.chi0_deg, mx, my, mc, r)
        if w1 < 0:
            return None
        b = csc_segments(p, self.start(), d1, l1, e1, psi1)
        w2, _, d2, l2, e2, psi2 = shortest_csc(b.x, b.y, b.c, ex, ey, ec, r)
        if w2 < 0:
            return None
        return csc_segments(p, b, d2, l2, e2, psi2).segments


def _straight_index(segs: list[Segment]) -> int:
    for i, s in enumerate(segs):
        if s.kind == "straight":
            return i
    return -1


def _restraighten(p: SiteProblem, segs: list[Segment], err_ft: float, orbits: int = 0,
                  bld: _Builder | None = None, w: int = 0) -> list[Segment] | None:
    """Change the straight's angle to absorb ``err_ft`` (>0: lose less) within [gamma_bg, gamma_FE]."""
    i = _straight_index(segs)
    if i < 0 or segs[i].length_ft < 1.0:
        return None
    s = segs[i]
    # steady part of its descent: the height of its speed change (energy_ft) is charged again on rebuild
    g_new = math.degrees(math.atan((s.length_ft * _tan(s.gamma_deg) - s.energy_ft - err_ft) / s.length_ft))
    tab = tables_for(p.glide)
    lo, hi = tab.bg(s.course0_deg), tab.fe(s.course0_deg)
    if not lo - 1e-9 <= g_new <= hi + 1e-9:
        return None
    g_new = min(max(g_new, lo), hi)
    assert bld is not None
    return bld.word(w, straight_gamma=g_new, extra_orbits=orbits)


def _bisect_into_band(err, lo: float, hi: float, *, below, accept, done=None, iterations: int = 60) -> float | None:
    """Bisect the bracket [lo, hi] of ``err`` (below the band at ``lo``, above it at ``hi``) into a band.

    ``below(e)`` says the error is on ``lo``'s side, ``accept(e)`` that it is in the band; the
    last accepted point is kept and bisection goes on until ``done(e)`` (default: ``accept``) or
    ``iterations`` evaluations. A non-finite error (no path there) counts as above the band.
    Returns the accepted point, or None. The errors of these callers are continuous inside a
    bracket except at a jump (a turn wrapping through 360 deg), where no point may be accepted.
    """
    done = accept if done is None else done
    best = None
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        e = err(mid)
        if math.isfinite(e) and accept(e):
            best = mid
            if done(e):
                break
        if math.isfinite(e) and below(e):
            lo = mid
        else:
            hi = mid
    return best


def _sturn(p: SiteProblem, bld: _Builder, base: list[Segment], side: float) -> list[Segment] | None:
    i = _straight_index(base)
    if i < 0:
        return None
    st = base[i]
    c = math.radians(st.course0_deg)
    mx = st.x0_ft + 0.5 * st.length_ft * math.sin(c)
    my = st.y0_ft + 0.5 * st.length_ft * math.cos(c)
    n = c + side * math.pi / 2.0
    target = bld.target_loss
    r, tab = p.turn_radius_ft, tables_for(p.glide)
    tab_s = tab.tab_bg if p.limited else tab.tab_ref
    ex, ey, ec, _ = bld.end

    def err(x: float) -> float:  # altitude error of the offset x (inf: no path); compiled, no segments built
        ok, loss = two_leg_loss(p.x0_ft, p.y0_ft, p.chi0_deg, p.h0_ft, mx + x * math.sin(n), my + x * math.cos(n),
                                st.course0_deg, ex, ey, ec, r, tab_s, tab.tg)
        return loss - target if ok else math.inf

    lo, hi = 0.0, max(1000.0, 0.5 * st.length_ft)
    e_hi = err(hi)
    while e_hi < 0 and hi < X_MAX_FT:
        lo, hi = hi, hi * 2.0
        e_hi = err(hi)
    if e_hi < 0 or math.isinf(e_hi):
        return None
    best: float | None
    if abs(e_hi) <= ALT_MATCH_FT:
        best = hi
    else:
        best = _bisect_into_band(err, lo, hi, below=lambda e: e < 0, accept=lambda e: abs(e) <= STURN_ACCEPT_FT,
                                 done=lambda e: abs(e) <= ALT_MATCH_FT, iterations=60)
        if best is None and abs(e_hi) <= STURN_ACCEPT_FT:
            best = hi
    if best is None:
        return None
    return bld.two_leg(mx + best * math.sin(n), my + best * math.cos(n), st.course0_deg)


def _loiter(p: SiteProblem, bld: _Builder, w: int, base: list[Segment], excess_ft: float) -> list[Segment] | None:
    glide, r = p.glide, p.turn_radius_ft
    d1 = base[0].turn_deg if base and base[0].kind == "arc" else 1.0
    side = 1.0 if d1 >= 0 else -1.0
    orbit_loss = 2 * math.pi * r * _tan(turn_gamma_deg(glide, p.chi0_deg, side * 360.0))
    k0 = int(excess_ft // orbit_loss)
    for k in (k0, k0 + 1):
        if k < 1:
            continue
        segs = bld.word(w, extra_orbits=k)
        if segs is None:
            continue
        err = _loss(segs) - bld.target_loss
        if abs(err) <= ALT_MATCH_FT:
            return segs
        out = _restraighten(p, segs, err, orbits=k, bld=bld, w=w)
        if out is not None:
            return out
    return None


def _continued(p: SiteProblem, segs: list[Segment] | tuple[Segment, ...]) -> PathBuilder:
    """An energy-true builder at s_0 holding ``segs`` (energy-true already, from s_0), at their end."""
    b = p.path_builder()
    if segs:
        b.segments.extend(segs)
        b.x, b.y, b.c, b.h = segs[-1].end()
        b.v = segs[-1].airspeed_kt
    return b


def _detour_segments(p: SiteProblem, bld: _Builder, turn_deg: float, w: int,
                     prefix: list[Segment] | None = None) -> list[Segment] | None:
    """A first turn of ``turn_deg`` (signed, deg) from s_0 (or from the end of ``prefix``, a
    manoeuvre from s_0), then CSC word ``w`` to the end pose."""
    ex, ey, ec, _ = bld.end
    b = bld.start() if not prefix else _continued(p, prefix)
    b.arc(p.turn_radius_ft, turn_deg, turn_gamma_deg(p.glide, b.c, turn_deg), p.glide.v_ref_kt, "turn")
    ok, d1, ls, d2, psi = csc_word(b.x, b.y, b.c, ex, ey, ec, p.turn_radius_ft, w)
    if not ok:
        return None
    return csc_segments(p, b, d1, ls, d2, psi).segments


def _detours(p: SiteProblem, bld: _Builder) -> list[tuple[str, list[Segment]]]:
    """Detours that meet the fix inside its final-glide window: a first turn of 0..360 deg either
    way, then one CSC word.

    The window: the fix at most ``DETOUR_WINDOW_MARGIN_FT`` below the baseline's end altitude
    and at most the height a final at gamma_FE of the runway course loses (less the margin)
    above the threshold - the final approach then flies steeper
    (:func:`append_final_approach`), and the validator checks it. For a fixed word the
    altitude error is continuous in the first turn's angle except where one of the word's own
    turns wraps through 0/360 deg (a jump of one orbit's loss), so the errors sampled every
    :data:`DETOUR_STEP_DEG` are taken where they fall in the window, and brackets of a sign
    change are bisected into it. Built paths (speed-change heights included) are what is checked.
    """
    lo_err, hi_err = _fix_window(p, bld)
    found: list[tuple[str, list[Segment]]] = []
    for side in (-1.0, 1.0):
        for w in range(4):
            def err(a: float, w: int = w, side: float = side) -> float:
                segs = _detour_segments(p, bld, side * a, w)
                return math.nan if segs is None else _loss(segs) - bld.target_loss

            steps = [k * DETOUR_STEP_DEG for k in range(1, int(360.0 / DETOUR_STEP_DEG) + 1)]
            hit = _first_in_window(err, 0.0, steps, lo_err, hi_err)
            if hit is not None:
                segs = _detour_segments(p, bld, side * hit, w)
                if segs is not None:
                    found.append((f"{'L' if side < 0 else 'R'}{hit:.0f}+{WORDS[w]} detour", segs))
    return found


def _fix_window(p: SiteProblem, bld: _Builder) -> tuple[float, float]:
    """(lo, hi) of ``err = loss - target`` (ft; < 0 arrives high) that puts the fix inside its
    final-glide window (:func:`_detours`)."""
    ex, ey, _, eh = bld.end
    d = max(p.final_distance_ft(ex, ey), 1.0)
    h_top = p.zt_ft + d * _tan(tables_for(p.glide).fe(p.chiN_deg)) - DETOUR_WINDOW_MARGIN_FT
    return -(max(h_top, eh) - eh), ALT_MATCH_FT


def _first_in_window(err, a0: float, angles, lo_err: float, hi_err: float) -> float | None:
    """The first of ``angles`` (increasing, after ``a0``) whose ``err`` falls in [lo_err, hi_err],
    or the bisection into it of the first bracket (below the window, then above it); None if none."""
    prev_a, prev_e = a0, math.nan
    for a in angles:
        e = err(a)
        if lo_err <= e <= hi_err:
            return a
        if prev_e < lo_err and e > hi_err:  # a bracket: bisect into the window
            hit = _bisect_into_band(err, prev_a, a, below=lambda e: e < lo_err,
                                    accept=lambda e: lo_err <= e <= hi_err, iterations=40)
            if hit is not None:
                return hit
        prev_a, prev_e = a, e
    return None


def _candidates(p: SiteProblem, bld: _Builder, risk_fn, label: str = "") -> tuple[list, list[str]]:
    """Every CSC candidate (and its altitude-matching variants) to ``bld``'s end, scored by ``risk_fn``."""
    cands: list[tuple[str, float, list[Segment]]] = []
    notes: list[str] = []
    for w in range(4):
        base = bld.word(w)
        if base is None:
            notes.append(f"{WORDS[w]}: circles too close")
            continue
        err = _loss(base) - bld.target_loss
        variants: list[tuple[str, list[Segment] | None]] = []
        if abs(err) <= ALT_MATCH_FT:
            variants.append((WORDS[w], base))
        elif err < 0:
            variants.append((f"{WORDS[w]}+steepen", _restraighten(p, base, err, bld=bld, w=w)))
            variants.append((f"{WORDS[w]}+S-left", _sturn(p, bld, base, -1.0)))
            variants.append((f"{WORDS[w]}+S-right", _sturn(p, bld, base, 1.0)))
            variants.append((f"{WORDS[w]}+loiter", _loiter(p, bld, w, base, -err)))
        else:
            variants.append((f"{WORDS[w]}+reduce-slope", _restraighten(p, base, err, bld=bld, w=w)))
        ok = [(lab, s) for lab, s in variants if s is not None]
        if not ok:
            notes.append(f"{WORDS[w]}: altitude error {err:+.0f} ft not recoverable")
        for lab, segs in ok:
            cands.append((lab + (f" {label}" if label else ""), float(risk_fn(tuple(segs))), segs))
    return cands, notes


def min_risk_dubins(p: SiteProblem, risk_fn: Callable[[tuple[Segment, ...]], float]) -> DubinsResult:
    """The minimum-risk Dubins path from s_0 to s_N (with final approach), or why there is none.

    ``risk_fn(segments) -> float`` scores a manoeuvre (lower is better; inf = prohibited).
    """
    bld = _Builder(p)
    cands, notes = _candidates(p, bld, risk_fn)
    # nothing flyable to the fix (typically too high and too close to burn the excess in a CSC):
    # move the end out along the extended centreline, up to the validator's furthest approach
    # start (d_f + 2R + 700 ft before the threshold); five tries keep the failure case cheap
    for frac in EXTENSION_FRACTIONS:
        if cands:
            break
        bld = _Builder(p, extra_ft=frac * p.turn_radius_ft)
        cands, more = _candidates(p, bld, risk_fn, label=f"+{bld.moved_ft:.0f} ft final")
        if cands:
            notes = more
    if not cands:  # the last resort: a detour through a via point to the unmoved fix
        bld = _Builder(p)
        cands = [(lab, float(risk_fn(tuple(segs))), segs) for lab, segs in _detours(p, bld)]
        if not cands:
            notes.append("no altitude-matched detour")
    if not cands:
        return DubinsResult(None, "no Dubins solution: " + "; ".join(notes))
    finite = [c for c in cands if math.isfinite(c[1])]
    if not finite:
        return DubinsResult(None, "every Dubins candidate crosses prohibited airspace",
                            [(lab, r) for lab, r, _ in cands])
    lab, risk, segs = min(finite, key=lambda c: c[1])
    b = _continued(p, segs)  # already energy-true (built by _Builder.start)
    append_final_approach(p, b)
    path = b.build("dubins", {"candidate": lab, "goal_extension_ft": bld.moved_ft})
    return DubinsResult(path, f"{lab} (lowest risk of {len(cands)} candidates)", [(la, r) for la, r, _ in cands])


def _finished_path(p: SiteProblem, segs: list[Segment] | tuple[Segment, ...], label: str, moved_ft: float,
                   sketch: bool = False) -> FlightPath:
    """A candidate manoeuvre (energy-true, from s_0) with its final approach: the path flown.

    ``sketch``: the final at the geometric angle to the threshold, without solving its speed
    change (~50 x cheaper; the manoeuvre is unchanged): for ranking many candidates only, never
    for a plan (:func:`finish_dubins` rebuilds the true final)."""
    b = _continued(p, segs)
    if sketch:
        b.speed_change = None
    append_final_approach(p, b)
    meta = {"candidate": label, "goal_extension_ft": moved_ft}
    return b.build("dubins", dict(meta, sketch=True) if sketch else meta)


def finish_dubins(p: SiteProblem, path: FlightPath) -> FlightPath:
    """The flown path of a :func:`dubins_variants` member: its manoeuvre with the energy-true final."""
    meta = path.meta
    return _finished_path(p, path.manoeuvre().segments, meta.get("candidate", ""), meta.get("goal_extension_ft", 0.0))


def _detour_sweep(p: SiteProblem, bld: _Builder, step_deg: float) -> list[tuple[str, list[Segment]]]:
    """Every detour (first turn of ``step_deg`` .. 360 deg either way, then each CSC word) whose
    fix altitude falls in the final-glide window of :func:`_detours`, unbisected: the detours as
    a family of timings and positions, not one per word."""
    lo_err, hi_err = _fix_window(p, bld)
    found: list[tuple[str, list[Segment]]] = []
    for side in (-1.0, 1.0):
        for w in range(4):
            for k in range(1, int(360.0 / step_deg) + 1):
                segs = _detour_segments(p, bld, side * k * step_deg, w)
                if segs is not None and lo_err <= _loss(segs) - bld.target_loss <= hi_err:
                    found.append((f"{'L' if side < 0 else 'R'}{k * step_deg:.0f}+{WORDS[w]} detour", segs))
    return found


def _via_matched(p: SiteProblem, bld: _Builder, step_deg: float) -> list[tuple[str, list[Segment]]]:
    """Two-leg routes through a via pose on each bearing (every ``step_deg`` from s_0, heading
    along the bearing) at the distance whose route loses exactly the height to the end pose
    (bracketed by doubling from R, then bisected as :func:`_sturn` does): a route of the length the
    energy allows in every direction."""
    r, tab = p.turn_radius_ft, tables_for(p.glide)
    tab_s = tab.tab_bg if p.limited else tab.tab_ref
    ex, ey, ec, _ = bld.end
    target = bld.target_loss
    found: list[tuple[str, list[Segment]]] = []
    for k in range(int(360.0 / step_deg)):
        brg = k * step_deg
        sb, cb = math.sin(math.radians(brg)), math.cos(math.radians(brg))

        def err(dist: float, sb: float = sb, cb: float = cb, brg: float = brg) -> float:
            ok, loss = two_leg_loss(p.x0_ft, p.y0_ft, p.chi0_deg, p.h0_ft, p.x0_ft + dist * sb, p.y0_ft + dist * cb,
                                    brg, ex, ey, ec, r, tab_s, tab.tg)
            return loss - target if ok else math.nan

        lo, hi = r, 2.0 * r
        e_lo, e_hi = err(lo), err(hi)
        while math.isfinite(e_hi) and e_hi < 0 and hi < X_MAX_FT:
            lo, e_lo, hi = hi, e_hi, hi * 2.0
            e_hi = err(hi)
        if not (math.isfinite(e_lo) and math.isfinite(e_hi) and e_lo < 0 <= e_hi):
            continue
        mid = _bisect_into_band(err, lo, hi, below=lambda e: e < 0, accept=lambda e: abs(e) <= STURN_ACCEPT_FT,
                                done=lambda e: abs(e) <= ALT_MATCH_FT, iterations=40)
        if mid is not None:
            segs = bld.two_leg(p.x0_ft + mid * sb, p.y0_ft + mid * cb, brg)
            if segs is not None:
                found.append((f"via {mid / r:.1f}R@{brg:.0f}", segs))
    return found


#: rings of hold points around s_0 (NM) of :func:`_holds`: 1 NM = 2 turn radii (the hold circle
#: clears the start's own turn circles), doubling to 4 NM, past the 3.7 NM keep-out of a track
#: predicted 2 min ahead (3 NM + its uncertainty); further out the way there and back costs more
#: height (8 NM at ~13:1, ~3700 ft) than the median failing benchmark case has to spare (~1700 ft)
HOLD_RADII_NM = (1.0, 2.0, 4.0)
#: rings of hold points around the approach fix (NM; 0: an orbit at the fix itself, just before the final)
HOLD_FIX_RADII_NM = (0.0, 1.0, 2.0)
HOLD_MAX_ORBITS = 8  #: the hold's turn is at most this many orbits (360 deg each)
HOLD_SCAN_STEP_DEG = 30.0  #: step of the hold-turn scan around its energy estimate (:func:`_holds`)


def _hold_poses(p: SiteProblem, bld: _Builder, step_deg: float, radii_nm: tuple[float, ...],
                fix_radii_nm: tuple[float, ...]) -> list[tuple[str, float, float, float]]:
    """Hold poses (tag, x, y, course): on each ring around s_0 every ``step_deg`` of bearing,
    heading out along the bearing; on each ring around the approach fix, heading to it (radius
    0: the fix pose itself, an orbit just before the final)."""
    ex, ey, ec, _ = bld.end
    n = max(1, int(round(360.0 / step_deg)))
    poses = []
    for rad in radii_nm:
        for k in range(n):
            b = k * step_deg
            d = rad * NM_TO_FT
            poses.append((f"{rad:g}NM@{b:.0f}", p.x0_ft + d * math.sin(math.radians(b)),
                          p.y0_ft + d * math.cos(math.radians(b)), b))
    for rad in fix_radii_nm:
        if rad <= 0.0:
            poses.append(("fix", ex, ey, ec))
            continue
        for k in range(n):
            b = k * step_deg
            d = rad * NM_TO_FT
            poses.append((f"fix {rad:g}NM@{b:.0f}", ex + d * math.sin(math.radians(b)),
                          ey + d * math.cos(math.radians(b)), (b + 180.0) % 360.0))
    return poses


def _holds(p: SiteProblem, bld: _Builder, step_deg: float, radii_nm: tuple[float, ...] = HOLD_RADII_NM,
           fix_radii_nm: tuple[float, ...] = HOLD_FIX_RADII_NM, max_orbits: int = HOLD_MAX_ORBITS
           ) -> list[tuple[str, list[Segment]]]:
    """Hold-away routes: the shortest CSC from s_0 to a hold pose (:func:`_hold_poses`), a turn of
    T deg there (k = T // 360 full orbits and the exit's part-orbit), then CSC word w to the end
    pose - the detours of :func:`_detours` flown from the hold pose instead of s_0.

    T is the energy's knob: the fix must fall inside its final-glide window (:func:`_fix_window`),
    so T is scanned every :data:`HOLD_SCAN_STEP_DEG` from half an orbit below its estimate (the
    height to spare after the hold pose and the shortest exit, over an orbit's loss per degree)
    up to 1.5 orbits above it, and bisected into the window (:func:`_first_in_window`); one member
    per (hold pose, orbit side, word). A glider's flight time is fixed by its height within the
    glide window, so the members differ in *where* the height to spare is burnt: near the start
    (waiting there while traffic passes ahead), or at the fix (letting a same-final intruder pass)."""
    lo_err, hi_err = _fix_window(p, bld)
    r, glide = p.turn_radius_ft, p.glide
    found: list[tuple[str, list[Segment]]] = []
    for tag, hx, hy, hc in _hold_poses(p, bld, step_deg, radii_nm, fix_radii_nm):
        wh, _, d1, l1, e1, psi1 = shortest_csc(p.x0_ft, p.y0_ft, p.chi0_deg, hx, hy, hc, r)
        if wh < 0:
            continue
        prefix = csc_segments(p, bld.start(), d1, l1, e1, psi1).segments
        if not prefix or _loss(prefix) - bld.target_loss > hi_err:
            continue  # the hold pose itself is out of reach
        for side in (-1.0, 1.0):
            per_deg = r * math.radians(1.0) * _tan(turn_gamma_deg(glide, hc, side * 360.0))
            for w in range(4):
                def err(a: float, w: int = w, side: float = side, prefix: list[Segment] = prefix) -> float:
                    segs = _detour_segments(p, bld, side * a, w, prefix)
                    return math.nan if segs is None else _loss(segs) - bld.target_loss

                e0 = err(0.0)
                if not math.isfinite(e0) or e0 > hi_err:
                    continue
                t_est = -e0 / per_deg if per_deg > 0 else 0.0
                a0 = max(0.0, t_est - 180.0)
                top = min(t_est + 540.0, 360.0 * max_orbits)
                steps = [a0 + k * HOLD_SCAN_STEP_DEG for k in range(1, int((top - a0) / HOLD_SCAN_STEP_DEG) + 1)]
                hit = _first_in_window(err, a0, steps, lo_err, hi_err)
                if hit is None:
                    continue
                segs = _detour_segments(p, bld, side * hit, w, prefix)
                if segs is not None:
                    found.append((f"hold {tag} {'L' if side < 0 else 'R'}{hit:.0f} ({int(hit // 360)} orbits)"
                                  f"+{WORDS[w]}", segs))
    return found


def dubins_variants(p: SiteProblem, extensions: tuple[float, ...] = (0.0, *EXTENSION_FRACTIONS),
                    detour_step_deg: float = 20.0, sketch: bool = True, via_step_deg: float = 0.0,
                    hold_step_deg: float = 0.0, hold_radii_nm: tuple[float, ...] = HOLD_RADII_NM,
                    hold_fix_radii_nm: tuple[float, ...] = HOLD_FIX_RADII_NM) -> list[tuple[str, FlightPath]]:
    """The whole family the baseline chooses from, every member as the full path it would fly.

    Every CSC word with its altitude-matching variants (S-turns, steepen, loiter, slope
    reduction) to the approach fix moved out by each of ``extensions`` (x R; 0 = the fix
    itself), and the detours of :func:`_detour_sweep` every ``detour_step_deg`` (0: none). No
    risk ranking: where :func:`min_risk_dubins` keeps the one of least risk (and tries the
    extensions and detours only when nothing else exists), this lists them all, for a choice by
    another criterion (separation from live traffic). Members differ in where and when the
    aircraft is: a loiter or an extended final arrives later, a steepened straight earlier.
    ``sketch``: finals sketched (see :func:`_finished_path`; :func:`finish_dubins` makes a member
    flyable) - the family is for ranking. ``via_step_deg`` > 0: also the energy-matched two-leg
    routes of :func:`_via_matched` on every bearing that far apart (none by default: on 8
    failing benchmark cases they added no member that keeps the minima, docs/traffic.md).
    ``hold_step_deg`` > 0: also the hold-away routes of :func:`_holds` (hold poses every that many
    degrees on the rings ``hold_radii_nm`` around s_0 and ``hold_fix_radii_nm`` around the fix;
    none by default), listed after every other member.
    """
    out: list[tuple[str, FlightPath]] = []
    for frac in extensions:
        bld = _Builder(p, extra_ft=frac * p.turn_radius_ft)
        tag = f" +{bld.moved_ft:.0f} ft final" if frac > 0 else ""
        cands, _ = _candidates(p, bld, lambda segs: 0.0, label=tag.strip())
        out += [(lab, _finished_path(p, segs, lab, bld.moved_ft, sketch)) for lab, _, segs in cands]
    if detour_step_deg > 0:
        bld = _Builder(p)
        out += [(lab, _finished_path(p, segs, lab, bld.moved_ft, sketch))
                for lab, segs in _detour_sweep(p, bld, detour_step_deg)]
    if via_step_deg > 0:
        bld = _Builder(p)
        out += [(lab, _finished_path(p, segs, lab, bld.moved_ft, sketch))
                for lab, segs in _via_matched(p, bld, via_step_deg)]
    if hold_step_deg > 0:
        bld = _Builder(p)
        out += [(lab, _finished_path(p, segs, lab, bld.moved_ft, sketch))
                for lab, segs in _holds(p, bld, hold_step_deg, hold_radii_nm, hold_fix_radii_nm)]
    return out
