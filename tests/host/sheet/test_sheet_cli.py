"""``beaconnav sheet`` on the bundled office: the files, their content, and bad input."""

from __future__ import annotations

import csv
import math
import re
import shutil
import subprocess
from pathlib import Path

import pytest
import yaml

from beaconnav.cli import main
from tests.host.sheet.support import BEACONS, MAP, ROUTE, write_deployment


def sheet(*args: str | Path) -> int:
    return main(["sheet", *(str(a) for a in args)])


def test_that_the_sheet_lists_every_beacon_with_tapes_and_flash_command(
    office_sheet: Path,
) -> None:
    out = office_sheet
    deployment = out.parent / "in.yaml"
    assert sorted(p.name for p in out.iterdir()) == [
        "beacons.csv",
        "deployment.yaml",
        "sheet.html",
        "sheet.pdf",
    ]
    assert (out / "deployment.yaml").read_bytes() == deployment.read_bytes()
    html = (out / "sheet.html").read_text(encoding="utf-8")
    assert len(re.findall(r'<g class="beacon" data-beacon-id="\d+"', html)) == len(BEACONS)
    assert len(re.findall(r'<tr class="beacon-row"', html)) == len(BEACONS)
    for beacon in BEACONS:
        assert f"BEACON_ID={beacon['id']} pio run -e beacon -t upload" in html
    # Self-contained: nothing is fetched from anywhere.
    assert not re.search(r"""(src|href)\s*=\s*["'](?!#)""", html)
    assert "@import" not in html and "url(http" not in html
    rows = list(csv.DictReader((out / "beacons.csv").open(encoding="utf-8")))
    assert [int(r["id"]) for r in rows] == [b["id"] for b in BEACONS]
    for row in rows:
        assert float(row["tape1_m"]) > 0 and float(row["tape2_m"]) > 0
        assert 30.0 <= float(row["tape_angle_deg"]) <= 150.0
    assert rows[3]["height_m"] == "2.100"


def test_that_the_pdf_has_a_map_page_and_table_pages_none_blank(
    office_sheet: Path, tmp_path: Path
) -> None:
    out = office_sheet
    pdftoppm = shutil.which("pdftoppm")
    assert pdftoppm, "pdftoppm (Debian poppler-utils, tools/install-deps.sh) is needed"
    subprocess.run(
        [pdftoppm, "-r", "20", "-gray", str(out / "sheet.pdf"), str(tmp_path / "page")],
        check=True,
    )
    pages = sorted(tmp_path.glob("page-*.pgm"))
    assert len(pages) >= 2  # the office fits one page at 1:100; then the tables
    from PIL import Image

    for page in pages:
        darkest, _ = Image.open(page).getextrema()
        assert darkest < 128, f"{page.name} is blank"


def test_that_a_beacon_off_the_map_is_refused_and_nothing_is_written(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    deployment = write_deployment(
        tmp_path / "in.yaml", [*BEACONS, {"id": 9, "x": 40.0, "y": 1.0, "theta_deg": 0.0}]
    )
    out = tmp_path / "sheet"
    assert sheet("--deployment", deployment, "--map", MAP, "--out", out) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "in.yaml" in err and "beacons[4]" in err and "off the map" in err
    assert not out.exists()


def test_that_a_beacon_inside_a_wall_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # (0.05, 5.0) is inside the office's 0.15 m outer wall.
    deployment = write_deployment(
        tmp_path / "in.yaml", [{"id": 3, "x": 0.05, "y": 5.0, "theta_deg": 0.0}]
    )
    assert sheet("--deployment", deployment, "--map", MAP, "--out", tmp_path / "sheet") == 1
    err = capsys.readouterr().err
    assert "beacons[0]" in err and "inside a wall" in err


def test_that_duplicate_ids_are_refused_and_an_existing_sheet_is_kept(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "sheet"
    out.mkdir()
    previous = "<!DOCTYPE html>\n<html><body>previous sheet</body></html>\n"
    (out / "sheet.html").write_text(previous, encoding="utf-8")
    deployment = write_deployment(tmp_path / "in.yaml", [BEACONS[0], {**BEACONS[1], "id": 1}])
    assert sheet("--deployment", deployment, "--map", MAP, "--out", out) == 1
    err = capsys.readouterr().err
    assert "beacon id 1 is used twice" in err
    assert (out / "sheet.html").read_text(encoding="utf-8") == previous
    assert sorted(p.name for p in out.iterdir()) == ["sheet.html"]


def test_that_a_beacon_without_visible_corners_gets_a_warning_row(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # A plain floor plan: one long straight wall, no corners within tape reach of its middle.
    floor = tmp_path / "hall.yaml"
    floor.write_text(
        yaml.safe_dump(
            {
                "format": "beaconnav-floorplan",
                "resolution_m": 0.1,
                "walls": [[[0, 0], [50, 0], [50, 4], [0, 4], [0, 0]]],
                "free": [[[0, 0], [50, 0], [50, 4], [0, 4]]],
            }
        ),
        encoding="utf-8",
    )
    deployment = write_deployment(
        tmp_path / "in.yaml", [{"id": 4, "x": 25.0, "y": 0.0, "theta_deg": 90.0}]
    )
    out = tmp_path / "sheet"
    assert sheet("--deployment", deployment, "--map", floor, "--out", out, "--no-pdf") == 0
    assert "beacon 4: no two wall corners" in capsys.readouterr().err
    html = (out / "sheet.html").read_text(encoding="utf-8")
    assert len(re.findall(r'<tr class="warning-row" data-beacon-id="4"', html)) == 1


def test_that_json_goes_to_stdout_and_json_out_to_a_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import json

    deployment = write_deployment(tmp_path / "in.yaml", BEACONS)
    out = tmp_path / "sheet"
    args = ["--deployment", deployment, "--map", MAP, "--path", ROUTE, "--no-pdf"]
    assert sheet(*args, "--out", out, "--json") == 0
    printed = json.loads(capsys.readouterr().out)
    assert sheet(*args, "--out", out, "--json-out", tmp_path / "totals.json") == 0
    written = json.loads((tmp_path / "totals.json").read_text(encoding="utf-8"))
    assert printed == written
    route = written["route"]
    assert written["beacons"] == len(BEACONS)
    assert math.isclose(route["heard_fraction"], 1.0 - route["class_fractions"]["0"])
    worst = route["worst_single_beacon_loss"]
    assert worst["beacon_id"] in {b["id"] for b in BEACONS}
    assert worst["utility_loss"] > 0


def test_that_flash_commands_carry_the_site_radio_settings(tmp_path: Path) -> None:
    deployment = write_deployment(tmp_path / "in.yaml", BEACONS[:1])
    deployment.write_text(
        deployment.read_text(encoding="utf-8")
        + "site: {radio_channel: 40, radio_address: SITE2}\n",
        encoding="utf-8",
    )
    out = tmp_path / "sheet"
    assert sheet("--deployment", deployment, "--map", MAP, "--out", out, "--no-pdf") == 0
    html = (out / "sheet.html").read_text(encoding="utf-8")
    assert "BEACON_ID=1 RADIO_CHANNEL=40 RADIO_ADDRESS=SITE2 pio run -e beacon -t upload" in html
    assert "RADIO_CHANNEL=40 RADIO_ADDRESS=SITE2 pio run -e robot -t upload" in html
    assert "40 (2440 MHz)" in html


def test_that_an_id_no_radio_can_address_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    deployment = write_deployment(tmp_path / "in.yaml", [{**BEACONS[0], "id": 300}])
    assert sheet("--deployment", deployment, "--map", MAP, "--out", tmp_path / "s") == 1
    assert "beacons[0].id: beacon id 300 cannot be flashed" in capsys.readouterr().err
    assert not (tmp_path / "s").exists()
