"""Kinetic energy of speed changes: the height a glider spends (or gets back) changing airspeed.

A glider that accelerates from v1 to v2 trades height for kinetic energy, (v2^2 - v1^2) / 2g,
on top of the steady glide; one that slows down gets that height back. The planner charges
this to the segment that starts with the speed change (:class:`aclm_planner.paths.PathBuilder`
with ``speed_change``), so the planned altitude profile is the one the aircraft flies: the
JSBSim study found search plans ~60 ft short after accelerating to ~100 kt at the approach fix.

Polar correction: a segment's steady descent is charged per distance at its own airspeed v2
from its start, but during the change the aircraft flies the first part of it at the speeds
between v1 and v2, whose glide angles differ. The difference over that distance is subtracted:

    dh = (v2^2 - v1^2) / 2g - integral over the change of (tan gamma_a(v2) - tan gamma_a(v)) V_h(v) dt

with gamma_a from the airframe's polar (its planning margin included), V_h = v cos(gamma_a)
(air distance stands for ground distance: the wind changes both alike to first order) and
v(t) linear in time at :data:`SPEED_CHANGE_KT_PER_S`. Units: true airspeed kt in,
feet out; positive = height spent.

>>> from aclm_planner.glide.aircraft import load_airframe
>>> af = load_airframe("c182_jsbsim")
>>> round(float(kinetic_height_ft(100.0) - kinetic_height_ft(90.0)), 1)
84.1
>>> round(speed_change_height_ft(af, 90.0, 100.0), 1)
77.1
"""
from __future__ import annotations

import numpy as np

from aclm_planner.glide.aircraft import Airframe
from aclm_planner.units import FT_TO_M, G0_MS2, KT_TO_MS

__all__ = ["SPEED_CHANGE_KT_PER_S", "kinetic_height_ft", "speed_change_height_ft"]

#: Rate at which a commanded airspeed change is assumed flown, kt/s (an assumption of the
#: correction, not a measurement; it sets only the correction: 7 ft for 90 -> 100 kt, 22 ft for 80 -> 100 kt).
SPEED_CHANGE_KT_PER_S = 1.0
_STEPS = 9  # trapezoid nodes over the change; the integrand is smooth, 9 nodes give < 0.1 ft


def kinetic_height_ft(airspeed_kt):
    """Kinetic energy per unit weight v^2 / 2g of a true airspeed (kt, scalar or array), ft."""
    v_ms = np.asarray(airspeed_kt, dtype=float) * KT_TO_MS
    return v_ms * v_ms / (2.0 * G0_MS2) / FT_TO_M


def speed_change_height_ft(airframe: Airframe, v1_kt: float, v2_kt: float) -> float:
    """Height (ft) spent changing true airspeed from ``v1_kt`` to ``v2_kt`` in a glide
    (negative = given back), polar-corrected as the module docstring says."""
    v1, v2 = float(v1_kt), float(v2_kt)
    kinetic = float(kinetic_height_ft(v2) - kinetic_height_ft(v1))
    if abs(v2 - v1) < 1e-9:
        return 0.0
    duration_s = abs(v2 - v1) / SPEED_CHANGE_KT_PER_S
    speeds = np.linspace(v1, v2, _STEPS)
    gamma = np.radians([airframe.gamma_air_deg(float(v)) for v in speeds])
    v_h_ft_s = speeds * KT_TO_MS / FT_TO_M * np.cos(gamma)
    excess = (np.tan(gamma[-1]) - np.tan(gamma)) * v_h_ft_s  # ft/s the steady charge at v2 overstates
    correction = float(np.sum(0.5 * (excess[1:] + excess[:-1]))) * duration_s / (_STEPS - 1)
    return kinetic - correction

