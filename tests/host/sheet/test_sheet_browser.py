"""The sheet in a real browser: headless Debian Chromium, driven by Playwright.

Loads sheet.html from disk with every non-file request blocked and recorded, and checks what
a reader would see: no console errors, no network request, one marker per beacon drawn where
the beacon is, one table row per beacon.
"""

from __future__ import annotations

import io
import shutil
from pathlib import Path

import pytest
from PIL import Image

from tests.host.sheet.support import BEACONS

CHROMIUM = "/usr/bin/chromium"  # Debian's package; Playwright's own download is unreachable
BEACON_RGB = (0x0B, 0x3D, 0x91)  # svg.BEACON_COLOUR


def test_that_the_page_loads_offline_with_every_beacon_drawn_and_listed(
    office_sheet: Path,
) -> None:
    assert shutil.which(CHROMIUM), "Debian chromium is needed (tools/install-deps.sh)"
    from playwright.sync_api import sync_playwright

    console_errors: list[str] = []
    requests: list[str] = []
    with sync_playwright() as playwright:
        # --no-sandbox: CI containers run as root, where Chromium's sandbox refuses to start.
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        try:
            page = browser.new_page(viewport={"width": 1200, "height": 900})
            page.set_default_timeout(30_000)
            page.on(
                "console", lambda m: console_errors.append(m.text) if m.type == "error" else None
            )
            page.on("pageerror", lambda error: console_errors.append(str(error)))

            def block(route: object) -> None:
                requests.append(route.request.url)  # type: ignore[attr-defined]
                route.abort()  # type: ignore[attr-defined]

            page.route(lambda url: not url.startswith(("file:", "data:")), block)
            page.goto((office_sheet / "sheet.html").as_uri(), wait_until="load")
            markers = page.locator("svg#plan g.beacon")
            assert markers.count() == len(BEACONS)
            assert page.locator("table.beacons tr.beacon-row").count() == len(BEACONS)
            ids = sorted(int(m.get_attribute("data-beacon-id") or 0) for m in markers.all())
            assert ids == sorted(int(b["id"]) for b in BEACONS)
            plan = page.locator("svg#plan")
            plan.scroll_into_view_if_needed()
            box = plan.bounding_box()
            assert box is not None and box["width"] > 500
            shot = Image.open(io.BytesIO(page.screenshot(full_page=True))).convert("RGB")
            scroll_y = page.evaluate("window.scrollY")
            # Each marker's dot is drawn in the beacon colour at the marker's centre.
            for marker in markers.all():
                dot = marker.locator("circle").bounding_box()
                assert dot is not None
                x = round(dot["x"] + dot["width"] / 2)
                y = round(dot["y"] + dot["height"] / 2 + scroll_y)
                pixel = shot.getpixel((x, y))
                assert isinstance(pixel, tuple)
                assert all(abs(a - b) <= 40 for a, b in zip(pixel[:3], BEACON_RGB, strict=True)), (
                    marker.get_attribute("data-beacon-id"),
                    pixel,
                )
        finally:
            browser.close()
    assert console_errors == []
    assert requests == []


@pytest.mark.parametrize("paper", ["a4", "letter"])
def test_that_both_papers_give_landscape_pages_of_their_size(tmp_path: Path, paper: str) -> None:
    import subprocess

    from beaconnav.cli import main
    from tests.host.sheet.support import MAP, ROUTE, write_deployment

    deployment = write_deployment(tmp_path / "in.yaml", BEACONS)
    out = tmp_path / "sheet"
    args = ["sheet", "--deployment", str(deployment), "--map", str(MAP), "--path", str(ROUTE)]
    assert main([*args, "--out", str(out), "--paper", paper]) == 0
    info = subprocess.run(
        ["pdfinfo", str(out / "sheet.pdf")], check=True, capture_output=True, text=True
    ).stdout
    size = next(line for line in info.splitlines() if line.startswith("Page size:"))
    width_pt, height_pt = (float(v) for v in size.split()[2:5:2])
    expected = {"a4": (841.89, 595.28), "letter": (792.0, 612.0)}[paper]
    assert abs(width_pt - expected[0]) < 1.5 and abs(height_pt - expected[1]) < 1.5
