"""Unit conversions and physical constants used by the glide and site libraries.

The reference code's constants (``lib/geo/include/conversions.h``) are kept exactly, so
regression values computed here match the reference to the printed digits:
1 kt = 0.514444 m/s, 1 ft = 0.3048 m, 1 NM = 1852 m (= 6076.1155 ft).
"""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "KT_TO_MS", "FT_TO_M", "NM_TO_M", "NM_TO_FT", "G0_MS2", "RHO0_KG_M3",
    "isa_density_kg_m3", "wrap360", "wrap180",
]

KT_TO_MS = 0.514444  #: knots -> m/s (reference value, not 1852/3600)
FT_TO_M = 0.3048  #: feet -> metres
NM_TO_M = 1852.0  #: nautical miles -> metres
NM_TO_FT = NM_TO_M / FT_TO_M  #: nautical miles -> feet (6076.1155)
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
