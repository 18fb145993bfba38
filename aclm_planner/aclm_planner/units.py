"""Physical constants and angle wrapping of the planner, and the unit conversion factors.

The conversion factors are defined once for all three packages in
:mod:`aclm_msgs_json.units` (the reference code's values: 1 kt = 0.514444 m/s,
1 ft = 0.3048 m, 1 NM = 1852 m = 6076.1155 ft) and re-exported here, so a planner module
imports every unit it needs from ``aclm_planner.units``.
"""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from aclm_msgs_json.units import FT_TO_M, KT_TO_FT_S, KT_TO_MS, M_TO_FT, MS_TO_KT, NM_TO_FT, NM_TO_M, SI_KT_TO_FT_S

__all__ = [
    "KT_TO_MS", "MS_TO_KT", "KT_TO_FT_S", "SI_KT_TO_FT_S", "FT_TO_M", "M_TO_FT", "NM_TO_M", "NM_TO_FT",
    "G0_MS2", "RHO0_KG_M3",
    "isa_density_kg_m3", "wrap360", "wrap180",
]

G0_MS2 = 9.80665  #: standard gravity, m/s^2
RHO0_KG_M3 = 1.225  #: ISA sea-level density, kg/m^3


def isa_density_kg_m3(altitude_ft: float) -> float:
    """ISA troposphere density (kg/m^3) at a pressure/density altitude in feet (valid < 36 089 ft)."""
    h_m = float(altitude_ft) * FT_TO_M
    if not -2000.0 <= h_m <= 11000.0:
        raise ValueError(f"ISA troposphere model valid for -6500..36000 ft, got {altitude_ft} ft")
    theta = 1.0 - 2.25577e-5 * h_m
    return RHO0_KG_M3 * theta ** 4.25588


def wrap360(angle_deg: ArrayLike) -> np.ndarray:
    """Wrap angles (deg) to [0, 360)."""
    wrapped = np.mod(np.asarray(angle_deg, dtype=float), 360.0)
    return np.where(wrapped >= 360.0, 0.0, wrapped)  # np.mod(-1e-17, 360) rounds to 360


def wrap180(angle_deg: ArrayLike) -> np.ndarray:
    """Wrap angles (deg) to [-180, 180)."""
    return np.mod(np.asarray(angle_deg, dtype=float) + 180.0, 360.0) - 180.0
