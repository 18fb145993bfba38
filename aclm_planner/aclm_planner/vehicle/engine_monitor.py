"""Engine-out detection on board, from the autopilot's telemetry (ROS-free, vehicle clock).

:class:`EngineMonitor` takes one :class:`EngineSample` at a time and returns a
:class:`EngineOutDetection` once, when the engine has failed::

    mon = EngineMonitor(load_engine_profile("c182_jsbsim"), load_airframe("c182_jsbsim"))
    det = mon.update(EngineSample(t_s, ias_mps, tas_mps, alt_msl_m, throttle_pct, rpm))
    det.signal, det.latency_s, det.text     # "rpm", 0.3, "engine speed 1310 rpm ..."

Two detectors run side by side; the first to hold its evidence wins (see
:mod:`aclm_planner.vehicle.engine_profile` for the thresholds):

- **RPM** (``RPM``, ``EFI_STATUS`` or ``ESC_TELEMETRY``), when the vehicle reports it;
- **energy**: the energy-height rate, the least-squares slope of h + V^2/2g (TAS) over
  ``energy_window_s``, against what the *commanded* throttle should give. The throttle is
  the smallest commanded in the window and one second before it, so a throttle chop
  lowers the expectation at once and an engine spooling up after a throttle push is
  given time. A glide at idle expects nothing and is never judged: that is how an
  autopilot-commanded idle descent stays a normal flight.

Every threshold must hold for its hold time (hysteresis: the energy detector clears only
above ``energy_clear_fraction``). After a detection the monitor stays latched until
:meth:`reset` or until the vehicle clock runs back (the autopilot restarted: a new flight).
Times are the vehicle's own clock (``time_boot_ms``), so a simulator that runs faster than
real time is judged as a real-time flight would be.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from typing import Any

from aclm_msgs_json.units import MS_TO_KT
from aclm_planner.glide.aircraft import Airframe
from aclm_planner.units import G0_MS2
from aclm_planner.vehicle.engine_profile import EngineProfile

__all__ = ["EngineMonitor", "EngineOutDetection", "EngineSample"]



@dataclass(frozen=True)
class EngineSample:
    """One moment of telemetry: vehicle clock s, indicated and true airspeed m/s, altitude
    m MSL, commanded throttle %, engine speed rev/min (None: not reported). ``tas_mps`` is the
    airspeed the kinetic energy is counted with: best the ground velocity minus the wind estimate."""

    t_s: float
    ias_mps: float
    tas_mps: float
    alt_msl_m: float
    throttle_pct: float
    rpm: float | None = None
    rpm_source: str = "RPM"
    #: the airspeed sensor's true airspeed, m/s, when ``tas_mps`` comes from elsewhere (the ground
    #: velocity minus the wind): their difference is what gusts do to the sensor
    sensor_tas_mps: float | None = None


@dataclass(frozen=True)
class EngineOutDetection:
    """The evidence: which signal, its values (units in the key suffix), the vehicle-clock
    time the signal first showed the failure and the time it was declared."""

    signal: str
    values: dict[str, Any]
    onset_s: float
    detected_s: float
    text: str

    @property
    def latency_s(self) -> float:
        return max(0.0, self.detected_s - self.onset_s)


@dataclass
class _Hold:
    """A condition that must stay true for ``hold_s`` (vehicle clock)."""

    hold_s: float
    since_s: float | None = None

    def update(self, true: bool, t_s: float) -> bool:
        if not true:
            self.since_s = None
            return False
        if self.since_s is None:
            self.since_s = t_s
        return t_s - self.since_s >= self.hold_s - 1e-9


@dataclass
class _History:
    samples: deque = field(default_factory=deque)

    def add(self, s: EngineSample, keep_s: float) -> None:
        self.samples.append(s)
        while self.samples and s.t_s - self.samples[0].t_s > keep_s:
            self.samples.popleft()


def _energy_rate_mps(window: list[EngineSample]) -> float:
    """Least-squares slope of the energy height h + V^2/(2 g) over the samples, m/s."""
    ts = [s.t_s for s in window]
    es = [s.alt_msl_m + s.tas_mps ** 2 / (2.0 * G0_MS2) for s in window]
    tm, em = sum(ts) / len(ts), sum(es) / len(es)
    den = sum((t - tm) ** 2 for t in ts)
    return sum((t - tm) * (e - em) for t, e in zip(ts, es)) / den if den > 0 else 0.0


class EngineMonitor:
    """See the module docstring. ``airframe``'s polar gives the dead-engine sink."""

    def __init__(self, profile: EngineProfile, airframe: Airframe) -> None:
        self.profile, self.airframe = profile, airframe
        self.reset()

    def reset(self) -> None:
        """Forget everything (a new flight, an autopilot reboot, or after an emergency ended)."""
        p = self.profile
        self.detection: EngineOutDetection | None = None
        self._hist = _History()
        self._rpm_hold = _Hold(p.rpm_hold_s)
        self._energy_hold = _Hold(p.energy_hold_s)
        self._energy_failing = False
        self._short_rates: deque = deque()  # (t_s, energy rate over energy_window_s): the air's roughness
        self.last_power_fraction: float | None = None
        self.last_energy_rate_mps: float | None = None
        self.last_spread_mps: float | None = None

    def _dead_sink_mps(self, s: EngineSample) -> float:
        """The dead-engine sink at the sample's airspeed (m/s). An airframe with measured glides
        knows the angle only between its slowest and fastest glide: outside them (a take-off roll,
        a fast cruise) the nearest measured angle is used, an approximation that the profile's
        ``excess_table`` was measured with."""
        kt = max(1.0, s.ias_mps * MS_TO_KT)
        points = self.airframe.glide_points
        if points:
            kt = min(max(kt, points[0][0]), points[-1][0])
        gamma = math.radians(self.airframe.gamma_air_deg(kt, include_margin=False))
        return s.tas_mps * math.sin(gamma)

    def update(self, s: EngineSample) -> EngineOutDetection | None:
        """Feed one sample; the detection the first time the evidence holds, else None."""
        p = self.profile
        if self._hist.samples and s.t_s < self._hist.samples[-1].t_s - 1.0:
            self.reset()  # the vehicle clock went back: an autopilot restart, a new flight
        if self.detection is not None:
            self._hist.add(s, 1.0)  # latched; kept only to see a restart
            return None
        keep = max(p.rpm_reference_s, p.energy_window_s + 1.0, p.energy_rough_window_s + 1.0) + 1.0
        self._hist.add(s, keep)
        if s.ias_mps < p.min_airborne_ias_mps:
            self._rpm_hold.update(False, s.t_s)
            self._energy_hold.update(False, s.t_s)
            return None
        # an engine speed on the link is the better witness: the energy check (which a downdraft can
        # fool) speaks only for a vehicle that reports none
        det = self._rpm(s) if s.rpm is not None else self._energy(s)
        if det is not None:
            self.detection = det
        return det

    # -- RPM -------------------------------------------------------------------------------
    def _rpm(self, s: EngineSample) -> EngineOutDetection | None:
        p, rpm = self.profile, float(s.rpm or 0.0)
        # the lowest throttle of the last seconds: a chop lowers what is expected at once, a push only
        # once the engine has had the time to spool up
        thr = min(h.throttle_pct for h in self._hist.samples if s.t_s - h.t_s <= p.rpm_reference_s)
        slowest = p.slowest_running_rpm(thr)
        why = ""
        if p.rpm_idle_floor_rpm > 0 and rpm < p.rpm_idle_floor_rpm:
            why = f"below {p.rpm_idle_floor_rpm:.0f} rpm, slower than the engine turns even at idle"
        elif rpm < p.rpm_floor_rpm and s.throttle_pct >= p.rpm_throttle_gate_pct:
            why = f"below {p.rpm_floor_rpm:.0f} rpm with the throttle at {s.throttle_pct:.0f} %"
        elif slowest > 0 and rpm < (1.0 - p.rpm_drop_fraction) * slowest:
            why = (f"{1.0 - rpm / slowest:.0%} below the {slowest:.0f} rpm a running engine turns at least at "
                   f"{thr:.0f} % throttle (the lowest commanded in {p.rpm_reference_s:.0f} s)")
        else:
            why = self._rpm_fall_at_steady_throttle(s, rpm)
        if not self._rpm_hold.update(bool(why), s.t_s):
            return None
        onset = self._rpm_hold.since_s if self._rpm_hold.since_s is not None else s.t_s
        src = s.rpm_source
        return EngineOutDetection("rpm" if src == "RPM" else "efi" if src == "EFI_STATUS" else "esc",
                                  {"rpm": round(rpm, 1), "throttle_pct": round(s.throttle_pct, 1),
                                   "slowest_running_rpm": round(slowest, 1),
                                   "ias_mps": round(s.ias_mps, 2), "message": src},
                                  onset, s.t_s, f"engine speed {rpm:.0f} rpm ({src}): {why}")

    def _rpm_fall_at_steady_throttle(self, s: EngineSample, rpm: float) -> str:
        """With the throttle held (within 3 %) over the reference window, a fall by more than
        ``rpm_steady_drop_fraction`` below the median speed of that window: faster than the table
        where the table's margin is wide (a part-throttle descent); never after a throttle change,
        which moves the speed by itself."""
        p = self.profile
        recent = [h for h in self._hist.samples if s.t_s - h.t_s <= p.rpm_reference_s + 0.5]
        throttles = [h.throttle_pct for h in recent]
        ref = sorted(float(h.rpm) for h in recent if h.rpm is not None and s.t_s - h.t_s >= 0.5)
        if len(ref) < 3 or max(throttles) - min(throttles) > 3.0 or recent[0].t_s > s.t_s - p.rpm_reference_s:
            return ""
        median = ref[len(ref) // 2]
        if rpm >= (1.0 - p.rpm_steady_drop_fraction) * median:
            return ""
        return (f"fell from {median:.0f} rpm by {1.0 - rpm / median:.0%} with the throttle held at "
                f"{s.throttle_pct:.0f} %")

    # -- energy ----------------------------------------------------------------------------
    def _roughness_mps(self, s: EngineSample) -> float | None:
        """How rough the air is: the spread (standard deviation, m/s) of 1-s means of the airspeed
        sensor against the ground velocity minus the wind, from 40 s to 5 s ago (so nothing that
        happens now counts). In calm air the two differ by a steady wind-estimate error; gusts move the sensor
        at once and the aircraft only slowly. None: no sensor airspeed, or under 20 s measured."""
        q = self._short_rates
        if s.sensor_tas_mps is None:
            return None
        q.append((s.t_s, s.sensor_tas_mps - s.tas_mps))
        while q and s.t_s - q[0][0] > 40.0:
            q.popleft()
        # 1-s means first: a pitot's white noise (ArduPilot SITL simulates one) averages out, gusts,
        # which last seconds, do not
        bins: dict[int, list[float]] = {}
        for t, d in q:
            if s.t_s - t >= 5.0:
                bins.setdefault(int(t), []).append(d)
        means = [sum(v) / len(v) for v in bins.values()]
        if len(means) < 20 or q[0][0] > s.t_s - 25.0:  # less than 20 s of air measured
            return None
        mean = sum(means) / len(means)
        return math.sqrt(sum((d - mean) ** 2 for d in means) / len(means))

    def _energy(self, s: EngineSample) -> EngineOutDetection | None:
        p = self.profile
        short = [h for h in self._hist.samples if s.t_s - h.t_s <= p.energy_window_s]
        if len(short) < 4 or short[-1].t_s - short[0].t_s < 0.6 * p.energy_window_s:
            return None
        spread = self._roughness_mps(s)
        self.last_spread_mps = spread
        # calm air: the short window; rough air (or not measured yet): the long one, which averages
        # vertical gusts out (a downdraft loses energy against the ground as a dead engine does)
        calm = spread is not None and spread <= p.energy_calm_spread_mps
        window_s = p.energy_window_s if calm else p.energy_rough_window_s
        window = short if calm else [h for h in self._hist.samples if s.t_s - h.t_s <= window_s]
        if window[-1].t_s - window[0].t_s < 0.6 * window_s:
            return None
        thr = min(h.throttle_pct for h in self._hist.samples if s.t_s - h.t_s <= window_s + 1.0)
        expected = p.expected_excess_mps(thr)
        if not calm and thr < p.energy_rough_min_throttle_pct:
            # in rough air a part-throttle descent loses energy to the gusts as a dead engine would:
            # judged only once the autopilot asks for most of the power (as it does when it is lost)
            expected = 0.0
        rate = _energy_rate_mps(window)
        sink = sum(self._dead_sink_mps(h) for h in window) / len(window)
        delivered = rate + sink  # what the engine adds to the dead-engine glide, m/s
        self.last_energy_rate_mps = rate
        if expected < p.energy_min_expected_mps:
            self.last_power_fraction = None
            self._energy_failing = False
            self._energy_hold.update(False, s.t_s)
            return None
        frac = delivered / expected
        self.last_power_fraction = frac
        # hysteresis: below fail starts the hold; only above clear ends a failing episode
        failing = frac < p.energy_fail_fraction or (self._energy_failing and frac < p.energy_clear_fraction)
        self._energy_failing = failing
        if not self._energy_hold.update(self._energy_failing, s.t_s):
            return None
        onset = self._energy_hold.since_s if self._energy_hold.since_s is not None else s.t_s
        air = "calm air" if calm else "rough or unmeasured air"
        text = (f"energy-height rate {rate:+.2f} m/s over {window_s:.0f} s ({air}) at {thr:.0f} % throttle: "
                f"the engine delivers {delivered:+.2f} m/s "
                f"over the dead-engine glide ({sink:.2f} m/s sink), {frac:.0%} of the {expected:.2f} m/s that throttle "
                f"should give, for {s.t_s - onset:.1f} s")
        return EngineOutDetection("energy", {"energy_rate_mps": round(rate, 3), "throttle_pct": round(thr, 1),
                                             "expected_excess_mps": round(expected, 3),
                                             "delivered_excess_mps": round(delivered, 3),
                                             "power_fraction": round(frac, 3), "ias_mps": round(s.ias_mps, 2),
                                             "window_s": window_s,
                                             "roughness_mps": -1.0 if spread is None else round(spread, 3)},
                                  onset, s.t_s, text)
