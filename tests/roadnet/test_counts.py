"""The three real RNDFs parse with the counts of /work/shared/data/README.md."""

from __future__ import annotations

import pytest

from modules.roadnet import load_mdf, load_rndf
from modules.roadnet.mdf_parser import check_mdf_against
from tests.conftest import DATA

RNDF = DATA / "rndf"

EXPECTED = {  # segments, zones, lanes, exits, checkpoints, stops, spots (README table)
    "darpa_sample_rndf_rev1.5": (13, 1, 21, 49, 17, 21, 6),
    "swri_site_visit": (3, 0, 6, 14, 12, 4, 0),
    "swri_site_visit_with_zones": (3, 3, 6, 28, 13, 4, 1),
}


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_counts_match_the_data_readme(name: str) -> None:
    c = load_rndf(RNDF / f"{name}.rndf").counts()
    got = (c["segments"], c["zones"], c["lanes"], c["exits"], c["checkpoints"], c["stops"], c["spots"])
    assert got == EXPECTED[name]


def test_sample_details() -> None:
    rndf = load_rndf(RNDF / "darpa_sample_rndf_rev1.5.rndf")
    lane = rndf.lane((1, 1))
    assert lane.width_ft == 12 and lane.left_boundary == "double_yellow"
    assert lane.right_boundary == "broken_white" and len(lane.waypoints) == 4
    assert rndf.segments[0].name == "Michigan_Ave"
    zone = rndf.zones[0]
    assert zone.id == 14 and zone.name == "Central_Parking_Lot" and zone.perimeter is not None
    assert len(zone.perimeter.points) == 6 and len(zone.spots) == 6
    assert zone.spots[0].width_ft == 16 and [str(p.id) for p in zone.spots[0].points] == ["14.1.1", "14.1.2"]
    assert str(rndf.checkpoint_waypoints()[7]) == "2.1.2"
    assert sum(len(la.waypoints) for la in rndf.lanes) == rndf.counts()["waypoints"] == 146
    assert rndf.warnings == []


def test_crlf_tabs_comments_file_parses_like_its_lf_twin(tmp_path) -> None:
    raw = (RNDF / "swri_site_visit.rndf").read_bytes()
    assert b"\r\n" in raw and b"\t" in raw and b"/*" in raw  # the file really has the quirks
    plain = tmp_path / "plain.rndf"
    plain.write_bytes(raw.replace(b"\r\n", b"\n").replace(b"\t", b" "))
    a, b = load_rndf(RNDF / "swri_site_visit.rndf"), load_rndf(plain)
    assert a.counts() == b.counts()
    assert [(w.id, w.lat, w.lon) for w in a.lanes[0].waypoints] == [(w.id, w.lat, w.lon) for w in b.lanes[0].waypoints]


def test_zone_file_warns_about_perimeter_order() -> None:
    rndf = load_rndf(RNDF / "swri_site_visit_with_zones.rndf")
    assert [w.line for w in rndf.warnings] == [153]
    assert "num_perimeterpoints" in rndf.warnings[0].reason


def test_mdf_checkpoints_and_speed_limits() -> None:
    mdf = load_mdf(RNDF / "swri_site_visit.mdf")
    assert mdf.name == "SwRI_Site_Visit_MDF" and mdf.rndf_name == "SwRI_Site_Visit_RNDF"
    assert mdf.checkpoints == [7, 8, 9, 1]
    assert [(s.id, s.min_mph, s.max_mph) for s in mdf.speed_limits] == [(1, 0, 25), (2, 0, 25), (3, 0, 25)]
    assert mdf.speed_limits[0].max_mps == pytest.approx(11.176, abs=1e-3)
    check_mdf_against(mdf, load_rndf(RNDF / "swri_site_visit.rndf"))
