"""A scripted normal-flight autopilot for the JSBSim C182 (:class:`~aclm_planner.sim.fdm.C182Fdm`).

A flight is a list of :class:`Segment` s flown one after the other; :class:`PhaseAutopilot`
steps the FDM one integration step at a time and knows the throttle it *commands* (what an
autopilot reports in ``VFR_HUD.throttle``)::

    ap = PhaseAutopilot(fdm, [Segment("cruise", 20.0, 95.0), Segment("chop", 30.0, 80.0, 0.0)])
    while not ap.finished:
        ap.step()
    ap.throttle_cmd, ap.phase          # 0.0, "chop"

Laws (the engine-out glide's inner loops, :class:`~aclm_planner.sim.autopilot.Autopilot`,
plus a throttle loop):

- elevator: pitch for the airspeed (KCAS); the airspeed command moves towards the segment's
  at ``speed_rate_kt_s`` (an autopilot's speed-demand slew, not a step);
- aileron / rudder: hold the segment's bank (deg, + right), null the sideslip;
- throttle: a segment's ``throttle_pct`` is commanded at once (a throttle chop or push is a
  step); ``None`` holds the altitude the segment started at: PI on the altitude error with
  climb-rate damping, slewed at ``throttle_slew_per_s`` (ArduPilot's default 100 %/s).

- mixture: leaned for best power at the altitude (:func:`best_power_mixture`, what a pilot
  does; the JSBSim engine at full rich gives 33 hp instead of 146 at 9000 ft, 70 KCAS), set
  once a second until the engine fails (the failure cuts the mixture).

Engine start: ``C182Fdm``'s ``set-running`` leaves the engine stopped in some initial states
(2000 ft, 70 KCAS), so :func:`start_engine` cranks it (magnetos both, starter) before a flight.

The autopilot does not know the engine: after :meth:`C182Fdm.fail_engine` it keeps flying
the same laws, so a held altitude drives the throttle command up to full (what ArduPilot's
TECS does when the total energy falls), and a fixed throttle stays where it was.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from aclm_planner.sim.autopilot import Autopilot
from aclm_planner.sim.fdm import C182Fdm

__all__ = ["PHASES", "Segment", "PhaseAutopilot", "best_power_mixture", "start_engine"]

#: Phase labels: ``chop`` = throttle to idle at once from a powered phase (then an idle glide),
#: ``push`` = idle to full at once (then a full-throttle climb).
PHASES = ("cruise", "turn", "climb", "descent", "idle_descent", "chop", "push", "speed_change")


def best_power_mixture(alt_ft: float) -> float:
    """Mixture command 0..1 of the JSBSim c182's best power at ``alt_ft`` (ft MSL), full throttle.

    Measured (90 s holding 70 and 110 KCAS, ISA, mixture 1.0 / 0.9 / 0.8 / 0.7 / 0.6): best at
    1.0 at 2000 ft (187-195 hp), 0.9 at 6000 ft (165-174 hp), 0.8 at 9000 ft (146-155 hp);
    a line through them, within [0.7, 1.0].
    """
    return min(1.0, max(0.7, 1.0 - (alt_ft - 3000.0) / 32000.0))


def start_engine(fdm: C182Fdm, crank_s: float = 2.0) -> None:
    """Crank the engine for ``crank_s`` (magnetos both, starter, mixture for the altitude),
    flying wings level at the initial airspeed; the FDM's clock advances by ``crank_s``."""
    f, ap = fdm.fdm, Autopilot.default()
    ap.pitch.theta_ff_rad = 0.0
    cas_kt = fdm["velocities/vc-kts"]
    f["fcs/mixture-cmd-norm"] = best_power_mixture(fdm["position/h-sl-ft"])
    f["propulsion/magneto_cmd"] = 3
    f["propulsion/starter_cmd"] = 1
    for _ in range(int(round(crank_s / fdm.dt_s))):
        fdm.set_controls(*ap.surfaces(fdm, cas_kt, 0.0))
        fdm.run()
    f["propulsion/starter_cmd"] = 0


@dataclass(frozen=True)
class Segment:
    """One phase: its label, duration s, airspeed KCAS, throttle % (None: hold altitude), bank deg."""

    phase: str
    duration_s: float
    cas_kt: float
    throttle_pct: float | None = None
    bank_deg: float = 0.0

    def __post_init__(self) -> None:
        if self.phase not in PHASES:
            raise ValueError(f"phase must be one of {PHASES}, got {self.phase!r}")


class PhaseAutopilot:
    """Flies ``segments`` on ``fdm``; see the module docstring. Gains: throttle per ft of altitude
    error ``kp_per_ft``, per ft/s of climb ``kd_per_fps``, integral per ft s ``ki_per_ft_s``."""

    def __init__(self, fdm: C182Fdm, segments: Sequence[Segment], *, speed_rate_kt_s: float = 1.5,
                 throttle_slew_per_s: float = 1.0, kp_per_ft: float = 0.003, kd_per_fps: float = 0.01,
                 ki_per_ft_s: float = 0.0004, initial_throttle: float = 0.6) -> None:
        if not segments:
            raise ValueError("a flight needs at least one segment")
        self.fdm, self.segments = fdm, list(segments)
        self.speed_rate_kt_s, self.throttle_slew_per_s = speed_rate_kt_s, throttle_slew_per_s
        self.kp_per_ft, self.kd_per_fps, self.ki_per_ft_s = kp_per_ft, kd_per_fps, ki_per_ft_s
        self.ap = Autopilot.default()
        self.ap.pitch.theta_ff_rad = 0.0
        self.index = 0
        self._steps = 0
        self.finished = False
        #: the throttle this autopilot commands, 0..1 (the engine may not follow it)
        self.throttle_cmd = initial_throttle
        self.speed_cmd_kt = fdm["velocities/vc-kts"]
        self._seg_start_s = fdm.fdm.get_sim_time()
        self._enter()

    @property
    def segment(self) -> Segment:
        return self.segments[self.index]

    @property
    def phase(self) -> str:
        return self.segment.phase

    @property
    def t_s(self) -> float:
        """Simulation time, s."""
        return float(self.fdm.fdm.get_sim_time())

    def _enter(self) -> None:
        self._alt_target_ft = self.fdm["position/h-sl-ft"]
        self._thr_integ = self.throttle_cmd  # bumpless: the altitude loop starts where the throttle is
        if self.segment.throttle_pct is not None:
            self.throttle_cmd = min(1.0, max(0.0, self.segment.throttle_pct / 100.0))

    def _throttle(self, dt_s: float) -> float:
        seg = self.segment
        if seg.throttle_pct is not None:
            return self.throttle_cmd
        err_ft = self._alt_target_ft - self.fdm["position/h-sl-ft"]
        self._thr_integ = min(1.0, max(0.0, self._thr_integ + self.ki_per_ft_s * err_ft * dt_s))
        want = self._thr_integ + self.kp_per_ft * err_ft - self.kd_per_fps * self.fdm["velocities/h-dot-fps"]
        step = self.throttle_slew_per_s * dt_s
        return min(1.0, max(0.0, min(self.throttle_cmd + step, max(self.throttle_cmd - step, want))))

    def step(self) -> None:
        """One FDM integration step (``fdm.dt_s``) under the current segment's laws."""
        f, dt = self.fdm, self.fdm.dt_s
        if not self.finished and self.t_s - self._seg_start_s >= self.segment.duration_s - 1e-9:
            if self.index + 1 < len(self.segments):
                self.index += 1
                self._seg_start_s = self.t_s
                self._enter()
            else:
                self.finished = True
        seg = self.segment
        dv = seg.cas_kt - self.speed_cmd_kt
        self.speed_cmd_kt += max(-self.speed_rate_kt_s * dt, min(self.speed_rate_kt_s * dt, dv))
        self.throttle_cmd = self._throttle(dt)
        f.set_throttle(self.throttle_cmd)
        self._steps += 1
        if self._steps % 120 == 1 and not f.engine_failed:
            f.fdm["fcs/mixture-cmd-norm"] = best_power_mixture(f["position/h-sl-ft"])
        f.set_controls(*self.ap.surfaces(f, self.speed_cmd_kt, math.radians(seg.bank_deg)))
        f.run()

    @property
    def duration_s(self) -> float:
        """Total scripted time, s."""
        return sum(s.duration_s for s in self.segments)
