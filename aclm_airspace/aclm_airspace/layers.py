"""The airspace layers of a scenario in WGS84, for a map (``aclm/airspace_layers/v1``).

A map client (the ground-station page) draws what the risk model uses: the prohibited areas
and helicopter corridors as polygons with their floor and ceiling, and the traffic density
kappa as one value per lat/lon column (the densest of the column's altitude cells), so a
heat map shows where traffic is at any altitude.
"""
from __future__ import annotations

import time
from typing import Any

import numpy as np

from aclm_msgs_json import make
from aclm_msgs_json.convert import ft_to_m


def prism_outlines(prisms: Any) -> list[dict]:
    """Each prism as ``{name, floor_msl_m, ceiling_msl_m, ring: [[lat_deg, lon_deg], ...]}`` (ring not closed)."""
    return [{"name": str(p.name)[:200], "floor_msl_m": float(ft_to_m(p.floor_ft)),
             "ceiling_msl_m": float(ft_to_m(p.ceiling_ft)),
             "ring": [[float(lat), float(lon)] for lat, lon in zip(p.lat_deg, p.lon_deg)]} for p in prisms]


def traffic_columns(grid: Any, threshold: float = 0.0) -> dict:
    """Column maxima of a cell grid of kappa (values ``(nlat, nlon, nalt)``, axes = cell edges).

    Returns ``{dlat_deg, dlon_deg, threshold, cells: [[lat_deg, lon_deg, kappa], ...]}`` with the
    centre of every column whose largest kappa exceeds ``threshold`` (0..1).
    """
    column = np.asarray(grid.values, dtype=float).max(axis=2)
    i, j = np.nonzero(column > threshold)
    lat = grid.lat0_deg + (i + 0.5) * grid.dlat_deg
    lon = grid.lon0_deg + (j + 0.5) * grid.dlon_deg
    cells = [[round(float(a), 6), round(float(b), 6), round(float(min(max(k, 0.0), 1.0)), 4)]
             for a, b, k in zip(lat, lon, column[i, j])]
    return {"dlat_deg": float(grid.dlat_deg), "dlon_deg": float(grid.dlon_deg), "threshold": float(threshold),
            "cells": cells}


def map_layers(scenario: Any, traffic_threshold: float = 0.0, stamp_s: float | None = None) -> dict:
    """The ``airspace_layers`` payload of ``scenario`` (an aclm_airspace Scenario)."""
    return make("airspace_layers", stamp_s=time.time() if stamp_s is None else stamp_s,
                scenario=str(scenario.name)[:500], nofly=prism_outlines(scenario.nofly.prisms),
                corridors=prism_outlines(scenario.corridors.prisms),
                traffic=traffic_columns(scenario.traffic, traffic_threshold))
