"""Convex prisms: exact inside test and distance vs brute force (dense face sampling), xi, bad input."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aclm_airspace.frames import LocalFrame
from aclm_airspace.polyhedra import PolyhedronError, PolyhedronSet, Prism, prism_from_hexahedron
from aclm_msgs_json.units import FT_TO_M

FRAME = LocalFrame(38.85, -77.04)


def _random_prism(rng: np.random.Generator, size_m: float = 2000.0) -> tuple[Prism, np.ndarray]:
    """Convex footprint: sorted angles on a random ellipse (metres), then to lat/lon."""
    k = int(rng.integers(3, 9))
    ang = np.sort(rng.uniform(0, 2 * np.pi - 0.35, k))
    ang += np.linspace(0, 0.3, k)  # keep angles distinct
    a, b, rot = rng.uniform(50, size_m), rng.uniform(50, size_m), rng.uniform(0, np.pi)
    cx, cy = rng.uniform(-5000, 5000, 2)
    x = a * np.cos(ang)
    y = b * np.sin(ang)
    xr = cx + x * np.cos(rot) - y * np.sin(rot)
    yr = cy + x * np.sin(rot) + y * np.cos(rot)
    lat, lon = FRAME.to_geodetic(xr, yr)
    floor = float(rng.uniform(0, 3000))
    ceil = floor + float(rng.uniform(50, 1.5 * size_m))
    return Prism("rand", lat, lon, floor, ceil), np.column_stack([xr, yr])


def _brute_distance(ring: np.ndarray, z0: float, z1: float, pts: np.ndarray, h: float = 5.0) -> np.ndarray:
    """Min distance to a dense sampling (spacing <= h m) of all faces of the prism."""
    samples = []
    zs = np.linspace(z0, z1, max(2, int(np.ceil((z1 - z0) / h)) + 1))
    lo, hi = ring.min(axis=0), ring.max(axis=0)
    gx, gy = np.meshgrid(np.arange(lo[0], hi[0] + h, h), np.arange(lo[1], hi[1] + h, h))
    gx, gy = gx.ravel(), gy.ravel()
    inside = _brute_inside_2d(ring, gx, gy)
    for z in (z0, z1):  # floor and ceiling
        samples.append(np.column_stack([gx[inside], gy[inside], np.full(inside.sum(), z)]))
    for a, b in zip(ring, np.roll(ring, -1, axis=0)):  # walls
        n = max(2, int(np.ceil(np.hypot(*(b - a)) / h)) + 1)
        t = np.linspace(0, 1, n)
        ex, ey = a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])
        tx, tz = np.meshgrid(np.arange(n), zs)
        samples.append(np.column_stack([ex[tx.ravel()], ey[tx.ravel()], tz.ravel()]))
    s = np.concatenate(samples)
    out = np.empty(len(pts))
    for i, p in enumerate(pts):
        out[i] = np.sqrt(np.min(np.sum((s - p) ** 2, axis=1)))
    return out


def _brute_inside_2d(ring: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Independent test: triangle fan areas around the point sum to the polygon area."""
    a = ring
    b = np.roll(ring, -1, axis=0)
    area = 0.5 * abs(np.sum(a[:, 0] * b[:, 1] - b[:, 0] * a[:, 1]))
    tri = 0.5 * np.abs((a[None, :, 0] - x[:, None]) * (b[None, :, 1] - y[:, None])
                       - (b[None, :, 0] - x[:, None]) * (a[None, :, 1] - y[:, None])).sum(axis=1)
    return tri <= area * (1 + 1e-9) + 1e-6


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_prism_contains__agrees_with_brute_force(seed):
    rng = np.random.default_rng(seed)
    prism, ring = _random_prism(rng)
    pset = PolyhedronSet([prism], FRAME)
    lo, hi = ring.min(axis=0) - 300, ring.max(axis=0) + 300
    x = rng.uniform(lo[0], hi[0], 100)
    y = rng.uniform(lo[1], hi[1], 100)
    z_ft = rng.uniform(prism.floor_ft - 300, prism.ceiling_ft + 300, 100)
    lat, lon = FRAME.to_geodetic(x, y)
    got = pset.contains(lat, lon, z_ft)
    expect = _brute_inside_2d(ring, x, y) & (z_ft >= prism.floor_ft) & (z_ft <= prism.ceiling_ft)
    # the lat/lon round trip moves points by < 1e-6 m; ignore points that close to a face
    d = pset.distance_m(lat, lon, z_ft)
    near = np.abs(_signed_margin(ring, x, y, z_ft * FT_TO_M, prism)) < 1e-3
    assert np.array_equal(got[~near], expect[~near])
    assert np.all(d[got] == 0.0)


def _signed_margin(ring, x, y, z, prism):
    a = ring
    b = np.roll(ring, -1, axis=0)
    ab = b - a
    cross = (ab[None, :, 0] * (y[:, None] - a[None, :, 1]) - ab[None, :, 1] * (x[:, None] - a[None, :, 0]))
    cross /= np.hypot(ab[:, 0], ab[:, 1])[None, :]
    sgn = 1.0 if np.sum(a[:, 0] * b[:, 1] - b[:, 0] * a[:, 1]) > 0 else -1.0
    m = np.min(sgn * cross, axis=1)
    return np.minimum(m, np.minimum(z - prism.floor_ft * FT_TO_M, prism.ceiling_ft * FT_TO_M - z))


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_prism_distance__agrees_with_dense_face_sampling(seed):
    rng = np.random.default_rng(seed)
    prism, ring = _random_prism(rng, size_m=400.0)
    ring_small = ring  # metres
    pset = PolyhedronSet([prism], FRAME)
    lo, hi = ring.min(axis=0) - 800, ring.max(axis=0) + 800
    n = 25
    pts = np.column_stack([rng.uniform(lo[0], hi[0], n), rng.uniform(lo[1], hi[1], n),
                           rng.uniform(prism.floor_ft * FT_TO_M - 300, prism.ceiling_ft * FT_TO_M + 300, n)])
    lat, lon = FRAME.to_geodetic(pts[:, 0], pts[:, 1])
    d = pset.distance_m(lat, lon, pts[:, 2] / FT_TO_M)
    h = 5.0
    brute = _brute_distance(ring_small, prism.floor_ft * FT_TO_M, prism.ceiling_ft * FT_TO_M, pts, h)
    inside = d == 0.0
    # outside: exact distance <= sampled distance <= exact + sampling radius (h * sqrt(2) / 2 + grid slack)
    assert np.all(d[~inside] <= brute[~inside] + 1e-6)
    assert np.all(brute[~inside] - d[~inside] <= h * 1.5)


def test_xi__one_inside_linear_buffer_zero_beyond():
    lat, lon = FRAME.to_geodetic(np.array([0, 1000, 1000, 0.0]), np.array([0, 0, 1000, 1000.0]))
    pset = PolyhedronSet([Prism("box", lat, lon, 0.0, 1000.0)], FRAME)
    la, lo = FRAME.to_geodetic(500.0, 500.0)
    xi = pset.xi([la, la, la, la], [lo, lo, lo, lo], [500.0, 1000.0, 1250.0, 1600.0])
    assert xi == pytest.approx([1.0, 1.0, 0.5, 0.0], abs=1e-6)
    la2, lo2 = FRAME.to_geodetic(1000.0 + 0.5 * 500 * FT_TO_M, 500.0)  # 250 ft east of the east wall
    assert pset.xi(la2, lo2, 500.0) == pytest.approx(0.5, abs=1e-4)


def test_set_xi_is_max_over_members():
    def mk(x0):
        return (Prism(f"b{x0}", *FRAME.to_geodetic(np.array([x0, x0 + 100, x0 + 100, x0.__float__()]),
                                                               np.array([0, 0, 100, 100.0])), 0.0, 100.0))
    a, b = mk(0), mk(300)
    la, lo = FRAME.to_geodetic(np.linspace(-200, 600, 50), np.full(50, 50.0))
    both = PolyhedronSet([a, b], FRAME).xi(la, lo, 50.0)
    sep = np.maximum(PolyhedronSet([a], FRAME).xi(la, lo, 50.0), PolyhedronSet([b], FRAME).xi(la, lo, 50.0))
    assert np.allclose(both, sep)


@pytest.mark.parametrize("xy, match", [
    ([(0, 0), (1000, 0), (200, 200), (0, 1000)], "not convex"),
    ([(0, 0), (1000, 0)], "at least 3"),
    ([(0, 0), (1000, 0), (2000, 0)], "zero area"),
    ([(0, 0), (1000, 300), (200, -600), (600, 700), (800, -500)], "not convex|winds"),
])
def test_bad_footprint__error_names_feature(xy, match):
    x, y = np.array(xy, float).T
    lat, lon = FRAME.to_geodetic(x, y)
    with pytest.raises(PolyhedronError, match=f"feat-7.*({match})"):
        PolyhedronSet([Prism("feat-7", lat, lon, 0.0, 100.0)], FRAME)


def test_floor_above_ceiling__error_names_feature():
    lat, lon = FRAME.to_geodetic(np.array([0, 100, 0.0]), np.array([0, 0, 100.0]))
    with pytest.raises(PolyhedronError, match="P-99.*floor"):
        PolyhedronSet([Prism("P-99", lat, lon, 500.0, 100.0)], FRAME)


def test_nan_query__raises():
    lat, lon = FRAME.to_geodetic(np.array([0, 100, 0.0]), np.array([0, 0, 100.0]))
    pset = PolyhedronSet([Prism("t", lat, lon, 0.0, 100.0)], FRAME)
    with pytest.raises(ValueError, match="NaN"):
        pset.xi([np.nan], [0.0], [0.0])


def test_hexahedron__right_prism_converted_and_sheared_rejected():
    lat = np.array([38.80, 38.80, 38.81, 38.81])
    lon = np.array([-77.00, -76.99, -76.99, -77.00])
    def wall(a, b):
        return (np.array([lat[a], lat[a], lat[b], lat[b]]), np.array([lon[a], lon[a], lon[b], lon[b]]),
                             np.array([0, 800, 800, 0.0]))
    faces = {"w1": wall(0, 1), "w2": wall(2, 3), "s1": wall(1, 2), "s2": wall(3, 0),
             "u": (lat[[1, 0, 3, 2]], lon[[1, 0, 3, 2]], np.full(4, 800.0)),
             "l": (lat[[0, 2, 1, 3]], lon[[0, 2, 1, 3]], np.zeros(4))}
    pr = prism_from_hexahedron(faces, "HeliX seg 1")
    assert (pr.floor_ft, pr.ceiling_ft) == (0.0, 800.0)
    PolyhedronSet([pr], FRAME)  # convex after ordering
    bad = dict(faces)
    bad["s1"] = (faces["s1"][0] + np.array([0, 1e-3, 0, 0]), faces["s1"][1], faces["s1"][2])
    with pytest.raises(PolyhedronError, match="HeliX seg 1.*not vertical"):
        prism_from_hexahedron(bad, "HeliX seg 1")
