"""Write a sheet's files into one output directory: all of them, or none.

Every file is rendered in memory first; then :func:`beaconnav.fileio.write_files_atomic`
writes each to a temporary file beside its target and renames them into place only once all
are complete. The output directory itself is created when its parent exists (making it is
this command's contract); a missing parent is an error, not a silent ``mkdir -p``.
"""

from __future__ import annotations

import logging
from pathlib import Path

from beaconnav.deployment import dump_deployment
from beaconnav.errors import InputFileError
from beaconnav.fileio import write_files_atomic
from beaconnav.sheet.model import Sheet
from beaconnav.sheet.render import render_csv, render_html, render_pdf

logger = logging.getLogger(__name__)

SHEET_FILES = ("sheet.html", "sheet.pdf", "beacons.csv", "deployment.yaml")


def prepare_out_dir(out_dir: Path) -> None:
    if out_dir.is_dir():
        return
    if out_dir.exists():
        raise InputFileError(out_dir, "--out is not a directory")
    if not out_dir.parent.is_dir():
        raise InputFileError(out_dir, f"directory {out_dir.parent} does not exist")
    try:
        out_dir.mkdir()
    except OSError as error:
        raise InputFileError(out_dir, f"cannot create: {error.strerror or error}") from None


def sheet_files(sheet: Sheet, out_dir: Path, paper: str, pdf: bool) -> dict[Path, str | bytes]:
    """Every file's content, keyed by its target path."""
    files: dict[Path, str | bytes] = {
        out_dir / "sheet.html": render_html(sheet, out_dir),
        out_dir / "beacons.csv": render_csv(sheet),
    }
    if pdf:
        files[out_dir / "sheet.pdf"] = render_pdf(sheet, out_dir, paper)
    copy = out_dir / "deployment.yaml"
    if not (copy.exists() and copy.resolve() == sheet.deployment_file.resolve()):
        # The file as read, so that comments and layout survive; dumped if it vanished.
        try:
            files[copy] = sheet.deployment_file.read_bytes()
        except OSError:
            files[copy] = dump_deployment(sheet.deployment)
    return files


def write_sheet(
    sheet: Sheet,
    out_dir: Path,
    paper: str = "a4",
    pdf: bool = True,
    extra: dict[Path, str | bytes] | None = None,
) -> list[Path]:
    """Write the sheet's files (and ``extra`` ones, e.g. ``--json-out``) all or none."""
    files = sheet_files(sheet, out_dir, paper, pdf)
    files.update(extra or {})
    prepare_out_dir(out_dir)
    write_files_atomic({str(path): content for path, content in files.items()})
    logger.info("wrote %s", ", ".join(str(path) for path in files))
    return list(files)
