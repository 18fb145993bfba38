#!/usr/bin/env python3
"""Measure what the jsbsim c182's running engine shows: engine speed and specific excess power.

For each airspeed (KCAS) and throttle, flies 60 s of steady wings-level flight at 6000 ft ISA with
no wind, the pitch loop holding the airspeed, and prints the engine speed and the energy-height rate
over the last 20 s. The excess power of a throttle is its rate minus the rate at throttle 0 (idle),
the numbers behind ``aclm_planner/data/engines/c182_jsbsim.yaml``. Then the engine speed over the
envelope (2000-9000 ft, 60-110 KCAS, full-rich and best-power mixture): the lowest speed a running
engine turns at each throttle, the profile's ``rpm_table``. Last, fails the engine in cruise and
prints how fast the propeller slows. Usage: ``python scripts/measure_engine_profile.py``.
"""
from __future__ import annotations

from aclm_planner.bench.flight_phases import best_power_mixture, start_engine
from aclm_planner.sim.autopilot import Autopilot
from aclm_planner.sim.fdm import C182Fdm
from aclm_planner.units import G0_MS2, KT_TO_MS

THROTTLES = (0.0, 0.1, 0.3, 0.6, 1.0)
SPEEDS_KCAS = (70.0, 80.0, 100.0)
STEPS_PER_S = 120


def energy_height_m(fdm: C182Fdm) -> float:
    st = fdm.state()
    return st.alt_ft * 0.3048 + (st.tas_kt * KT_TO_MS) ** 2 / (2.0 * G0_MS2)


def steady(throttle: float, kcas: float) -> tuple[float, float]:
    """(engine rpm, energy-height rate m/s) after 60 s at ``throttle`` holding ``kcas``."""
    fdm = C182Fdm(38.9, -77.0, 6000.0, 90.0, kcas)
    ap = Autopilot.default()
    ap.pitch.theta_ff_rad = 0.0
    fdm.set_throttle(throttle)
    marks = []
    for i in range(60 * STEPS_PER_S):
        fdm.set_controls(*ap.surfaces(fdm, kcas, 0.0))
        fdm.run()
        if i == 40 * STEPS_PER_S or i == 60 * STEPS_PER_S - 1:
            marks.append((fdm.state().t_s, energy_height_m(fdm)))
    (t0, e0), (t1, e1) = marks
    return fdm["propulsion/engine/engine-rpm"], (e1 - e0) / (t1 - t0)


def steady_rpm(throttle: float, kcas: float, alt_ft: float, mixture: float) -> float:
    """Engine speed (rev/min) after 40 s at ``throttle``, ``mixture``, holding ``kcas`` from ``alt_ft``."""
    fdm = C182Fdm(38.9, -77.0, alt_ft, 90.0, kcas)
    start_engine(fdm)
    ap = Autopilot.default()
    ap.pitch.theta_ff_rad = 0.0
    fdm.set_throttle(throttle)
    for _ in range(40 * STEPS_PER_S):
        fdm.fdm["fcs/mixture-cmd-norm"] = mixture
        fdm.set_controls(*ap.surfaces(fdm, kcas, 0.0))
        fdm.run()
    return fdm["propulsion/engine/engine-rpm"]


def rpm_table() -> None:
    """The lowest running engine speed at each throttle over the envelope."""
    lowest = {thr: float("inf") for thr in THROTTLES}
    for alt_ft in (2000.0, 6000.0, 9000.0):
        for kcas in (60.0, 70.0, 80.0, 100.0, 110.0):
            for mixture in (1.0, best_power_mixture(alt_ft)):
                for thr in THROTTLES:
                    rpm = steady_rpm(thr, kcas, alt_ft, mixture)
                    lowest[thr] = min(lowest[thr], rpm)
                    print(f"  {alt_ft:5.0f} ft {kcas:4.0f} KCAS mixture {mixture:.2f} throttle {thr * 100:4.0f} %: "
                          f"{rpm:6.0f} rpm", flush=True)
    print("lowest running engine speed by throttle: " +
          ", ".join(f"{thr * 100:.0f} %: {rpm:.0f} rpm" for thr, rpm in lowest.items()), flush=True)


def main() -> None:
    for kcas in SPEEDS_KCAS:
        idle_rate = None
        for thr in THROTTLES:
            rpm, rate = steady(thr, kcas)
            idle_rate = rate if idle_rate is None else idle_rate
            print(f"{kcas:5.0f} KCAS throttle {thr * 100:5.0f} %: {rpm:6.0f} rpm, energy rate {rate:+6.2f} m/s, "
                  f"excess over idle {rate - idle_rate:+6.2f} m/s", flush=True)
    rpm_table()
    fdm = C182Fdm(38.9, -77.0, 6000.0, 90.0, 100.0)
    ap = Autopilot.default()
    ap.pitch.theta_ff_rad = 0.0
    fdm.set_throttle(0.6)
    for i in range(40 * STEPS_PER_S):
        if i == 30 * STEPS_PER_S:
            fdm.fail_engine()
            print("engine failed at t = 30.0 s")
        fdm.set_controls(*ap.surfaces(fdm, 100.0, 0.0))
        fdm.run()
        if i >= 30 * STEPS_PER_S and i % (STEPS_PER_S // 2) == 0:
            print(f"  t = {fdm.state().t_s:5.1f} s: {fdm['propulsion/engine/engine-rpm']:6.0f} rpm")


if __name__ == "__main__":
    main()
