"""Fast scalar look-ups of a glide model, tabulated once per glide model (i.e. per wind).

The glide models (``GlideModel``, ``ReferenceGlideTables``) are vectorised numpy code whose
scalar calls cost ~0.1-1 ms; the Dubins construction and the search set-up need thousands
of scalar values. :func:`tables_for` tabulates, once per glide object:

* straight angles gamma_ref (= gamma_opt), gamma_bg, gamma_FE at every 1 deg of course
  (both models are piecewise linear in course with integer-degree nodes for integer wind
  directions, so linear interpolation reproduces them);
* the turn angle gamma_turn(chi_start, dchi) on 72 start courses (5 deg) x 49 turns
  (-360..360 by 15 deg), bilinear; longer turns weight whole orbits at the +-360 value.

Angles in degrees, positive descending; courses deg; airspeeds kt. The search kernel uses
the same arrays (``tab_*``, ``tg``), so search, Dubins and path rebuild agree exactly.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["GlideTables", "tables_for"]

_CACHE: dict[int, tuple[object, GlideTables]] = {}


class GlideTables:
    """Tabulated glide model (see module docstring)."""

    def __init__(self, glide):
        c = np.arange(361.0)
        self.tab_ref = np.asarray(glide.gamma_ref_deg(c), dtype=float)
        self.tab_bg = np.asarray(glide.gamma_bg_deg(c), dtype=float)
        self.tab_fe = np.asarray(glide.gamma_fe_deg(c), dtype=float)
        starts = np.arange(72) * 5.0
        turns = np.arange(49) * 15.0 - 360.0
        self.tg = np.ascontiguousarray(np.asarray(
            glide.gamma_turn_deg(starts[:, None], np.where(turns == 0, 15.0, turns)[None, :]), dtype=float))
        self.v_bg_kt, self.v_ref_kt, self.v_fe_kt = glide.v_bg_kt, glide.v_ref_kt, glide.v_fe_kt
        self._ref, self._bg, self._fe = self.tab_ref.tolist(), self.tab_bg.tolist(), self.tab_fe.tolist()
        self._tg = self.tg.tolist()

    @staticmethod
    def _lin(tab: list, chi: float) -> float:
        c = chi % 360.0
        i = int(c)
        f = c - i
        return tab[i] * (1.0 - f) + tab[i + 1] * f

    def ref(self, chi: float) -> float:
        return self._lin(self._ref, chi)

    def bg(self, chi: float) -> float:
        return self._lin(self._bg, chi)

    def fe(self, chi: float) -> float:
        return self._lin(self._fe, chi)

    def _turn_tab(self, chi: float, dchi: float) -> float:
        u = (chi % 360.0) / 5.0
        i0 = int(u) % 72
        i1 = (i0 + 1) % 72
        fu = u - int(u)
        w = min(max((dchi + 360.0) / 15.0, 0.0), 48.0)
        j0 = min(int(w), 47)
        fw = w - j0
        t = self._tg
        a = t[i0][j0] * (1 - fw) + t[i0][j0 + 1] * fw
        b = t[i1][j0] * (1 - fw) + t[i1][j0 + 1] * fw
        return a * (1 - fu) + b * fu

    def turn(self, chi_start: float, dchi: float) -> float:
        """gamma_turn (deg) of a signed turn ``dchi`` from ``chi_start``; 0 for no turn."""
        a = abs(dchi)
        if a < 1e-9:
            return 0.0
        if a <= 360.0:
            return self._turn_tab(chi_start, dchi)
        side = 1.0 if dchi > 0 else -1.0
        orbits = int(a // 360.0)
        rest = a - 360.0 * orbits
        g = orbits * 360.0 * self._turn_tab(chi_start, side * 360.0)
        if rest > 1e-9:
            g += rest * self._turn_tab(chi_start, side * rest)
        return g / a

    def airspeed(self, chi: float, gamma: float) -> float:
        """Airspeed (kt) of a straight at ``gamma``: piecewise linear through (gamma_bg, v_bg),
        (gamma_ref, v_ref), (gamma_FE, v_FE) of the course; extrapolated outside.

        Within ``GAMMA_EDGE_TOL_DEG`` outside the band the airspeed is the band's edge speed
        (v_bg or v_FE): the validator accepts glide angles that close to the band (the same
        0.05 deg), and such an angle is flown at the edge speed with a height error of at most
        5 ft per NM, which the guidance absorbs. Farther outside, the extrapolated speed leaves
        [v_bg, v_FE] so that the validator rejects the segment. Where gamma_ref < gamma_bg (a
        headwind above ~16 kt for c182_jsbsim), angles from gamma_ref to gamma_bg map linearly to
        v_ref .. v_bg.
        """
        g_bg, g_ref, g_fe = self.bg(chi), self.ref(chi), self.fe(chi)
        if g_ref < g_bg and g_ref - GAMMA_EDGE_TOL_DEG <= gamma <= g_bg:
            # into a strong headwind v_ref glides shallower than v_bg: between the two angles the
            # speed runs from v_ref (shallowest) to v_bg (the validator's window starts at g_ref)
            u = min(1.0, max(0.0, (gamma - g_ref) / (g_bg - g_ref)))
            return float(self.v_ref_kt + (self.v_bg_kt - self.v_ref_kt) * u)
        if g_bg - GAMMA_EDGE_TOL_DEG <= gamma <= g_bg + 1e-9:
            return float(self.v_bg_kt)
        if g_fe - 1e-9 <= gamma <= g_fe + GAMMA_EDGE_TOL_DEG:
            return float(self.v_fe_kt)
        if gamma <= g_ref:
            lo, hi, v_lo, v_hi = g_bg, g_ref, self.v_bg_kt, self.v_ref_kt
        else:
            lo, hi, v_lo, v_hi = g_ref, g_fe, self.v_ref_kt, self.v_fe_kt
        if hi - lo < 1e-9:
            return float(v_lo)
        return float(v_lo + (v_hi - v_lo) * (gamma - lo) / (hi - lo))


#: Glide angles this close outside [gamma_bg, gamma_FE] are flown at the edge speed (equal to
#: the validator's ``GAMMA_TOL_DEG``).
GAMMA_EDGE_TOL_DEG = 0.05


def tables_for(glide) -> GlideTables:
    """The (cached) tables of a glide object; the cache keeps the object alive."""
    hit = _CACHE.get(id(glide))
    if hit is not None and hit[0] is glide:
        return hit[1]
    tab = GlideTables(glide)
    if len(_CACHE) > 64:
        _CACHE.clear()
    _CACHE[id(glide)] = (glide, tab)
    return tab


def tan_deg(deg: float) -> float:
    return math.tan(math.radians(deg))
