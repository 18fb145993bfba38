"""The engine-out detection benchmark: seeded draws, real telemetry path, latencies and false detections.

A few short JSBSim flights (about 1 s each): a calm cruise failure must be seen by RPM within
1 s and by energy within 5 s; a calm throttle chop and push must not be a detection; a cruise
faster than the airframe's fastest measured glide raises no error.
"""
from __future__ import annotations

from aclm_planner.bench.engine_out import (
    FlightCase,
    default_configs,
    failure_cases,
    normal_cases,
    run_case,
    summarize,
)
from aclm_planner.bench.flight_phases import Segment


def _calm(name: str, segments: tuple[Segment, ...], cas_kt: float, fail_after_s: float | None) -> FlightCase:
    return FlightCase(name, 6000.0, cas_kt, 90.0, 0.0, 0.0, "none", 1, segments, fail_after_s,
                      "cruise" if fail_after_s is not None else "mixed")


def test_draws_are_seeded_and_cover_the_phases():
    a, b = failure_cases(12, seed=3), failure_cases(12, seed=3)
    assert a == b and a != failure_cases(12, seed=4)
    assert all(2000.0 <= c.alt_ft <= 9000.0 and 70.0 <= c.cas_kt <= 110.0 and c.wind_kt <= 20.0 for c in a)
    normal = normal_cases(3, seed=5)
    assert all(abs(sum(s.duration_s for s in c.segments) - 300.0) < 1e-6 for c in normal)
    assert all({"chop", "push"} <= {s.phase for s in c.segments} for c in normal)


def test_cruise_failure_is_detected_within_the_targets():
    case = _calm("cruise", (Segment("cruise", 20.0, 90.0), Segment("cruise", 70.0, 90.0)), 90.0, 25.0)
    res = run_case(case, default_configs())
    rpm, energy = res.outcomes["rpm"], res.outcomes["energy"]
    assert rpm.signal == "rpm" and 0.0 < rpm.latency_s <= 1.0, rpm
    assert energy.signal == "energy" and 0.0 < energy.latency_s <= 5.0, energy
    assert not rpm.false_detections and not energy.false_detections
    assert res.flown_s < 40.0  # stopped once both had detected


def test_throttle_chop_and_push_are_not_detections():
    segs = (Segment("cruise", 15.0, 95.0), Segment("chop", 20.0, 80.0, 0.0), Segment("push", 20.0, 75.0, 100.0),
            Segment("cruise", 10.0, 85.0))
    res = run_case(_calm("chop", segs, 95.0, None), default_configs())
    summary = summarize([res], "energy")
    assert res.failure_s is None and abs(res.flown_s - 65.0) < 0.1
    assert summary["false_detections_normal"] == 0 and summary["on_message_errors"] == 0


def test_cruise_above_the_measured_glides_raises_no_error():
    # 112 KCAS is above c182_jsbsim's fastest measured glide (110 kt): the monitor must not raise
    res = run_case(_calm("fast", (Segment("cruise", 15.0, 112.0),), 112.0, None),
                   default_configs())
    assert all(o.errors == 0 for o in res.outcomes.values()), {k: o.first_error for k, o in res.outcomes.items()}
    assert all(not o.false_detections for o in res.outcomes.values())
