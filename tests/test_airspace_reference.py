"""Reference data (../shared/ggs_aclm): traffic grid checks, polyhedra, census, nofly.bin cross-check."""
from __future__ import annotations

import numpy as np
import pytest

from aclm_airspace.frames import LocalFrame
from aclm_airspace.polyhedra import PolyhedronSet
from aclm_airspace.population import read_block_groups
from aclm_airspace.reference import (
    NOFLY_SHAPE,
    TRAFFIC_SHAPE,
    emulate_nofly_layer0,
    read_ggs_heatmap,
    read_ggs_polyhedra,
)

pytestmark = pytest.mark.reference
FRAME = LocalFrame(38.851345, -77.040195)


def test_traffic_grid__837_nonzero_mean_00143_and_check_values(reference_dir):
    g = read_ggs_heatmap(reference_dir / "traffic_density_grid.bin", reference_dir / "traffic_density.bin",
                         TRAFFIC_SHAPE, True, "traffic")
    assert g.values.shape == (30, 30, 10)
    assert np.count_nonzero(g.values) == 837 and g.mean() == pytest.approx(0.0143240, abs=1e-6)
    assert g.values[14, 15, 0] == 1.0 and g.values[15, 14, 0] == pytest.approx(0.370260, abs=1e-6)
    assert g.values[11, 15, 1] == pytest.approx(0.828072, abs=1e-6)
    # cell centre lookups return the containing cell
    lat = g.lat0_deg + 15.5 * g.dlat_deg
    lon = g.lon0_deg + 14.5 * g.dlon_deg
    assert g.lookup(lat, lon, 9500.0) == pytest.approx(0.000397, abs=1e-6)
    assert g.lookup(lat, lon, 10001.0) == 0.0


def test_polyhedra__counts_groups_and_right_prisms(reference_dir):
    heli = read_ggs_polyhedra(reference_dir / "kdca_heli.dat")
    nofly = read_ggs_polyhedra(reference_dir / "prohibited.dat")
    assert len(heli) == 100 and len(nofly) == 6
    assert sorted({p.group for p in heli}) == [f"HeliC{i}" for i in range(1, 9)]
    assert {p.ceiling_ft for p in nofly} == {10000.0} and {p.floor_ft for p in nofly} == {0.0}
    hs = PolyhedronSet(heli, FRAME)  # all footprints convex
    assert {p.floor_ft for p in heli if p.group == "HeliC6"} == {0.0, 1400.0}
    # a segment's own centroid is inside (the reference code never detects this, docs/ALGORITHM.md 5.3)
    p = heli[0]
    la, lo, al = p.lat_deg.mean(), p.lon_deg.mean(), 0.5 * (p.floor_ft + p.ceiling_ft)
    assert hs.contains(la, lo, al) and hs.xi(la, lo, al) == 1.0


def test_census__3730_groups_after_removing_571_dc_duplicates(reference_dir):
    bg = read_block_groups(reference_dir / "dcarea_all_census.dbf")
    assert len(bg.geoid) == 3730 and bg.duplicates_removed == 571
    assert bg.population.sum() == 5_935_420


def test_nofly__cross_check_with_nofly_bin_at_0ft(reference_dir):
    ref = read_ggs_heatmap(reference_dir / "nofly_grid.bin", reference_dir / "nofly.bin", NOFLY_SHAPE, False, "nf")
    layer0 = ref.values[:, :, 0]
    assert np.count_nonzero(layer0) == 516 and not ref.values[:, :, 1].any()
    i0, i1, j0, j1 = 55, 200, 80, 150  # window around every non-zero node
    assert np.count_nonzero(layer0[i0:i1, j0:j1]) == 516
    lat = np.linspace(38.6, 39.0361, 250)[i0:i1]  # double-precision nodes (README 5)
    lon = np.linspace(-77.2422, -76.8319, 250)[j0:j1]
    win = layer0[i0:i1, j0:j1]
    # 1. our emulation of the reference's pseudo-ECEF cost reproduces nofly.bin to < 0.02
    em = emulate_nofly_layer0(reference_dir / "prohibited.dat", lat, lon)
    assert np.abs(em - win).max() < 0.02 and np.count_nonzero(em) == 516
    # 2. where the reference is right (inside a footprint -> 1), the exact metric model agrees
    pset = PolyhedronSet(read_ggs_polyhedra(reference_dir / "prohibited.dat"), FRAME)
    la, lo = np.meshgrid(lat, lon, indexing="ij")
    ours = pset.xi(la, lo, np.zeros_like(la))
    inside = pset.contains(la, lo, np.zeros_like(la))
    assert np.all(win[inside] == 1.0)
    assert np.all(ours[win == 1.0] > 0.9)  # the 10 extra reference 1s sit on footprint edges (tolerance)
    # 3. outside, the pseudo-ECEF frame shrinks north-south distances (x0.63), so the reference buffer is wider
    assert np.count_nonzero(ours) < np.count_nonzero(win)


def test_ggs_reference_scenario__builds_and_caches(reference_dir, tmp_path, monkeypatch):
    from aclm_airspace.scenario import load_scenario

    monkeypatch.setenv("ACLM_CACHE_DIR", str(tmp_path))
    monkeypatch.setenv("ACLM_REFERENCE_DIR", str(reference_dir))
    scn = load_scenario("ggs-reference")
    assert np.count_nonzero(scn.traffic.values) == 837 and len(scn.corridors) == 100 and len(scn.nofly) == 6
    assert {p for _, p, _ in scn.layer_provenance()} == {"reference"}
    assert scn.corridor_xi.meta["interp_bound"] < 0.4
    assert scn.population.meta["duplicates_removed"] == 571
    again = load_scenario("ggs-reference")
    assert not scn.meta["cache_hit"] and again.meta["cache_hit"] and list(tmp_path.glob("ggs-reference-*.npz"))
