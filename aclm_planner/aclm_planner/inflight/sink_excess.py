"""How much more height the glide loses than the still-air polar says, measured in flight.

Each sample gives the energy height h + v^2/2g (ft, true airspeed); between two samples the
glide lost ``measured`` = E_prev - E_now, while the airframe's polar (without its planning
margin) says ``model`` = air distance x tan(gamma_a(KCAS, n = 1/cos(bank))). Summed since the
first sample, ``measured / model - 1`` is the sink excess: sinking air, turbulence (the pitch
loop chasing gusts), guidance losses. Samples with flaps down are left out (their drag is
commanded on purpose, to lose height above the profile), and so is an interval in which the
aircraft turned more than the polar's load factor covers (none in the C182's 30 deg limit) or
flew outside the airspeeds the airframe's glides were measured at (a gust, 60-110 KCAS).

In JSBSim's moderate (MIL-F-8785C) turbulence the vertical gust has a 1-sigma of ~10 ft/s,
correlated over ~5 s: its mean over a minute is +-5 ft/s, a third of the C182's ~15 ft/s sink.
So a short measurement says little about the glide still to fly; :attr:`SinkExcess.shrunk`
weighs it by ``model / (model + prior_ft)`` toward 0, and the replan margin
(:func:`replan_sink_margin`) adds a reserve on top.

>>> from aclm_planner.glide.aircraft import load_airframe
>>> af = load_airframe("c182_jsbsim")
>>> est = SinkExcessEstimator(af)
>>> import math
>>> sink = 90 * 1.68781 * math.tan(math.radians(af.gamma_air_deg(90.0, include_margin=False))) * 1.2
>>> for k in range(200):  # 90 kt, wings level, 20 % more sink than the polar
...     e = est.update(float(k), 8000.0 - sink * k, 90.0, 90.0, 0.0)
>>> round(e.fraction, 2), e.ready
(0.2, True)
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from aclm_planner.glide.energy import kinetic_height_ft
from aclm_planner.units import G0_MS2, KT_TO_FT_S, KT_TO_MS, RHO0_KG_M3, isa_density_kg_m3, wrap180

__all__ = ["SinkExcess", "SinkExcessEstimator", "StateSinkTracker", "replan_sink_margin", "replan_margin_ladder",
           "first_plan_margin_ladder", "MARGIN_LADDER", "ROUGH_AIR_MARGIN_LADDER", "margin_ladder_for"]


@dataclass(frozen=True)
class SinkExcess:
    """``fraction`` = measured / model - 1 (0 until ``ready``), ``measured_ft`` and ``model_ft``
    (energy height lost, ft, flaps-up samples), ``shrunk`` = fraction x model / (model + prior),
    ``ready`` once ``model_ft`` reaches the estimator's ``min_model_ft``."""

    fraction: float
    measured_ft: float
    model_ft: float
    shrunk: float
    ready: bool


class SinkExcessEstimator:
    """Accumulates the measured and the modelled energy-height loss (see the module docstring).

    ``airframe``: an :class:`~aclm_planner.glide.aircraft.Airframe` (its ``gamma_air_deg``);
    ``min_model_ft``: modelled loss before the fraction is reported; ``prior_ft``: the shrinkage
    weight's half point (ft of modelled loss).
    """

    def __init__(self, airframe, min_model_ft: float = 300.0, prior_ft: float = 500.0) -> None:
        if not (math.isfinite(min_model_ft) and min_model_ft > 0 and math.isfinite(prior_ft) and prior_ft >= 0):
            raise ValueError(f"SinkExcessEstimator: min_model_ft > 0 and prior_ft >= 0 needed, "
                             f"got {min_model_ft!r}, {prior_ft!r}")
        self.airframe = airframe
        self.min_model_ft, self.prior_ft = float(min_model_ft), float(prior_ft)
        self.measured_ft = self.model_ft = 0.0
        self._last: tuple[float, float, bool] | None = None  # (t_s, energy height ft, flaps up)

    def update(self, t_s: float, alt_ft: float, tas_kt: float, cas_kt: float, bank_deg: float,
               flaps_up: bool = True) -> SinkExcess:
        """Fold in one sample (ft MSL, kt TAS and KCAS, deg bank); a non-finite one is skipped."""
        if not all(math.isfinite(v) for v in (t_s, alt_ft, tas_kt, cas_kt, bank_deg)) or cas_kt <= 0:
            return self.estimate()
        energy = float(alt_ft + kinetic_height_ft(tas_kt))
        last, self._last = self._last, (float(t_s), energy, bool(flaps_up))
        if last is None or not (flaps_up and last[2]) or not t_s > last[0] or abs(bank_deg) >= 60.0:
            return self.estimate()
        load_factor = 1.0 / math.cos(math.radians(bank_deg))
        try:
            gamma = math.radians(self.airframe.gamma_air_deg(cas_kt, load_factor, include_margin=False))
        except ValueError:  # an airspeed outside the airframe's measured glides: no model to compare with
            return self.estimate()
        self.model_ft += tas_kt * KT_TO_FT_S * (t_s - last[0]) * math.tan(gamma)
        self.measured_ft += last[1] - energy
        return self.estimate()

    def restart(self) -> None:
        """The next sample starts a new interval (nothing is attributed to the time before it)."""
        self._last = None

    def estimate(self) -> SinkExcess:
        ready = self.model_ft >= self.min_model_ft
        fraction = self.measured_ft / self.model_ft - 1.0 if ready else 0.0
        weight = self.model_ft / (self.model_ft + self.prior_ft) if ready else 0.0
        return SinkExcess(fraction, self.measured_ft, self.model_ft, fraction * weight, ready)


def replan_sink_margin(excess: SinkExcess, base: float, reserve: float = 0.05, cap: float = 0.25) -> float:
    """The planning sink margin of a replan: the shrunk measured excess or the airframe's ``base``
    margin, whichever is larger, plus ``reserve``, within [base, cap] (fractions of the sink), rounded
    up to a hundredth (a replan builds one planner per margin).

    >>> replan_sink_margin(SinkExcess(0.3, 0.0, 0.0, 0.123, True), base=0.05)
    0.18
    >>> replan_sink_margin(SinkExcess(-0.2, 0.0, 0.0, -0.1, True), base=0.05)
    0.1
    """
    margin = min(cap, max(base, max(base, excess.shrunk) + reserve))
    return float(min(cap, math.ceil(round(margin * 100.0, 6)) / 100.0))


#: Planning sink margins a replan tries, largest first (fractions of the sink).
MARGIN_LADDER = (0.29, 0.22, 0.15, 0.10)

#: The ladder of a replan in rough air (:class:`~aclm_planner.inflight.gust_meter.GustMeter`): in
#: JSBSim's moderate turbulence a whole glide lost +16 % more height than the polar (median; p90
#: +32 %, the worst flights +40-55 %), so the first margin tried is near the airframe's limit
#: (:data:`~aclm_planner.glide.aircraft.MAX_PLANNING_SINK_MARGIN`).
ROUGH_AIR_MARGIN_LADDER = (0.45, 0.37, 0.29, 0.22, 0.15, 0.10)


def margin_ladder_for(rough: bool, height_above_threshold_ft: float = math.inf,
                      full_from_ft: float = 6000.0, smooth_below_ft: float = 3000.0) -> tuple[float, ...]:
    """The ladder a plan starts from: :data:`MARGIN_LADDER` in smooth air; in rough air
    :data:`ROUGH_AIR_MARGIN_LADDER` from ``full_from_ft`` above the threshold up, and below it a top
    rung falling linearly to the smooth ladder's at ``smooth_below_ft``.

    Why it falls: a plan made with more margin than the air takes arrives high, and close to the
    field there is no path left to lose it on: a replan there finds no site (too low for a circuit
    back to the approach fix, too high for the clean final the planner knows), and the flaps alone
    cross the threshold hundreds of feet up
    (aclm-fly row 3 with 0.45 at every height: 40 % of crossings in 0-100 ft, up to 787 ft; README,
    round 6; from 5000 / 2000 ft: 180 / 200 reached and 59 % of crossings in 0-100 ft, from these
    6000 / 3000 ft: 178 and 70 %).

    >>> margin_ladder_for(False)
    (0.29, 0.22, 0.15, 0.1)
    >>> margin_ladder_for(True, 6000.0)
    (0.45, 0.37, 0.29, 0.22, 0.15, 0.1)
    >>> margin_ladder_for(True, 4500.0)
    (0.37, 0.29, 0.22, 0.15, 0.1)
    >>> margin_ladder_for(True, 1200.0) == MARGIN_LADDER
    True
    """
    if not rough:
        return MARGIN_LADDER
    top_rough, top_smooth = max(ROUGH_AIR_MARGIN_LADDER), max(MARGIN_LADDER)
    frac = min(1.0, max(0.0, (height_above_threshold_ft - smooth_below_ft) / (full_from_ft - smooth_below_ft)))
    top = round(top_smooth + (top_rough - top_smooth) * frac, 2)
    return (top, *(m for m in ROUGH_AIR_MARGIN_LADDER if m < top - 1e-9)) if top > top_smooth else MARGIN_LADDER


def first_plan_margin_ladder(base: float, ladder: tuple[float, ...] = MARGIN_LADDER) -> list[float]:
    """The planning sink margins a first plan tries in turn, largest first: the ``ladder`` margins
    above the airframe's ``base``, then ``base`` itself (never less: before any sink is measured the
    airframe's margin is the floor).

    >>> first_plan_margin_ladder(0.05)
    [0.29, 0.22, 0.15, 0.1, 0.05]
    """
    return [m for m in sorted(ladder, reverse=True) if m > base] + [float(base)]


def replan_margin_ladder(excess: SinkExcess, base: float, ladder: tuple[float, ...] = MARGIN_LADDER) -> list[float]:
    """The planning sink margins a replan tries in turn, largest first: the ``ladder``, the measured
    one (:func:`replan_sink_margin`), the airframe's ``base`` and 0.

    The first margin with which a site is reachable wins, so a replan flies to the site it can reach
    with the most height in hand (a nearer one when the margin is thin) and the guidance's flaps bleed
    what the glide did not need. In JSBSim's moderate turbulence the sink of the glide still to fly is
    not the sink flown so far (sinking air changes from minute to minute: its 60 s means spread
    +-4 ft/s, a third of the C182's sink), so a margin sized from the measurement alone ran out
    (docs/benchmarks/flyable/README.md, round 4).

    >>> replan_margin_ladder(SinkExcess(0.3, 0.0, 0.0, 0.123, True), base=0.05)
    [0.29, 0.22, 0.18, 0.15, 0.1, 0.05, 0.0]
    """
    return sorted({*ladder, replan_sink_margin(excess, base), float(base), 0.0}, reverse=True)


class StateSinkTracker:
    """A :class:`SinkExcessEstimator` fed from an ``aircraft/state`` stream, which carries true
    airspeed and heading but neither calibrated airspeed, bank nor flaps (``planner_node``).

    KCAS is taken as the ISA equivalent airspeed TAS x sqrt(rho(h) / rho0) (the polar is in EAS;
    under 1 kt apart below 10,000 ft at glide speeds), bank as the coordinated-turn bank of the
    heading rate between two samples, atan(TAS x dpsi/dt / g). Flaps are taken as up: drag the
    autopilot commanded on purpose then counts as sink, which makes the replan margin larger,
    never smaller. Samples more than ``max_gap_s`` apart restart the interval (no sink is
    attributed across a gap in the stream).
    """

    def __init__(self, airframe, max_gap_s: float = 5.0, **estimator_kwargs) -> None:
        self.estimator = SinkExcessEstimator(airframe, **estimator_kwargs)
        self.max_gap_s = float(max_gap_s)
        self._last: tuple[float, float] | None = None  # (t_s, heading_deg)

    def update(self, t_s: float, alt_ft: float, tas_kt: float, heading_deg: float) -> SinkExcess:
        """Fold in one state (s, ft MSL, kt TAS, deg true); a non-finite one is skipped."""
        if not all(math.isfinite(v) for v in (t_s, alt_ft, tas_kt, heading_deg)):
            return self.estimator.estimate()
        last, self._last = self._last, (float(t_s), float(heading_deg))
        if last is None or not 0.0 < t_s - last[0] <= self.max_gap_s:
            self.estimator.restart()
            bank_deg = 0.0
        else:
            rate = math.radians(float(wrap180(heading_deg - last[1]))) / (t_s - last[0])
            bank_deg = math.degrees(math.atan(tas_kt * KT_TO_MS * rate / G0_MS2))
        try:
            cas_kt = tas_kt * math.sqrt(isa_density_kg_m3(alt_ft) / RHO0_KG_M3)
        except ValueError:  # outside the ISA troposphere: no model
            return self.estimator.estimate()
        return self.estimator.update(t_s, alt_ft, tas_kt, cas_kt, bank_deg)

    def estimate(self) -> SinkExcess:
        return self.estimator.estimate()
