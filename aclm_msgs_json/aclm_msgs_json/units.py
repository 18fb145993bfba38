"""The one set of unit conversion factors of all three ACLM packages.

It lives in ``aclm_msgs_json`` because that is the package both ``aclm_airspace`` and
``aclm_planner`` already depend on (the message edge converts SI <-> feet / knots with the
same factors the libraries compute with). The values are those of the reference code
(``lib/geo/include/conversions.h``), kept exactly so regression values match it to the
printed digits: 1 kt = 0.514444 m/s (not 1852/3600), 1 ft = 0.3048 m, 1 NM = 1852 m.

>>> round(NM_TO_FT, 4)
6076.1155
>>> round(100.0 * KT_TO_MS, 4)
51.4444
"""
from __future__ import annotations

__all__ = ["FT_TO_M", "M_TO_FT", "NM_TO_M", "NM_TO_FT", "KT_TO_MS", "MS_TO_KT", "KT_TO_FT_S", "SI_KT_TO_FT_S",
           "EARTH_MEAN_RADIUS_M"]

FT_TO_M = 0.3048  #: feet -> metres
M_TO_FT = 1.0 / FT_TO_M  #: metres -> feet
NM_TO_M = 1852.0  #: nautical miles -> metres
NM_TO_FT = NM_TO_M / FT_TO_M  #: nautical miles -> feet (6076.1155)
KT_TO_MS = 0.514444  #: knots -> m/s (reference value, not 1852/3600)
MS_TO_KT = 1.0 / KT_TO_MS  #: m/s -> knots
KT_TO_FT_S = KT_TO_MS / FT_TO_M  #: knots -> ft/s
#: knots -> ft/s with the SI knot (1852/3600 m/s), the one place the reference value is not used:
#: the time along a planned path (search, risk, validator). Switching it to ``KT_TO_FT_S`` moves
#: every sigma by ~1e-6 relative, so it stays until a change that may move plans adopts it.
SI_KT_TO_FT_S = NM_TO_M / 3600.0 / FT_TO_M
#: mean radius of the WGS84 ellipsoid (IUGG R1), metres: for spherical distances that are bounds or
#: short-range approximations, never for navigation
EARTH_MEAN_RADIUS_M = 6371008.8
