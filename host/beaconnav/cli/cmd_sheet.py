"""``beaconnav sheet``: the deployment sheet an installer carries (HTML, PDF, CSV)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from beaconnav.cli.argtypes import add_budget_arguments, with_budget


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "sheet",
        description="A printable deployment sheet: each beacon's position, heading in words, "
        "two tape-measure distances from visible wall corners, flash command; the route's "
        "coverage, the worst single-beacon loss, flip-risk zones (where range noise could "
        "flip a fix to its mirror image), the route heat map if there is one, and the bill of "
        "materials.",
    )
    parser.add_argument("--deployment", required=True, help="deployment.yaml")
    parser.add_argument("--map", required=True, help="ROS map YAML or plain floor plan YAML")
    parser.add_argument(
        "--path", help="route YAML (default: the one the deployment was planned for, if found)"
    )
    parser.add_argument(
        "--heatmap",
        help="route heat map .npz (beaconnav routes heatmap) to draw under the route (default: "
        "the one the deployment was weighted by, if found)",
    )
    parser.add_argument("--out", required=True, help="output directory (created if missing)")
    parser.add_argument(
        "--paper", choices=("a4", "letter"), default="a4", help="PDF paper size (default a4)"
    )
    parser.add_argument("--no-pdf", action="store_true", help="skip sheet.pdf (faster)")
    parser.add_argument("--bom", help="bill of materials CSV (default: hardware/bom.csv)")
    parser.add_argument("--json", action="store_true", help="print the totals as one JSON object")
    parser.add_argument("--json-out", metavar="FILE", help="write the totals as JSON to FILE")
    add_budget_arguments(parser, "max_cells", "max_samples")
    parser.set_defaults(func=with_budget(run))


def run(args: argparse.Namespace) -> int:
    import json

    from beaconnav.errors import InputFileError
    from beaconnav.fileio import check_run_files
    from beaconnav.maps.mapio import map_input_files
    from beaconnav.sheet.bom import default_bom_path
    from beaconnav.sheet.model import build_sheet
    from beaconnav.sheet.render import sheet_json
    from beaconnav.sheet.write import write_sheet

    check_run_files(
        {
            "--deployment": args.deployment,
            "--map": map_input_files(args.map),
            "--path": args.path,
            "--bom": args.bom,
            "--heatmap": args.heatmap,
        },
        {
            "--json-out": (args.json_out, "json"),
            **_sheet_outputs(Path(args.out), args.deployment, pdf=not args.no_pdf),
        },
        creates=args.out,
    )
    if args.bom and not Path(args.bom).is_file():
        raise InputFileError(args.bom, "--bom: no such file")
    bom = Path(args.bom) if args.bom else default_bom_path()
    sheet = build_sheet(args.deployment, args.map, args.path, bom, args.heatmap)
    numbers = json.dumps(sheet_json(sheet), indent=2) + "\n"
    extra: dict[Path, str | bytes] = {Path(args.json_out): numbers} if args.json_out else {}
    written = write_sheet(sheet, Path(args.out), paper=args.paper, pdf=not args.no_pdf, extra=extra)
    for row in sheet.rows:
        for warning in row.warnings:
            print(f"beaconnav sheet: warning: beacon {row.id}: {warning}", file=sys.stderr)
    for warning in sheet.warnings:
        print(f"beaconnav sheet: warning: {warning}", file=sys.stderr)
    if args.json:
        print(numbers, end="")
    else:
        print(f"wrote {', '.join(str(path) for path in written)}")
    return 0


def _sheet_outputs(out_dir: Path, deployment: str, pdf: bool) -> dict[str, tuple[Path, str]]:
    """The files ``write_sheet`` puts in ``--out``, for the output policy's checks."""
    outputs = {
        "--out sheet.html": (out_dir / "sheet.html", "html"),
        "--out beacons.csv": (out_dir / "beacons.csv", "csv"),
    }
    if pdf:
        outputs["--out sheet.pdf"] = (out_dir / "sheet.pdf", "pdf")
    copy = out_dir / "deployment.yaml"
    # The deployment's copy; none is written when --deployment is that very file.
    if not (copy.exists() and copy.resolve() == Path(deployment).resolve()):
        outputs["--out deployment.yaml"] = (copy, "deployment")
    return outputs
