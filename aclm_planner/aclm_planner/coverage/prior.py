"""The onboard link: a route's coverage table as a site prior for the live planner.

``CoveragePrior.load(path)`` reads an ``aclm-coverage`` table (Parquet); ``nearest(lat_deg,
lon_deg, alt_ft)`` returns the :class:`SitePrior` of the nearest **reachable** sample: its
runway end label (``"KHEF 34R"``), its sample index and its distance. Distance: the 3-D
distance in the scenario-free local tangent approximation (east/north metres from the
latitude/longitude difference at the state's latitude, altitude difference in metres),
good to well under 1 % over the few NM that separate route samples. A prior farther than
``max_distance_nm`` (default 5 NM) is not offered: the aircraft is off the route.

The prior only orders the planner's site tries (``Planner.plan(..., site_prior=label)``):
the live plan is still ranked, planned and validated from the live state.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from aclm_msgs_json.error_codes import AclmError, PlanErrorCode

__all__ = ["CoveragePrior", "SitePrior", "PriorError"]

M_PER_DEG_LAT = 111_320.0
M_PER_NM = 1852.0
FT_TO_M = 0.3048
REQUIRED = ("lat_deg", "lon_deg", "alt_ft", "reachable", "site_label", "sample")


class PriorError(AclmError):
    """The coverage table cannot serve as a prior (missing, unreadable, wrong columns, no reachable sample)."""

    error_code = PlanErrorCode.INVALID_MESSAGE


@dataclass(frozen=True)
class SitePrior:
    """The precomputed site of the nearest reachable sample."""

    site_label: str
    sample: int
    distance_nm: float


class CoveragePrior:
    """Reachable samples of a coverage table: positions (arrays (N,)) and their chosen site labels."""

    def __init__(self, lat_deg: np.ndarray, lon_deg: np.ndarray, alt_ft: np.ndarray, site_label: list[str],
                 sample: np.ndarray, source: str = "", max_distance_nm: float = 5.0) -> None:
        if len(lat_deg) == 0:
            raise PriorError(f"coverage table {source}: no reachable sample to take a site from")
        self.lat_deg, self.lon_deg, self.alt_ft = (np.asarray(a, float) for a in (lat_deg, lon_deg, alt_ft))
        self.site_label, self.sample = list(site_label), np.asarray(sample, int)
        self.source, self.max_distance_nm = source, float(max_distance_nm)

    @classmethod
    def load(cls, path: str | Path, max_distance_nm: float = 5.0) -> "CoveragePrior":
        import pyarrow.parquet as pq

        try:
            table = pq.read_table(path)
        except (OSError, ValueError) as exc:
            raise PriorError(f"cannot read coverage table {path}: {exc}") from None
        missing = [c for c in REQUIRED if c not in table.column_names]
        if missing:
            raise PriorError(f"coverage table {path} lacks columns {missing} (written by aclm-coverage route?)")
        cols = {c: table.column(c).to_numpy(zero_copy_only=False) for c in REQUIRED}
        ok = cols["reachable"].astype(bool)
        return cls(cols["lat_deg"][ok], cols["lon_deg"][ok], cols["alt_ft"][ok],
                   [str(s) for s in cols["site_label"][ok]], cols["sample"][ok], str(path), max_distance_nm)

    def __len__(self) -> int:
        return len(self.lat_deg)

    def nearest(self, lat_deg: float, lon_deg: float, alt_ft: float) -> SitePrior | None:
        """The nearest reachable sample's site, or None beyond ``max_distance_nm``."""
        north = (self.lat_deg - lat_deg) * M_PER_DEG_LAT
        east = (self.lon_deg - lon_deg) * M_PER_DEG_LAT * math.cos(math.radians(lat_deg))
        up = (self.alt_ft - alt_ft) * FT_TO_M
        d = np.sqrt(north * north + east * east + up * up)
        k = int(np.argmin(d))
        dist_nm = float(d[k]) / M_PER_NM
        if dist_nm > self.max_distance_nm:
            return None
        return SitePrior(self.site_label[k], int(self.sample[k]), dist_nm)
