"""The trajectory type and the ADS-B input error, shared by the readers and the density grid.

:mod:`aclm_airspace.statevectors` (state-vector readers and filters) and
:mod:`aclm_airspace.density` (kappa) both import this module and it imports neither.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aclm_msgs_json.error_codes import AclmError, PlanErrorCode

__all__ = ["Flight", "AdsbError"]


class AdsbError(AclmError):
    """Empty or corrupt ADS-B input; the message names the file and the record (line)."""

    error_code = PlanErrorCode.SCENARIO_NOT_LOADED


@dataclass
class Flight:
    """One trajectory: ``lat_deg, lon_deg, alt_ft`` arrays (N,) in time order."""

    flight_id: str
    lat_deg: np.ndarray
    lon_deg: np.ndarray
    alt_ft: np.ndarray
