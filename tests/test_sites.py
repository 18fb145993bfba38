"""Runway-end database: OurAirports filters and repairs, the reference importer."""
from __future__ import annotations

import gzip
import math

import numpy as np
import pytest

from aclm_airspace.cost import Region
from aclm_planner.sites.runways import (
    DEFAULT_DC_REGION,
    SiteDataError,
    SiteDataWarning,
    designator_from_heading,
    is_hard_surface,
    load_ourairports_runway_ends,
    load_reference_runway_ends,
    load_runway_ends,
    ourairports_data_dir,
)


@pytest.fixture(scope="module")
def dc_ends():
    with pytest.warns(SiteDataWarning, match="VKX 06/24"):
        return load_ourairports_runway_ends(DEFAULT_DC_REGION)


def test_ourairports__dc_box_has_the_paper_airports(dc_ends):
    labels = {e.label for e in dc_ends}
    assert {"KDCA 33", "KDCA 01", "KADW 01L", "KADW 19R", "KDAA 14", "KCGS 15", "W00 36"} <= labels
    dca33 = next(e for e in dc_ends if e.label == "KDCA 33")
    assert dca33.commercial and not dca33.military
    assert dca33.heading_deg == pytest.approx(322.7) and dca33.length_ft == 5204 and dca33.width_ft == 150
    assert all(e.military for e in dc_ends if e.airport_ident in ("KADW", "KDAA", "KNYG"))
    assert not any(e.military for e in dc_ends if e.airport_ident == "KFME")  # keywords hold an old Army name
    for e in dc_ends:
        assert DEFAULT_DC_REGION.lat_min_deg <= e.lat_deg <= DEFAULT_DC_REGION.lat_max_deg
        assert e.length_ft >= 1500 and e.width_ft >= 30 and is_hard_surface(e.surface)
        assert all(math.isfinite(v) for v in (e.lat_deg, e.lon_deg, e.elevation_ft, e.heading_deg))


def test_ourairports__both_ends_face_each_other(dc_ends):
    by_runway = {}
    for e in dc_ends:
        by_runway.setdefault((e.airport_ident, round(e.length_ft)), []).append(e)
    pairs = [v for v in by_runway.values() if len(v) == 2]
    assert pairs
    for a, b in pairs:
        assert abs((a.heading_deg - b.heading_deg) % 360 - 180) < 2.0


def test_ourairports__duplicate_renamed_runway_dropped(dc_ends):
    iad = [e.runway_ident for e in dc_ends if e.airport_ident == "KIAD"]
    assert "01C" in iad and "01L" not in iad


@pytest.mark.parametrize("surface, hard", [("ASP", True), ("ASPH-G", True), ("ASPH/ CONC", True), ("PEM", True),
                                           ("TURF", False), ("ASPH-TURF", False), ("ASPH-P", False), ("", False),
                                           ("GRVL", False), ("concrete", True)])
def test_is_hard_surface(surface, hard):
    assert is_hard_surface(surface) is hard


def _fake_data(tmp_path, runway_line: str):
    src = ourairports_data_dir()
    for name, keep in (("airports.csv.gz", '"KDCA"'), ("runways.csv.gz", None)):
        with gzip.open(src / name, "rt") as handle:
            header = handle.readline()
            rows = [line for line in handle if keep and keep in line] if keep else [runway_line + "\n"]
        with gzip.open(tmp_path / name, "wt") as handle:
            handle.write(header + "".join(rows))
    return tmp_path


def test_ourairports__missing_end_rebuilt_from_other_end(tmp_path):
    line = ('1,3483,"KDCA",5204,150,"ASP",1,0,"15",38.861698150634766,-77.0438003540039,15,142.7,,'
            '"33",,,11,,')
    ends = load_ourairports_runway_ends(DEFAULT_DC_REGION, data_dir=_fake_data(tmp_path, line))
    rebuilt = next(e for e in ends if e.runway_ident == "33")
    assert rebuilt.lat_deg == pytest.approx(38.8503, abs=2e-4)  # published threshold 38.85030
    assert rebuilt.heading_deg == pytest.approx(322.7)


@pytest.mark.parametrize("line, match", [
    ('1,3483,"KDCA",5204,150,"ASP",1,0,"15",,,15,142.7,,"33",,,11,,', "either end"),
    ('1,3483,"KDCA",5204,150,"ASP",1,0,"15",38.86,-77.04,15,,,"33",,,11,,', "lacks a heading"),
    ('1,3483,"KDCA",5204,150,"ASP",1,0,"15",95.0,-77.04,15,142.7,,"33",,,11,,', "either end"),
])
def test_ourairports__unrepairable_record_dropped_with_warning(tmp_path, line, match):
    with pytest.warns(SiteDataWarning, match=match):
        ends = load_ourairports_runway_ends(DEFAULT_DC_REGION, data_dir=_fake_data(tmp_path, line))
    assert ends == []
    with pytest.raises(SiteDataError, match="no usable runway end"):
        load_runway_ends("ourairports", DEFAULT_DC_REGION, data_dir=tmp_path)


def test_ourairports__overrides_and_limits():
    box = Region(38.8, 38.9, -77.1, -77.0)
    ends = load_ourairports_runway_ends(box, military_overrides={"KDCA": True}, commercial_overrides={"KDCA": False})
    assert ends and all(e.military and not e.commercial for e in ends)
    assert load_ourairports_runway_ends(box, min_length_ft=8000) == []


def test_designator_from_heading():
    assert designator_from_heading(228.0) == "24" and designator_from_heading(48.0) == "06"
    assert designator_from_heading(355.0) == "01" and designator_from_heading(355.0, 0.0) == "36"


EXPECTED_REFERENCE = ["KDCA 01", "KDCA 19", "KDCA 15", "KDCA 33", "KDCA 04", "KDCA 22", "KDAA 14", "KDAA 32",
                      "KCGS 15", "KCGS 33", "W00 18", "W00 36", "VKX 06", "VKX 24", "KADW 01R", "KADW 19L",
                      "KADW 01L", "KADW 19R"]


@pytest.mark.reference
def test_reference_sites__eighteen_ends_with_published_designators(reference_dir):
    ends = load_reference_runway_ends(reference_dir / "landing_sites.bin")
    assert [e.label for e in ends] == EXPECTED_REFERENCE
    dca33 = ends[3]
    assert (dca33.lat_deg, dca33.lon_deg) == pytest.approx((38.8498333, -77.0321667), abs=1e-6)
    assert dca33.heading_deg == 323 and dca33.elevation_ft == pytest.approx(10.3) and dca33.commercial
    assert ends[12].airport_name == "Potomac Airfield" and ends[12].reference_ident == 5
    assert all(e.military for e in ends if e.reference_ident in (2, 6))


@pytest.mark.reference
def test_reference_sites__corrupt_record_dropped(reference_dir, tmp_path):
    records = np.fromfile(reference_dir / "landing_sites.bin", dtype="<f8").reshape(-1, 9)
    records[0, 1] = np.nan
    records.astype("<f8").tofile(tmp_path / "bad.bin")
    with pytest.warns(SiteDataWarning, match="record 0"):
        ends = load_runway_ends(tmp_path / "bad.bin")
    assert len(ends) == 17
    (tmp_path / "short.bin").write_bytes(b"\0" * 70)
    with pytest.raises(SiteDataError, match="72-byte"):
        load_reference_runway_ends(tmp_path / "short.bin")
