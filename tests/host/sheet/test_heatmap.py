"""The route heat map on the sheet: found through the deployment file, drawn in HTML and PDF."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml
from PIL import Image

from beaconnav.cli import main
from beaconnav.errors import InputFileError
from beaconnav.maps.mapio import load_map
from beaconnav.placement.mobility.heatmap import HeatMap, save_heatmap
from beaconnav.sheet.model import build_sheet, heat_share_in
from beaconnav.sheet.render import render_pdf
from beaconnav.sheet.svg import HEAT_COLOURS, heat_levels, plan_svg

WARD = Path(__file__).parents[3] / "examples" / "ward"
MAP = WARD / "ward.yaml"
BEACONS = [
    {"id": 1, "x": 1.0, "y": 6.0, "theta_deg": 0.0},
    {"id": 2, "x": 10.0, "y": 5.5, "theta_deg": 0.0},
    {"id": 3, "x": 10.0, "y": 6.5, "theta_deg": 0.0},
    {"id": 4, "x": 19.0, "y": 6.0, "theta_deg": 0.0},
]


def corridor_heat() -> HeatMap:
    """0.5 m cells over the ward; trips along the corridor (y 5..7), busiest in the middle."""
    visits = np.zeros((24, 40))
    visits[10:14, :] = 1.0
    visits[11:13, 16:24] = 9.0
    return HeatMap(
        visits=visits,
        navigable=np.ones_like(visits, dtype=bool),
        grid_m=0.5,
        origin_xy=(0.0, 0.0),
        trips=30,
    )


def ward_deployment(directory: Path, heat: HeatMap | None) -> Path:
    data: dict[str, object] = {
        "format": "beaconnav-deployment",
        "version": 1,
        "model": {"coverage": "disc", "max_range_m": 6.0},
        "beacons": BEACONS,
    }
    if heat is not None:
        save_heatmap(heat, directory / "heat.npz")
        data["heatmap"] = {"file": "heat.npz"}
    path = directory / "deployment.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def test_that_the_sheet_draws_the_heat_map_the_deployment_names(tmp_path: Path) -> None:
    sheet = build_sheet(ward_deployment(tmp_path, corridor_heat()), MAP)
    assert sheet.heat is not None and sheet.heatmap_file == (tmp_path / "heat.npz").resolve()
    svg = plan_svg(sheet)
    levels = heat_levels(sheet.heat)
    # Two levels are used: the corridor (1/9 of the busiest: level 1) and its busy middle (5).
    assert set(np.unique(levels).tolist()) == {0, 1, len(HEAT_COLOURS)}
    assert 'class="heatmap heat-level-1"' in svg
    assert f'class="heatmap heat-level-{len(HEAT_COLOURS)}"' in svg
    assert svg.index('class="heatmap') < svg.index('class="beacon"')  # under the beacons


def test_that_without_a_heat_map_none_is_drawn(tmp_path: Path) -> None:
    sheet = build_sheet(ward_deployment(tmp_path, None), MAP)
    assert sheet.heat is None
    assert 'class="heatmap' not in plan_svg(sheet)


def test_that_the_heat_share_in_a_mask_sums_the_visits_of_the_cells_inside_it() -> None:
    plan = load_map(MAP)
    heat = corridor_heat()
    mask = np.zeros(plan.shape, dtype=bool)
    assert heat_share_in(heat, plan, mask) == 0.0
    mask[:, :100] = True  # x < 10 m: the west half of the corridor
    total = heat.visits.sum()
    west = heat.visits[:, :20].sum()
    assert heat_share_in(heat, plan, mask) == pytest.approx(west / total)


def test_that_a_heat_map_off_the_map_is_refused_naming_the_file(tmp_path: Path) -> None:
    heat = corridor_heat()
    far = HeatMap(heat.visits, heat.navigable, heat.grid_m, (500.0, 500.0), heat.trips)
    save_heatmap(far, tmp_path / "far.npz")
    with pytest.raises(InputFileError, match=r"far\.npz.*off the map"):
        build_sheet(ward_deployment(tmp_path, None), MAP, heatmap_file=tmp_path / "far.npz")


def _red_pixels(image: Image.Image) -> int:
    """Pixels of the heat map's dark red end, whatever lies over them (beams, grid lines):
    red well above green and blue (flip-risk pink has too much blue, beacons are blue)."""
    rgb = np.asarray(image.convert("RGB"), dtype=np.int64)
    red, green, blue = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    return int(np.sum((red - green >= 60) & (red - blue >= 50)))


def test_that_the_pdf_shows_the_busiest_cells_in_the_dark_red_of_the_scale(
    tmp_path: Path,
) -> None:
    counts = {}
    for name, heat in (("with", corridor_heat()), ("without", None)):
        directory = tmp_path / name
        directory.mkdir()
        pdf = render_pdf(build_sheet(ward_deployment(directory, heat), MAP))
        (directory / "sheet.pdf").write_bytes(pdf)
        subprocess.run(
            ["pdftoppm", "-r", "40", "-f", "1", "-l", "1", "-png", "sheet.pdf", "page"],
            cwd=directory,
            check=True,
            timeout=120,
        )
        page = next(directory.glob("page*.png"))
        counts[name] = _red_pixels(Image.open(page))
    assert counts["without"] == 0
    # The busy middle of the corridor: 4 m x 1 m, about 60 x 15 px on the page at 40 dpi.
    assert counts["with"] > 200


def test_that_the_sheet_command_reads_the_heat_map_and_reports_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    deployment = ward_deployment(tmp_path, corridor_heat())
    out = tmp_path / "sheet"
    argv = ["sheet", "--deployment", str(deployment), "--map", str(MAP), "--out", str(out)]
    assert main([*argv, "--no-pdf", "--json"]) == 0
    numbers = yaml.safe_load(capsys.readouterr().out)
    assert numbers["heatmap"]["trips"] == 30
    assert numbers["heatmap"]["busiest_cell_share"] == pytest.approx(9.0 / (40 * 4 + 8 * 2 * 8))
    html = (out / "sheet.html").read_text(encoding="utf-8")
    assert 'class="heatmap' in html and "route heat map" in html
    (tmp_path / "heat.npz").unlink()
    assert main([*argv, "--no-pdf"]) == 0
    assert "the deployment was weighted by the heat map heat.npz" in capsys.readouterr().err
