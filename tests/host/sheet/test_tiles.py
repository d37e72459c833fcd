"""Printed plans: a floor that fits one page at 1:100 gets one; a large one an overview plus
1:100 tiles that together cover the whole floor and every beacon."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from beaconnav.sheet.bom import default_bom_path
from beaconnav.sheet.model import build_sheet
from beaconnav.sheet.render import map_pages
from tests.host.sheet.support import BEACONS, MAP, ROUTE, write_deployment

FLOOR = Path(__file__).parents[3] / "examples" / "floor"


def _viewboxes(svg: str) -> tuple[float, float]:
    match = re.search(r'viewBox="0 0 ([\d.]+) ([\d.]+)"', svg)
    assert match
    return float(match.group(1)), float(match.group(2))


def test_that_the_office_fits_one_page_at_1_to_100(tmp_path: Path) -> None:
    deployment = write_deployment(tmp_path / "in.yaml", BEACONS)
    sheet = build_sheet(deployment, MAP, ROUTE, default_bom_path())
    pages = map_pages(sheet, "a4")
    assert [page.title for page in pages] == ["Floor plan, 1:100"]
    # 15 m wide at 1:100 is 150 mm on paper.
    assert 'width="150.00mm"' in pages[0].svg


@pytest.mark.parametrize("paper", ["a4", "letter"])
def test_that_the_large_floor_is_tiled_and_every_beacon_is_on_a_tile(paper: str) -> None:
    sheet = build_sheet(
        FLOOR / "floor-deployment.yaml",
        FLOOR / "floor.yaml",
        FLOOR / "floor-route.yaml",
        default_bom_path(),
    )
    pages = map_pages(sheet, paper)
    assert pages[0].title.startswith("Floor plan overview, 1:")
    tiles = pages[1:]
    assert len(tiles) >= 4 and all(", 1:100:" in t.title for t in tiles)
    windows = []
    for tile in tiles:
        found = re.search(r"x ([\d.]+)–([\d.]+) m, y ([\d.]+)–([\d.]+) m", tile.title)
        assert found
        windows.append(tuple(float(v) for v in found.groups()))
    for beacon in sheet.deployment.beacons:
        assert any(x0 <= beacon.x <= x1 and y0 <= beacon.y <= y1 for x0, x1, y0, y1 in windows), (
            beacon.id
        )
    x_min, y_min, x_max, y_max = sheet.plan.bounds
    assert min(w[0] for w in windows) == x_min and max(w[1] for w in windows) == x_max
    assert min(w[2] for w in windows) == y_min and max(w[3] for w in windows) == y_max
    for tile in tiles:
        width_m, _ = _viewboxes(tile.svg)
        drawn = re.search(r'width="([\d.]+)mm"', tile.svg)
        assert drawn
        assert abs(float(drawn.group(1)) - width_m * 10.0) < 0.01  # 1:100: 1 m is 10 mm


def test_that_rendering_a_pdf_leaves_pillow_strict_about_truncated_images(
    tmp_path: Path,
) -> None:
    from PIL import ImageFile

    from beaconnav.sheet.render import render_pdf

    deployment = write_deployment(tmp_path / "in.yaml", BEACONS)
    sheet = build_sheet(deployment, MAP, ROUTE, default_bom_path())
    assert render_pdf(sheet)[:5] == b"%PDF-"
    assert ImageFile.LOAD_TRUNCATED_IMAGES is False


def test_that_flip_risk_zones_are_drawn_where_the_placement_layer_finds_them() -> None:
    sheet = build_sheet(
        FLOOR / "floor-deployment.yaml", FLOOR / "floor.yaml", FLOOR / "floor-route.yaml", None
    )
    assert sheet.flip_risk is not None
    assert sheet.flip_risk_area_m2 == pytest.approx(
        float(sheet.flip_risk.sum()) * sheet.plan.resolution_m**2
    )
    svg = map_pages(sheet, "a4")[0].svg
    assert ('class="flip-risk"' in svg) == bool(sheet.flip_risk.any())
