"""Regular lat x lon x alt grids with arithmetic lookups (contract: docs/ARCHITECTURE.md).

Axes are uniform, so a lookup is a subtraction, a division and a floor; a numba kernel
in the planner replicates :meth:`RegularGrid.lookup` from the public attributes.

Two kinds:

``"cell"``
    ``values[i, j, k]`` is the value of the cell ``[lat0 + i*dlat, lat0 + (i+1)*dlat] x
    [lon0 + j*dlon, ...] x [alt0 + k*dalt, ...]``: the axes are cell **edges**. A query on
    an interior edge takes the upper cell (``floor``); a query on the last edge takes the
    last cell. (The reference C code gives the lower cell on interior ties; the two differ
    only on a set of measure zero.)
``"node"``
    ``values[i, j, k]`` sits at node ``(lat0 + i*dlat, lon0 + j*dlon, alt0 + k*dalt)`` and a
    query is interpolated **trilinearly** between the 8 surrounding nodes.

Outside value: a query outside ``[first edge/node, last edge/node]`` on any axis returns
``outside_value`` (default 0.0: no traffic, no corridor, no population known there).
An axis of length 1 with step 0 is *broadcast*: the coordinate on it is ignored (2-D
population maps use this for altitude). NaN coordinates raise ``ValueError``.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["RegularGrid", "GridKind"]

GridKind = str  # "cell" | "node"


@dataclass
class RegularGrid:
    """Uniform lat x lon x alt grid; ``values`` float32, shape (nlat, nlon, nalt).

    Attributes
    ----------
    lat0_deg, dlat_deg : first edge/node and step of the latitude axis, WGS84 deg.
    lon0_deg, dlon_deg : same for longitude, deg (east positive).
    alt0_ft, dalt_ft : same for altitude, feet MSL (``dalt_ft = 0`` with one level = any altitude).
    values : ndarray (nlat, nlon, nalt) float32.
    kind : ``"cell"`` (containing-cell value) or ``"node"`` (trilinear).
    outside_value : value returned outside the grid.
    meta : free-form description (name, units, provenance, interpolation bound...).
    """

    lat0_deg: float
    dlat_deg: float
    lon0_deg: float
    dlon_deg: float
    alt0_ft: float
    dalt_ft: float
    values: np.ndarray
    kind: GridKind = "cell"
    outside_value: float = 0.0
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.values = np.ascontiguousarray(self.values, dtype=np.float32)
        name = self.meta.get("name", "grid")
        if self.values.ndim != 3 or min(self.values.shape) < 1:
            raise ValueError(f"RegularGrid {name!r}: values must be 3-D (nlat, nlon, nalt), got {self.values.shape}")
        if self.kind not in ("cell", "node"):
            raise ValueError(f"RegularGrid {name!r}: kind must be 'cell' or 'node', got {self.kind!r}")
        for axis, step, n in (("lat", self.dlat_deg, self.nlat), ("lon", self.dlon_deg, self.nlon),
                              ("alt", self.dalt_ft, self.nalt)):
            if not np.isfinite(step) or step < 0 or (step == 0 and n != 1):
                raise ValueError(f"RegularGrid {name!r}: bad {axis} step {step} for {n} levels "
                                 "(steps must be > 0, or 0 for a broadcast axis of length 1)")
            if self.kind == "node" and n == 1 and step != 0:
                raise ValueError(f"RegularGrid {name!r}: a node axis of length 1 must have step 0 (broadcast)")
        if not np.all(np.isfinite(self.values)):
            raise ValueError(f"RegularGrid {name!r}: values contain NaN or inf")

    @property
    def nlat(self) -> int:
        return int(self.values.shape[0])

    @property
    def nlon(self) -> int:
        return int(self.values.shape[1])

    @property
    def nalt(self) -> int:
        return int(self.values.shape[2])

    def _n_intervals(self, n: int) -> int:
        return n if self.kind == "cell" else n - 1

    def axis(self, which: str) -> np.ndarray:
        """Edges (cell kind) or nodes (node kind) of axis ``'lat' | 'lon' | 'alt'``, float64."""
        x0, dx, n = {"lat": (self.lat0_deg, self.dlat_deg, self.nlat), "lon": (self.lon0_deg, self.dlon_deg, self.nlon),
                     "alt": (self.alt0_ft, self.dalt_ft, self.nalt)}[which]
        m = self._n_intervals(n) + 1 if not (dx == 0) else 1
        return x0 + dx * np.arange(m)

    @property
    def bounds(self) -> tuple[float, float, float, float, float, float]:
        """(lat_min, lat_max, lon_min, lon_max, alt_min_ft, alt_max_ft) of the covered box."""
        la, lo, al = self.axis("lat"), self.axis("lon"), self.axis("alt")
        return float(la[0]), float(la[-1]), float(lo[0]), float(lo[-1]), float(al[0]), float(al[-1])

    def _axis_u(self, x: np.ndarray, x0: float, dx: float, n: int) -> tuple[np.ndarray | None, np.ndarray | None]:
        """(fractional index u, inside mask) on one axis; (None, None) for a broadcast axis."""
        if dx == 0:
            return None, None
        u = (x - x0) * (1.0 / dx)
        return u, (u >= 0.0) & (u <= self._n_intervals(n))

    def _split(self, u: np.ndarray | None, n: int) -> tuple[np.ndarray, np.ndarray]:
        """Lower index clipped to the last interval, and the fraction in [0, 1]."""
        if u is None:
            return np.zeros(1, dtype=np.intp), np.zeros(1)
        i = np.minimum(u.astype(np.intp), max(self._n_intervals(n) - 1, 0))
        return i, u - i

    def lookup(self, lat_deg: ArrayLike, lon_deg: ArrayLike, alt_ft: ArrayLike) -> np.ndarray:
        """Grid value at points; arrays broadcast together -> float64 array of that shape.

        >>> g = RegularGrid(0.0, 1.0, 0.0, 1.0, 0.0, 100.0, np.ones((2, 2, 1)), kind="cell")
        >>> g.lookup([0.5, 5.0], [0.5, 0.5], [50.0, 50.0]).tolist()
        [1.0, 0.0]
        """
        lat, lon, alt = np.broadcast_arrays(np.asarray(lat_deg, float), np.asarray(lon_deg, float),
                                            np.asarray(alt_ft, float))
        shape = lat.shape
        lat, lon, alt = lat.ravel(), lon.ravel(), alt.ravel()
        bad = np.isnan(lat) | np.isnan(lon) | np.isnan(alt)
        if bad.any():
            first = int(np.flatnonzero(bad)[0])
            raise ValueError(f"{self.meta.get('name', 'grid')}.lookup: {int(bad.sum())} NaN coordinate(s), "
                             f"first at flat index {first}")
        axes = ((lat, self.lat0_deg, self.dlat_deg, self.nlat), (lon, self.lon0_deg, self.dlon_deg, self.nlon),
                (alt, self.alt0_ft, self.dalt_ft, self.nalt))
        us, inside = [], np.ones(lat.shape, dtype=bool)
        for x, x0, dx, n in axes:
            u, m = self._axis_u(x, x0, dx, n)
            us.append(u)
            if m is not None:
                inside &= m
        out = np.full(lat.shape, float(self.outside_value))
        sel = np.flatnonzero(inside) if not inside.all() else slice(None)
        (i, fi), (j, fj), (k, fk) = (self._split(None if u is None else u[sel], n)
                                     for u, (_, _, _, n) in zip(us, axes))
        v = self.values
        if self.kind == "cell":
            out[sel] = v[i, j, k]
        else:
            i1 = np.minimum(i + 1, self.nlat - 1)
            j1 = np.minimum(j + 1, self.nlon - 1)
            k1 = np.minimum(k + 1, self.nalt - 1)
            c00 = v[i, j, k] * (1 - fk) + v[i, j, k1] * fk
            c01 = v[i, j1, k] * (1 - fk) + v[i, j1, k1] * fk
            c10 = v[i1, j, k] * (1 - fk) + v[i1, j, k1] * fk
            c11 = v[i1, j1, k] * (1 - fk) + v[i1, j1, k1] * fk
            out[sel] = (c00 * (1 - fj) + c01 * fj) * (1 - fi) + (c10 * (1 - fj) + c11 * fj) * fi
        return out.reshape(shape)

    def nonzero_fraction(self) -> float:
        """Fraction of cells/nodes with a value > 0."""
        return float(np.count_nonzero(self.values > 0) / self.values.size)

    def mean(self) -> float:
        """Mean over all cells/nodes."""
        return float(self.values.mean(dtype=np.float64))

    def to_arrays(self, prefix: str) -> dict[str, np.ndarray]:
        """Flatten into named arrays for an .npz file (see :meth:`from_arrays`)."""
        hdr = np.array([self.lat0_deg, self.dlat_deg, self.lon0_deg, self.dlon_deg, self.alt0_ft, self.dalt_ft,
                        self.outside_value, 1.0 if self.kind == "node" else 0.0])
        return {prefix + "_hdr": hdr, prefix + "_values": self.values}

    @classmethod
    def from_arrays(cls, arrays: dict, prefix: str, meta: dict | None = None) -> RegularGrid:
        h = np.asarray(arrays[prefix + "_hdr"], dtype=float)
        return cls(float(h[0]), float(h[1]), float(h[2]), float(h[3]), float(h[4]), float(h[5]),
                   arrays[prefix + "_values"], kind="node" if h[7] > 0.5 else "cell",
                   outside_value=float(h[6]), meta=dict(meta or {}))

    @classmethod
    def from_axes(cls, lat: ArrayLike, lon: ArrayLike, alt: ArrayLike, values: ArrayLike, kind: GridKind,
                  outside_value: float = 0.0, meta: dict | None = None, rtol: float = 1e-3) -> RegularGrid:
        """Build from explicit axis arrays (edges or nodes), checking they are uniform within ``rtol`` of a step."""
        meta = dict(meta or {})
        steps = []
        for name, ax in (("lat", lat), ("lon", lon), ("alt", alt)):
            a = np.asarray(ax, dtype=float)
            if a.size == 1:
                steps.append((float(a[0]), 0.0))
                continue
            d = (a[-1] - a[0]) / (a.size - 1)
            if d <= 0 or np.max(np.abs(np.diff(a) - d)) > rtol * d:
                raise ValueError(f"{meta.get('name', 'grid')}: {name} axis is not uniform (step {d})")
            steps.append((float(a[0]), float(d)))
        return cls(steps[0][0], steps[0][1], steps[1][0], steps[1][1], steps[2][0], steps[2][1],
                   np.asarray(values), kind=kind, outside_value=outside_value, meta=meta)
