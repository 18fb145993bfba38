"""Engine-out detection benchmark on the JSBSim C182 (ROS-free): cases, runner, statistics.

Each case is one flight of :class:`~aclm_planner.bench.flight_phases.PhaseAutopilot`; its
telemetry takes the real path: :func:`~aclm_planner.sim.telemetry_messages.telemetry_message`
builds the messages at ACLM's requested rates (10 Hz ``GLOBAL_POSITION_INT`` / ``ATTITUDE`` /
``VFR_HUD`` / ``RPM``, 2 Hz ``WIND``, 1 Hz ArduPilot ``HEARTBEAT``, staggered by 25 ms within
each 0.1 s), pymavlink packs them (``MAVLink(None)``) and parses them back (``parse_buffer``),
and every :class:`MonitorConfig` gets its own
:class:`~aclm_planner.vehicle.vehicle_monitor.VehicleMonitor` fed with ``now_s`` = the vehicle
clock. Configurations run on the *same* flight: ``with_rpm=False`` drops the ``RPM`` message
(PX4 SIH sends none)::

    cases = failure_cases(50, seed=1) + normal_cases(50, seed=2)
    result = run_case(cases[0], default_configs())
    result.outcomes["rpm"].latency_s            # detection time - failure time, s (vehicle clock)

A detection before the failure, or in a normal flight, is a *false detection*: it is recorded
(time, phase, evidence) and that monitor's engine detector is reset so later ones count too.
A failure not detected within :data:`MISS_AFTER_S` is a miss. An exception raised by
``on_message`` is counted per configuration (``errors``; the message is then lost, as the
link's reader thread drops it) with its first text.
"""
from __future__ import annotations

import multiprocessing
import random
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mav

from aclm_planner.bench.flight_phases import PhaseAutopilot, Segment, start_engine
from aclm_planner.glide.aircraft import Airframe, load_airframe
from aclm_planner.sim.fdm import C182Fdm
from aclm_planner.sim.simulator import SimWind
from aclm_planner.sim.telemetry_messages import telemetry_message
from aclm_planner.vehicle.engine_profile import EngineProfile, load_engine_profile
from aclm_planner.vehicle.vehicle_monitor import VehicleMonitor

__all__ = ["FlightCase", "MonitorConfig", "Outcome", "CaseResult", "failure_cases", "normal_cases",
           "default_configs", "run_case", "run_all", "summarize", "result_row",
           "MISS_AFTER_S", "FAILURE_PHASES"]

#: a failure not detected this long after it (vehicle clock, s) is a miss
MISS_AFTER_S = 60.0
FAILURE_PHASES = ("cruise", "climb", "descent", "turn")
#: (FDM steps of 1/120 s) period and phase of each message: 10 Hz staggered by 25 ms, WIND 2 Hz, HEARTBEAT 1 Hz
_SCHEDULE = (("GLOBAL_POSITION_INT", 12, 0), ("ATTITUDE", 12, 3), ("VFR_HUD", 12, 6), ("RPM", 12, 9),
             ("WIND", 60, 6), ("HEARTBEAT", 120, 0))
_LAT0_DEG, _LON0_DEG = 38.9, -77.0


@dataclass(frozen=True)
class FlightCase:
    """One flight: start state (ft MSL, KCAS, deg true), steady wind (kt, FROM deg), turbulence
    (``none`` / ``light``, JSBSim seed), the segments, and the failure (s of simulation time
    after the engine start, None: a normal flight) with the phase it falls in."""

    name: str
    alt_ft: float
    cas_kt: float
    heading_deg: float
    wind_kt: float
    wind_from_deg: float
    turbulence: str
    turbulence_seed: int
    segments: tuple[Segment, ...]
    fail_after_s: float | None = None
    phase: str = "mixed"


@dataclass(frozen=True)
class MonitorConfig:
    """A detector configuration: its name, engine profile, airframe, and whether ``RPM`` is sent."""

    name: str
    profile: EngineProfile
    airframe: Airframe
    with_rpm: bool


@dataclass
class Outcome:
    """One configuration on one flight: the true detection's latency s (None: none), its signal
    and evidence, false detections [{t_s, phase, signal, text}], ``on_message`` errors."""

    latency_s: float | None = None
    signal: str = ""
    text: str = ""
    false_detections: list[dict[str, Any]] = field(default_factory=list)
    errors: int = 0
    first_error: str = ""


@dataclass
class CaseResult:
    case: FlightCase
    failure_s: float | None
    flown_s: float
    outcomes: dict[str, Outcome]
    min_alt_ft: float


def default_configs(profile: str = "c182_jsbsim", airframe: str = "c182_jsbsim",
                    suffix: str = "") -> list[MonitorConfig]:
    """The two configurations of the issue: ``rpm`` (RPM message sent) and ``energy`` (none);
    ``profile`` a name or a YAML path."""
    p, a = load_engine_profile(profile), load_airframe(airframe)
    return [MonitorConfig("rpm" + suffix, p, a, True), MonitorConfig("energy" + suffix, p, a, False)]


def _environment(rng: random.Random) -> dict[str, Any]:
    turb = "light" if rng.random() < 0.3 else "none"
    return dict(heading_deg=rng.uniform(0.0, 360.0), wind_kt=rng.uniform(0.0, 20.0),
                wind_from_deg=rng.uniform(0.0, 360.0), turbulence=turb, turbulence_seed=rng.randrange(1, 10_000))


def failure_cases(n: int, seed: int, settle_s: float = 20.0) -> list[FlightCase]:
    """``n`` failures: phase uniform over :data:`FAILURE_PHASES`, 2000-9000 ft, 70-110 KCAS, wind
    0-20 kt from anywhere, 30 % light turbulence; a ``settle_s`` cruise, then the phase, the
    failure 2-40 s into it; climb at full throttle, descent at 25-55 %, turn 20-30 deg bank
    either way holding altitude (as cruise)."""
    rng, out = random.Random(seed), []
    for i in range(n):
        phase = rng.choice(FAILURE_PHASES)
        alt, cas = rng.uniform(2000.0, 9000.0), rng.uniform(70.0, 110.0)
        env = _environment(rng)
        into_s = rng.uniform(2.0, 40.0)
        long_s = into_s + MISS_AFTER_S + 5.0
        thr = {"climb": 100.0, "descent": rng.uniform(25.0, 55.0)}.get(phase)
        bank = rng.choice((-1.0, 1.0)) * rng.uniform(20.0, 30.0) if phase == "turn" else 0.0
        segs = (Segment("cruise", settle_s, cas), Segment(phase, long_s, cas, thr, bank))
        out.append(FlightCase(f"fail-{i:02d}-{phase}", alt, cas, segments=segs, fail_after_s=settle_s + into_s,
                              phase=phase, **env))
    return out


def _maneuver(kind: str, rng: random.Random, cas: float) -> list[Segment]:
    if kind == "turn":
        return [Segment("turn", rng.uniform(20.0, 60.0), cas, None, rng.choice((-1, 1)) * rng.uniform(20.0, 30.0))]
    if kind == "climb":
        return [Segment("climb", rng.uniform(30.0, 60.0), rng.uniform(70.0, 95.0), 100.0)]
    if kind == "descent":
        return [Segment("descent", rng.uniform(30.0, 60.0), cas, rng.uniform(15.0, 50.0))]
    if kind == "chop":  # cruise -> idle at once, an idle glide, then idle -> full at once
        return [Segment("chop", rng.uniform(20.0, 40.0), rng.uniform(70.0, 100.0), 0.0),
                Segment("push", rng.uniform(20.0, 40.0), rng.uniform(70.0, 90.0), 100.0)]
    if kind == "idle_descent":
        return [Segment("idle_descent", rng.uniform(30.0, 50.0), rng.uniform(70.0, 110.0), 0.0)]
    new = min(110.0, max(70.0, cas + rng.choice((-1, 1)) * rng.uniform(15.0, 30.0)))
    return [Segment("speed_change", rng.uniform(30.0, 50.0), new)]


def normal_cases(n: int, seed: int, duration_s: float = 300.0) -> list[FlightCase]:
    """``n`` flights without a failure, ``duration_s`` each: a 20 s cruise, then the maneuvers
    turn, climb, descent, chop (+ push), idle descent and speed change in a random order, each
    followed by 10-20 s of cruise; the segments after the first are scaled to fill ``duration_s``.
    3000-9000 ft, 70-110 KCAS, wind and turbulence as :func:`failure_cases`."""
    rng, out = random.Random(seed), []
    kinds = ["turn", "climb", "descent", "chop", "idle_descent", "speed_change"]
    for i in range(n):
        alt, cas = rng.uniform(3000.0, 9000.0), rng.uniform(70.0, 110.0)
        env = _environment(rng)
        segs, order, speed = [Segment("cruise", 20.0, cas)], rng.sample(kinds, len(kinds)), cas
        for kind in order:
            segs += _maneuver(kind, rng, speed)
            speed = segs[-1].cas_kt
            segs.append(Segment("cruise", rng.uniform(10.0, 20.0), speed))
        # every maneuver is flown: the segments after the first scale to fill duration_s exactly
        scale = (duration_s - segs[0].duration_s) / sum(x.duration_s for x in segs[1:])
        segs = segs[:1] + [Segment(x.phase, x.duration_s * scale, x.cas_kt, x.throttle_pct, x.bank_deg)
                           for x in segs[1:]]
        out.append(FlightCase(f"normal-{i:02d}", alt, cas, segments=tuple(segs), **env))
    return out


def _heartbeat() -> Any:
    return mav.MAVLink_heartbeat_message(mav.MAV_TYPE_FIXED_WING, mav.MAV_AUTOPILOT_ARDUPILOTMEGA,
                                         mav.MAV_MODE_FLAG_SAFETY_ARMED | mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                                         10, mav.MAV_STATE_ACTIVE, 3)


def run_case(case: FlightCase, configs: list[MonitorConfig], ground_stop_ft: float = 300.0) -> CaseResult:
    """Fly ``case`` and feed its telemetry to one monitor per configuration (module docstring).
    A failure flight ends :data:`MISS_AFTER_S` after the failure or when every configuration has
    detected it; any flight ends below ``ground_stop_ft`` ft (terrain at 0 ft MSL)."""
    fdm = C182Fdm(_LAT0_DEG, _LON0_DEG, case.alt_ft, case.heading_deg, case.cas_kt, case.wind_kt,
                  case.wind_from_deg)
    fdm.set_turbulence(case.turbulence, case.turbulence_seed)
    start_engine(fdm)
    t0 = fdm.fdm.get_sim_time()
    ap = PhaseAutopilot(fdm, case.segments, initial_throttle=float(fdm["fcs/throttle-cmd-norm"]))
    tx, rx = mav.MAVLink(None, srcSystem=1, srcComponent=1), mav.MAVLink(None)
    wind, home = SimWind(case.wind_kt, case.wind_from_deg), (_LAT0_DEG, _LON0_DEG, 0.0)
    monitors = {c.name: VehicleMonitor(c.profile, c.airframe) for c in configs}
    outcomes = {c.name: Outcome() for c in configs}
    fail_at = None if case.fail_after_s is None else t0 + case.fail_after_s
    failure_s: float | None = None
    step, min_alt = 0, case.alt_ft
    while not ap.finished:
        if fail_at is not None and failure_s is None and ap.t_s >= fail_at - 1e-9:
            fdm.fail_engine()
            failure_s = ap.t_s
        ap.step()
        step += 1
        due = [name for name, period, phase in _SCHEDULE if step % period == phase]
        if not due:
            continue
        st = fdm.state()
        min_alt = min(min_alt, st.alt_ft)
        for name in due:
            msg = _heartbeat() if name == "HEARTBEAT" else telemetry_message(
                name, st, throttle_cmd=ap.throttle_cmd, wind=wind, home=home)
            if msg is None:
                raise ValueError(f"telemetry_message builds no {name}")
            for parsed in rx.parse_buffer(msg.pack(tx)) or []:
                _feed(parsed, st.t_s, configs, monitors, outcomes, failure_s, ap.phase)
        if st.alt_ft < ground_stop_ft:
            break
        if failure_s is not None and (st.t_s - failure_s > MISS_AFTER_S + 0.5
                                      or all(o.latency_s is not None for o in outcomes.values())):
            break
    return CaseResult(case, None if failure_s is None else failure_s - t0, ap.t_s - t0, outcomes, min_alt)


def _feed(msg: Any, t_s: float, configs: list[MonitorConfig], monitors: dict[str, VehicleMonitor],
          outcomes: dict[str, Outcome], failure_s: float | None, phase: str) -> None:
    for c in configs:
        if msg.get_type() == "RPM" and not c.with_rpm:
            continue
        out, mon = outcomes[c.name], monitors[c.name]
        if out.latency_s is not None:
            continue
        try:
            events = mon.on_message(msg, t_s)
        except Exception as exc:  # noqa: BLE001 - counted: the node's link drops the message the same way
            out.errors += 1
            out.first_error = out.first_error or f"t={t_s:.1f} s ({phase}): {exc!r}"
            continue
        for ev in events:
            if ev.kind != "engine_out" or ev.detection is None:
                continue
            det = ev.detection
            if failure_s is not None and det.detected_s >= failure_s - 1e-3:
                out.latency_s, out.signal, out.text = det.detected_s - failure_s, det.signal, det.text
            else:
                out.false_detections.append({"t_s": round(det.detected_s, 2), "phase": phase,
                                             "signal": det.signal, "text": det.text})
                mon.engine.reset()


def _run_one(args: tuple[FlightCase, list[MonitorConfig]]) -> CaseResult:
    return run_case(*args)


def run_all(cases: list[FlightCase], configs: list[MonitorConfig], workers: int = 2,
            progress: Callable[[CaseResult], None] | None = None) -> list[CaseResult]:
    """Every case on ``workers`` processes, in the cases' order; ``progress`` sees each result."""
    jobs = [(c, configs) for c in cases]
    out: list[CaseResult] = []
    if workers <= 1:
        for job in jobs:
            out.append(_run_one(job))
            if progress is not None:
                progress(out[-1])
        return out
    with multiprocessing.get_context("spawn").Pool(workers) as pool:
        for res in pool.imap_unordered(_run_one, jobs):
            out.append(res)
            if progress is not None:
                progress(res)
    order = {c.name: i for i, c in enumerate(cases)}
    return sorted(out, key=lambda r: order[r.case.name])


def _latency_stats(values: list[float]) -> dict[str, float | None]:
    if not values:
        return {"median_s": None, "p95_s": None, "max_s": None}
    a = np.asarray(values)
    return {"median_s": round(float(np.median(a)), 3), "p95_s": round(float(np.percentile(a, 95)), 3),
            "max_s": round(float(a.max()), 3)}


def summarize(results: list[CaseResult], config: str) -> dict[str, Any]:
    """One configuration's figures: detection latency (s, median / p95 linear-interpolated / max)
    over the detected failures, overall and per phase; misses; false detections (normal flights,
    and failure flights before the failure) with their phase and evidence; ``on_message`` errors."""
    fails = [r for r in results if r.case.fail_after_s is not None]
    normals = [r for r in results if r.case.fail_after_s is None]
    lat = [r.outcomes[config].latency_s for r in fails]
    per_phase = {}
    for ph in FAILURE_PHASES:
        sub = [r for r in fails if r.case.phase == ph]
        vals = [v for v in (r.outcomes[config].latency_s for r in sub) if v is not None]
        per_phase[ph] = {"n": len(sub), "misses": len(sub) - len(vals), **_latency_stats(vals)}
    false = [dict(f, flight=r.case.name, turbulence=r.case.turbulence) for r in results
             for f in r.outcomes[config].false_detections]
    signals: dict[str, int] = {}
    for r in fails:
        if r.outcomes[config].latency_s is not None:
            signals[r.outcomes[config].signal] = signals.get(r.outcomes[config].signal, 0) + 1
    errs = [r for r in results if r.outcomes[config].errors]
    return {"config": config, "failures": len(fails), "detected": sum(v is not None for v in lat),
            "misses": [r.case.name for r in fails if r.outcomes[config].latency_s is None],
            "latency": _latency_stats([v for v in lat if v is not None]), "per_phase": per_phase,
            "signals": signals, "normal_flights": len(normals),
            "false_detections_normal": sum(1 for f in false if f["flight"].startswith("normal")),
            "normal_flights_with_false": len({f["flight"] for f in false if f["flight"].startswith("normal")}),
            "false_detections_before_failure": sum(1 for f in false if f["flight"].startswith("fail")),
            "false_detections": false,
            "on_message_errors": sum(r.outcomes[config].errors for r in results),
            "flights_with_errors": len(errs), "first_errors": [r.outcomes[config].first_error for r in errs[:3]]}


def result_row(r: CaseResult) -> dict[str, Any]:
    """One flight for the results JSON (case draw, what happened per configuration)."""
    c = r.case
    return {"name": c.name, "phase": c.phase, "alt_ft": round(c.alt_ft), "cas_kt": round(c.cas_kt, 1),
            "wind_kt": round(c.wind_kt, 1), "wind_from_deg": round(c.wind_from_deg), "turbulence": c.turbulence,
            "segments": [[s.phase, round(s.duration_s, 1), round(s.cas_kt, 1),
                          None if s.throttle_pct is None else round(s.throttle_pct), round(s.bank_deg, 1)]
                         for s in c.segments],
            "failure_s": None if r.failure_s is None else round(r.failure_s, 3), "flown_s": round(r.flown_s, 1),
            "min_alt_ft": round(r.min_alt_ft),
            "outcomes": {k: {"latency_s": None if o.latency_s is None else round(o.latency_s, 3), "signal": o.signal,
                             "text": o.text, "false_detections": o.false_detections, "errors": o.errors,
                             "first_error": o.first_error} for k, o in r.outcomes.items()}}
