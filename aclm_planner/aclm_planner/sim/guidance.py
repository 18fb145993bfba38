"""Waypoint guidance for the engine-out glide: fly-by switching, cross-track law
via bank, final alignment onto the runway heading, altitude-profile tracking by
airspeed modulation. Pure Python; no JSBSim.

The path flown is the fly-by path: the legs joined at each interior waypoint by the arc of
radius R tangent to both, entered R tan(|dchi|/2) before the waypoint. On such an arc the
guidance follows the arc itself (course of its tangent, radial error as cross-track, and
the turn rate V_g/R as feed-forward), so it does not lag outside the turn; on legs it
follows the leg. The planned altitude it tracks is linear in **flown** distance between
the arcs' midpoints, where each waypoint's altitude applies (the mission's fly-by vertices
carry the planned altitude at the arc's middle, ``aclm_planner.mavlink.mission``); a
reference along the polyline instead runs ahead of the aircraft by the corner cut and jumps
at every switch, and the airspeed law then bleeds height that cannot be regained.

Frames: a local tangent plane (east, north metres) about the first waypoint,
built from the WGS84 radii of curvature there. Over the 20-30 km of a glide the
flat-earth error is below 1e-4 of the distance (a few metres), well inside the
tolerances the simulator reports. Cross-track error is positive right of the leg.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

from aclm_planner.units import G0_MS2, KT_TO_MS, M_TO_FT

__all__ = ["Waypoint", "LocalTangentPlane", "GuidanceCommand", "WaypointGuidance"]

WGS84_A = 6378137.0
WGS84_E2 = 6.69437999014e-3


@dataclass(frozen=True)
class Waypoint:
    """One mission point: WGS84 degrees, feet MSL, planned course (deg true, or
    None), commanded airspeed (kt, KCAS; None = keep the previous one)."""

    lat_deg: float
    lon_deg: float
    alt_ft: float
    course_deg: float | None = None
    airspeed_kt: float | None = None


class LocalTangentPlane:
    """Equirectangular east/north metres about (lat0_deg, lon0_deg), WGS84 radii."""

    def __init__(self, lat0_deg: float, lon0_deg: float) -> None:
        self.lat0, self.lon0 = lat0_deg, lon0_deg
        s = math.sin(math.radians(lat0_deg))
        w = math.sqrt(1.0 - WGS84_E2 * s * s)
        self.r_n = WGS84_A * (1.0 - WGS84_E2) / w ** 3   # meridian radius, m
        self.r_e = WGS84_A / w * math.cos(math.radians(lat0_deg))

    def to_local(self, lat_deg: float, lon_deg: float) -> tuple[float, float]:
        """(east_m, north_m) of a WGS84 point."""
        return (math.radians(lon_deg - self.lon0) * self.r_e,
                math.radians(lat_deg - self.lat0) * self.r_n)


@dataclass(frozen=True)
class GuidanceCommand:
    """Output of one guidance step."""

    bank_rad: float
    airspeed_kt: float
    leg: int
    cross_track_m: float
    along_to_go_m: float
    alt_planned_ft: float
    passed_threshold: bool
    flap_norm: float = 0.0  #: flap command 0 (up) .. 1 (full): drag to lose height above the profile


class WaypointGuidance:
    """Fly a list of :class:`Waypoint` down to the last one (the threshold).

    Parameters
    ----------
    waypoints : list of Waypoint
        At least two. The last is the runway threshold; if it carries
        ``course_deg`` (runway heading), the final leg is the extended runway
        centreline through it, so the fly-by onto it is the final alignment turn.
    turn_radius_m : float
        Planned ground turn radius R; fly-by switching at R tan(|dchi|/2), the arc
        followed with the feed-forward rate V_g/R, the turn rate limited to 1.5 V_g/R.
    bank_limit_deg : float
        Bank limit.
    v_bg_kt, v_fe_kt : float
        Airspeed limits of the altitude-tracking modulation (KCAS).
    overspeed_margin_kt, underspeed_margin_kt : float
        The commanded airspeed stays this far inside [``v_bg_kt``, ``v_fe_kt``] (kt). The airspeed
        follows a command at an edge with an overshoot: up to 0.9 / 2.0 kt above v_FE in
        ``aclm-fly`` rows 1-2 flown with the first-plan margin ladder, whose aircraft bleed their
        excess height at the top speed with the flaps out (99.3-99.5 % of the time inside
        [v_bg, v_FE]), and down to 1.4 kt below v_bg (row 1, 200 cases; 2.6 kt below a command
        1.5 kt above it while rolling into a turn). Near v_bg the polar is flat: 2 kt above it
        costs 0.12 % of the glide ratio.
    k_alt_kt_per_ft : float
        Airspeed increment per foot above the planned profile (0 disables).
    flap_from_ft, flap_full_ft : float
        Height above the planned profile (ft) at which the flaps start to come down and are
        full (linear between; ``flap_full_ft <= flap_from_ft`` disables them). Speed alone
        can only steepen the glide ~8 % (v* to v_FE); full flaps at v_FE steepen it ~45 % in
        the JSBSim C182 (L/D 9.9 -> 6.8 at 95 KCAS), so a plan that arrives high - a planning
        margin against sinking air that did not come - is flown down to the profile. Flaps are
        only ever commanded below v_FE, the commanded speeds' upper limit. The band is wide: the
        height it leaves above the profile is the reserve against sinking air while a replan can
        still use it.
    final_aim_ft : float
        Height (ft) above the last waypoint the final aims to cross it at: the planned altitude
        on the final leg is raised by it in proportion to the leg flown (0 at its start). The
        mission's threshold item carries the runway elevation, so without it the reference ends
        on the ground; low-level turbulence (JSBSim's moderate gusts move the aircraft +-30 ft
        within seconds below 500 ft) then puts a glide that tracks it on the ground short of
        the threshold. 50 ft is the search's own crossing height (``sites.approach``).
    final_flap_from_ft, final_flap_full_ft : float
        The flap band on the final leg and below ``bleed_below_ft`` above the threshold (ft above
        the reference, which ends ``final_aim_ft`` over the threshold): the reserve is bled there,
        because height carried past the threshold is a crossing above 100 ft. In smooth air a plan
        made with sink margin m needs flaps ~m / 0.46 just to follow its profile (full flaps
        steepen the glide ~46 %), so with the replans' margins of up to 29 % the wide band held
        the aircraft ~170 ft above the profile at the approach fix (aclm-fly round 4; round 3:
        crossings at a median 105 ft). Disabled with the other band.
    bleed_below_ft : float
        Height above the threshold (ft) below which the final band applies: 1500 ft, 500 ft above
        where the plan monitor stops replanning (``MonitorThresholds.min_height_ft``), where the
        reserve can no longer buy a replan. From 1000 ft the aircraft entered the final up to
        ~150 ft above a final already planned at the flaps' limit and flew it parallel to its
        profile (aclm-fly row 4, 200 cases: crossings 94.4 % in 0-100 ft, up to 189 ft; from
        1500 ft: 97.5 %, up to 128 ft, the same 197 of 200 reached; row 3 177 against 178,
        crossings 69.7 % -> 74.6 %; README round 6).
    best_glide_deg : float
        Air-mass glide angle (deg) at v_bg, the planning margin included (0 disables). On the final
        leg and below ``bleed_below_ft``, speed and flaps then work against the higher of the
        planned profile and the *best-glide floor*: the
        height from which a glide at this angle (made good over the ground at the measured
        TAS / ground speed) still reaches ``final_aim_ft`` over the last waypoint. A plan whose
        final lies at the shallow edge of the glide window ends at the runway's elevation; the
        bands had bled the height above its profile before the final, and such flights touched
        down short (``aclm-fly`` row 1, 200 cases: 3 of 200, each 0-35 ft above the profile at the
        approach fix). Height above the profile but below the floor is kept, not bled. Higher up
        the floor is not used: it takes the present TAS / ground speed ratio for the whole rest of
        the path, which on a headwind leg before turns overstates it (a first version held flights
        at the lowest speed command 130 ft above their profile, row 2).
    """

    def __init__(self, waypoints: list[Waypoint], turn_radius_m: float = 914.4,
                 bank_limit_deg: float = 30.0, v_bg_kt: float = 80.0, v_fe_kt: float = 100.0,
                 overspeed_margin_kt: float = 3.0, underspeed_margin_kt: float = 2.0,
                 k_alt_kt_per_ft: float = 0.08, xtk_gain_per_m: float = 1.0 / 150.0,
                 chi_intercept_deg: float = 45.0, tau_chi_s: float = 5.0,
                 flap_from_ft: float = 40.0, flap_full_ft: float = 240.0, final_aim_ft: float = 50.0,
                 final_flap_from_ft: float = 0.0, final_flap_full_ft: float = 30.0,
                 bleed_below_ft: float = 1500.0, best_glide_deg: float = 0.0) -> None:
        if len(waypoints) < 2:
            raise ValueError("guidance needs at least two waypoints")
        self.wps = list(waypoints)
        self.ltp = LocalTangentPlane(waypoints[0].lat_deg, waypoints[0].lon_deg)
        self.pts = [self.ltp.to_local(w.lat_deg, w.lon_deg) for w in self.wps]
        self.R = turn_radius_m
        self.bank_limit = math.radians(bank_limit_deg)
        self.v_bg, self.v_fe = v_bg_kt, v_fe_kt
        self.v_cmd_min = min(v_bg_kt + underspeed_margin_kt, v_fe_kt)
        self.v_cmd_max = max(self.v_cmd_min, v_fe_kt - overspeed_margin_kt)
        self.k_alt = k_alt_kt_per_ft
        self.flap_from_ft, self.flap_full_ft = flap_from_ft, flap_full_ft
        self.final_aim_ft = final_aim_ft
        self.final_flap_from_ft, self.final_flap_full_ft = final_flap_from_ft, final_flap_full_ft
        self.bleed_below_ft = bleed_below_ft
        self.tan_best_glide = math.tan(math.radians(best_glide_deg)) if best_glide_deg > 0.0 else 0.0
        #: height (ft) above the planned profile kept as a reserve above ``bleed_below_ft`` off the final:
        #: speed and flaps work against the profile raised by it (set in flight, e.g. in rough air)
        self.reserve_ft = 0.0
        self.k_xt = xtk_gain_per_m
        self.chi_inf = math.radians(chi_intercept_deg)
        self.tau = tau_chi_s
        self.leg = 0
        self.legs = [self._leg_geometry(i) for i in range(len(self.wps) - 1)]
        speeds, v = [], None
        for w in self.wps:
            v = w.airspeed_kt if w.airspeed_kt is not None else v
            speeds.append(v)
        first = next((s for s in speeds if s is not None), 0.5 * (v_bg_kt + v_fe_kt))
        self.speeds = [s if s is not None else first for s in speeds]
        n = len(self.wps)
        self.turn = [0.0] + [_wrap(self._course(self.legs[i][1]) - self._course(self.legs[i - 1][1]))
                             for i in range(1, n - 1)] + [0.0]
        self.d_sw = [self.R * math.tan(min(abs(t), math.radians(170.0)) / 2.0) for t in self.turn]
        self.arc = [self.R * min(abs(t), math.radians(170.0)) for t in self.turn]
        self.flown = [0.0]  # flown distance (m) at each waypoint's arc midpoint
        for i in range(n - 1):
            straight = max(0.0, self.legs[i][2] - self.d_sw[i] - self.d_sw[i + 1])
            self.flown.append(self.flown[-1] + max(0.5 * self.arc[i] + straight + 0.5 * self.arc[i + 1], 1e-3))
        self.alts = [w.alt_ft for w in self.wps]

    def _leg_geometry(self, i: int) -> tuple[tuple[float, float], tuple[float, float], float]:
        """(start point, unit vector, length) of leg i (metres, local frame)."""
        (x0, y0), (x1, y1) = self.pts[i], self.pts[i + 1]
        last = i == len(self.wps) - 2
        crs = self.wps[-1].course_deg
        if last and crs is not None:
            u = (math.sin(math.radians(crs)), math.cos(math.radians(crs)))
            length = (x1 - x0) * u[0] + (y1 - y0) * u[1]
            return (x1 - u[0] * length, y1 - u[1] * length), u, length
        d = math.hypot(x1 - x0, y1 - y0)
        if d < 1e-6:
            raise ValueError(f"waypoints {i} and {i + 1} coincide")
        return (x0, y0), ((x1 - x0) / d, (y1 - y0) / d), d

    @staticmethod
    def _course(u: tuple[float, float]) -> float:
        return math.atan2(u[0], u[1])

    def _switch_distance(self, i: int) -> float:
        """Distance (m) before the end of leg ``i`` at which the fly-by turn onto leg i+1 starts."""
        return self.d_sw[i + 1] if i + 1 < len(self.legs) else 0.0

    def planned_alt_ft(self, flown_m: float) -> float:
        """Planned altitude (ft MSL) at flown distance ``flown_m`` (linear between arc midpoints)."""
        f, h = self.flown, self.alts
        if flown_m <= f[0]:
            return h[0]
        j = min(bisect.bisect_right(f, flown_m), len(f) - 1)
        return h[j - 1] + (h[j] - h[j - 1]) * min(1.0, (flown_m - f[j - 1]) / (f[j] - f[j - 1]))

    def _arc_state(self, i: int, e: float, n: float) -> tuple[float, float, float, float]:
        """On the fly-by arc at the start of leg ``i``: (path course rad, cross-track m (+ right),
        flown distance from the arc midpoint m, turn side +1 right / -1 left)."""
        (x0, y0), u, _ = self.legs[i]
        side = 1.0 if self.turn[i] > 0 else -1.0
        tx, ty = x0 + self.d_sw[i] * u[0], y0 + self.d_sw[i] * u[1]  # tangent point on leg i
        cx, cy = tx + side * self.R * u[1], ty - side * self.R * u[0]  # arc centre
        b_out = math.atan2(tx - cx, ty - cy)
        b_now = math.atan2(e - cx, n - cy)
        full = min(abs(self.turn[i]), math.radians(170.0))
        phi = min(max(side * _wrap(b_out - b_now), 0.0), full)  # turn still to go, rad
        xt = side * (self.R - math.hypot(e - cx, n - cy))
        return self._course(u) - side * phi, xt, self.R * (0.5 * full - phi), side

    def leg_position(self, i: int, e: float, n: float) -> tuple[float, float]:
        """(along_to_go_m, cross_track_m) on leg ``i`` (cross-track + right)."""
        (x0, y0), u, length = self.legs[i]
        along = (e - x0) * u[0] + (n - y0) * u[1]
        xt = (e - x0) * u[1] - (n - y0) * u[0]
        return length - along, xt

    def update(self, lat_deg: float, lon_deg: float, alt_ft: float, course_deg: float,
               ground_speed_kt: float, tas_kt: float | None = None) -> GuidanceCommand:
        """One guidance step from the current ground state (``tas_kt``: true airspeed, for the
        best-glide floor; without it the floor takes the ground speed as the airspeed)."""
        e, n = self.ltp.to_local(lat_deg, lon_deg)
        to_go, xt = self.leg_position(self.leg, e, n)
        while self.leg + 1 < len(self.legs) and to_go <= self._switch_distance(self.leg):
            self.leg += 1
            to_go, xt = self.leg_position(self.leg, e, n)
        i = self.leg
        _, u, length = self.legs[i]
        vg = max(ground_speed_kt * KT_TO_MS, 20.0)
        along = length - to_go
        ff = 0.0
        if self.d_sw[i] > 0.0 and along < self.d_sw[i]:  # on the fly-by arc that starts leg i
            chi_path, xt, from_mid, side = self._arc_state(i, e, n)
            ff = side * vg / self.R
        else:
            chi_path, from_mid = self._course(u), 0.5 * self.arc[i] + along - self.d_sw[i]
        chi_cmd = chi_path - self.chi_inf * (2.0 / math.pi) * math.atan(self.k_xt * xt)
        chi_err = _wrap(chi_cmd - math.radians(course_deg))
        rate_lim = 1.5 * vg / self.R
        chidot = max(-rate_lim, min(rate_lim, ff + chi_err / self.tau))
        bank = math.atan(vg * chidot / G0_MS2)
        bank = max(-self.bank_limit, min(self.bank_limit, bank))
        h_plan = self.planned_alt_ft(self.flown[i] + from_mid)
        if i == len(self.legs) - 1 and length > 0.0:
            h_plan += self.final_aim_ft * min(1.0, max(0.0, 1.0 - to_go / length))
        passed = i == len(self.legs) - 1 and to_go <= 0.0
        bleed = i == len(self.legs) - 1 or alt_ft - self.alts[-1] < self.bleed_below_ft
        h_ref = h_plan if bleed else h_plan + self.reserve_ft
        if bleed:  # the floor takes today's TAS / ground speed for the rest of the path: the final's
            h_ref = max(h_plan, self.best_glide_floor_ft(self.flown[-1] - (self.flown[i] + from_mid),
                                                         ground_speed_kt, tas_kt))
        v_cmd = self.speeds[i + 1] + self.k_alt * (alt_ft - h_ref)
        v_cmd = max(self.v_cmd_min, min(self.v_cmd_max, v_cmd))
        flaps = self.flap_command(alt_ft - h_ref, final=bleed)
        return GuidanceCommand(bank, v_cmd, i, xt, to_go, h_plan, passed, flaps)

    def best_glide_floor_ft(self, to_go_m: float, ground_speed_kt: float, tas_kt: float | None) -> float:
        """Height (ft MSL) from which a best glide over the remaining ``to_go_m`` (m along the path)
        crosses the last waypoint ``final_aim_ft`` above it; -inf when ``best_glide_deg`` is 0."""
        if self.tan_best_glide <= 0.0:
            return -math.inf
        ratio = (tas_kt / ground_speed_kt) if tas_kt is not None and ground_speed_kt > 1.0 else 1.0
        return self.alts[-1] + self.final_aim_ft + max(0.0, to_go_m) * M_TO_FT * self.tan_best_glide * ratio

    def flap_command(self, above_profile_ft: float, final: bool = False) -> float:
        """Flap command 0..1 for a height ``above_profile_ft`` (ft, + above the planned profile);
        ``final``: on the final leg or below ``bleed_below_ft`` (the final band)."""
        if self.flap_full_ft <= self.flap_from_ft:
            return 0.0
        lo, hi = (self.final_flap_from_ft, self.final_flap_full_ft) if final else (self.flap_from_ft,
                                                                                      self.flap_full_ft)
        if hi <= lo:
            return 0.0
        return max(0.0, min(1.0, (above_profile_ft - lo) / (hi - lo)))


    def reference_path(self, spacing_m: float = 10.0) -> tuple[list[float], list[float]]:
        """The planned ground path the aircraft should fly: legs joined by fly-by
        arcs of radius R tangent to both legs, densified every ``spacing_m``.
        Returns (east_m, north_m) lists in this guidance's local frame."""
        ee, nn = [], []

        def line(p, q):
            d = math.hypot(q[0] - p[0], q[1] - p[1])
            k = max(1, int(d / spacing_m))
            for j in range(k + 1):
                ee.append(p[0] + (q[0] - p[0]) * j / k)
                nn.append(p[1] + (q[1] - p[1]) * j / k)

        (x0, y0), u0, _ = self.legs[0]
        start = (x0, y0)
        for i in range(len(self.legs)):
            (xs, ys), u, length = self.legs[i]
            end = (xs + u[0] * length, ys + u[1] * length)
            if i + 1 < len(self.legs):
                u2 = self.legs[i + 1][1]
                dchi = _wrap(self._course(u2) - self._course(u))
                d = self._switch_distance(i)
                t1 = (end[0] - u[0] * d, end[1] - u[1] * d)
                line(start, t1)
                sgn = 1.0 if dchi > 0 else -1.0  # + = right turn (course increases)
                c = (t1[0] + sgn * self.R * u[1], t1[1] - sgn * self.R * u[0])
                a0 = math.atan2(t1[1] - c[1], t1[0] - c[0])
                k = max(2, int(self.R * abs(dchi) / spacing_m))
                for j in range(k + 1):
                    a = a0 - sgn * abs(dchi) * j / k
                    ee.append(c[0] + self.R * math.cos(a))
                    nn.append(c[1] + self.R * math.sin(a))
                start = (ee[-1], nn[-1])
            else:
                line(start, end)
        return ee, nn


def _wrap(a_rad: float) -> float:
    """Wrap an angle to (-pi, pi]."""
    return (a_rad + math.pi) % (2.0 * math.pi) - math.pi
