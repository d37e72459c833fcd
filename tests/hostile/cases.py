# ruff: noqa: E501 - a table reads best one row per line; ruff format leaves `fmt: skip` rows
"""The hostile-input table: one row per thing a hostile (or unlucky) user does.

Each ``Case`` runs one command in a fresh copy of the work directory (``conftest.world``) and
states what must come of it: the exit status, the one stderr line (a regex that names the
file, field or limit) and which files it may create or change. Everything else in the
directory must be byte-for-byte intact afterwards, and no temporary file may be left.
"""

from __future__ import annotations

import shutil
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

Setup = Callable[[Path], None]


@dataclass(frozen=True)
class Case:
    id: str
    argv: tuple[str, ...]
    err: str  # regex the (single) stderr line must contain
    status: int = 1
    files: dict[str, str | bytes] = field(default_factory=dict)  # written before the run
    setup: Setup | None = None
    lines: int | None = 1  # stderr lines (None: not counted, e.g. warnings before success)
    creates: tuple[str, ...] = ()  # files the run must create
    changes: tuple[str, ...] = ()  # existing files the run may replace
    file_size_limit: int | None = None  # bytes per written file: a full disk, in effect


def case(id: str, *argv: str, err: str, **options: object) -> Case:
    return Case(id, tuple(argv), err, **options)  # type: ignore[arg-type]


USAGE = 2

# ------------------------------------------------------------------------ command lines
DEP = ("--deployment", "deployment.yaml")
PLAN = ("--map", "plan.yaml")
ROUTE = ("--path", "route.yaml")
OFFICE = ("--map", "office.yaml")


def localize(*extra: str) -> tuple[str, ...]:
    return ("localize", *DEP, "--replay", "run.bin", "--particles", "50", "--out", "p.jsonl",
            *extra)  # fmt: skip


def simulate(*extra: str) -> tuple[str, ...]:
    return ("simulate", *PLAN, *ROUTE, *DEP, "--out", "s.bin", "--truth", "s.jsonl", *extra)


def place(*extra: str) -> tuple[str, ...]:
    return ("place", *PLAN, *ROUTE, "--candidates", "candidates.yaml", "--beacons", "2",
            "--algorithm", "hc", "--no-progress", "--orientations", "4", "--out", "d.yaml",
            *extra)  # fmt: skip


def evaluate(*extra: str) -> tuple[str, ...]:
    return ("evaluate", *PLAN, *ROUTE, *DEP, *extra)


def score(*extra: str) -> tuple[str, ...]:
    return ("score", "--truth", "truth.jsonl", "--poses", "poses.jsonl", *extra)


# ------------------------------------------------------------------------ hostile YAML
#: The 342-byte billion-laughs document: 9^8 "lol"s once expanded.
ALIAS_BOMB = 'a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n' + "".join(
    f"{name}: &{name} [{','.join([f'*{prev}'] * 9)}]\n"
    for prev, name in zip("abcdefgh", "bcdefghi", strict=True)
)
assert len(ALIAS_BOMB) == 342, len(ALIAS_BOMB)

STRUCTURAL: dict[str, tuple[str | bytes, str]] = {
    # name: (file content, regex of the refusal)
    "alias-bomb": (ALIAS_BOMB, r":1: anchors \(&name\) are not accepted"),
    "recursive-alias": ("a: &x [*x]\n", r":1: anchors \(&name\) are not accepted"),
    "bare-alias": ("a: 1\nb: *nowhere\n", r":2: aliases \(\*name\) are not accepted"),
    "merge-key": ("base: {x: 1}\nb:\n  <<: {x: 2}\n", r":3: merge keys \(<<\) are not accepted"),
    "deep-nesting": ("a: " + "[" * 5000 + "]" * 5000 + "\n", r":1: nested deeper than 64 levels"),
    "not-utf8": (b"format: \xff\xfe\x00garbage\n", r"not UTF-8 text"),
    "syntax-error": ("a: [1, 2\nb: }\n", r"not valid YAML"),
    "giant-integer": ("a: " + "9" * 5000 + "\n", r"not valid YAML: a value cannot be read"),
    "tab-indent": ("a:\n\t- 1\n", r"not valid YAML"),
}

#: Bad values put into a numeric field of an otherwise valid file.
BAD_NUMBERS: dict[str, tuple[str, str]] = {
    "400-digit-int": ("9" * 400, r"an integer of 1329 bits is outside the accepted range"),
    "float-overflow": ("1.0e+400", r"inf is not a finite number"),
    "nan": (".nan", r"nan is not a finite number"),
    "1e308": ("1.0e+308", r"1e\+308 is outside the accepted range"),
    "boolean": ("true", r"True is not of type 'number'"),
    "string": ("'three'", r"'three' is not of type 'number'"),
}

#: Per kind of YAML input: a valid document with a ``{v}`` where a number goes, the field's
#: name as errors spell it, and the command that reads it.
TEMPLATES: dict[str, tuple[str, str, tuple[str, ...]]] = {
    "deployment": (
        "format: beaconnav-deployment\nversion: 1\nmodel: {{coverage: disc, max_range_m: 10}}\n"
        "beacons:\n  - {{id: 1, x: {v}, y: 0.5, theta_deg: 0}}\n",
        r"bad\.yaml:5: field beacons\[0\]\.x",
        localize("--deployment", "bad.yaml"),
    ),
    "map": (
        "format: beaconnav-floorplan\nversion: 1\nresolution_m: {v}\n"
        "walls: [[[0, 0], [4, 0]]]\nfree: [[[0, 0], [4, 0], [4, 4], [0, 4]]]\n",
        r"bad\.yaml:3: field resolution_m",
        place("--map", "bad.yaml"),
    ),
    "path": (
        "waypoints:\n  - {{x: 1, y: {v}}}\n  - {{x: 2, y: 1}}\n",
        r"bad\.yaml:2: field waypoints\[0\]\.y",
        evaluate("--path", "bad.yaml"),
    ),
    "candidates": (
        "mounting_points:\n  - {{x: {v}, y: 0.1}}\n",
        r"bad\.yaml:2: field mounting_points\[0\]\.x",
        place("--candidates", "bad.yaml"),
    ),
    "ros-map": (
        "image: office.pgm\nresolution: {v}\norigin: [0, 0, 0]\n",
        r"bad\.yaml:2: field resolution",
        simulate("--map", "bad.yaml"),
    ),
}

#: Every command that reads each kind: the same refusal wherever the file is read.
READERS: dict[str, list[tuple[str, tuple[str, ...]]]] = {
    "deployment": [
        ("localize", localize("--deployment", "bad.yaml")),
        ("simulate", simulate("--deployment", "bad.yaml")),
        ("evaluate", evaluate("--deployment", "bad.yaml")),
        ("score", score("--deployment", "bad.yaml")),
        ("record", ("record", "--port", "loop://", "--out", "r.bnrec", "--deployment", "bad.yaml")),
    ],
    "map": [
        ("place", place("--map", "bad.yaml")),
        ("evaluate", evaluate("--map", "bad.yaml")),
        ("simulate", simulate("--map", "bad.yaml")),
        ("localize", localize("--map", "bad.yaml")),
        ("score", score(*DEP, "--map", "bad.yaml")),
        ("maps-show", ("maps", "show", "--map", "bad.yaml", "--png", "m.png")),
        (
            "maps-convert",
            ("maps", "convert", "--map", "bad.yaml", "--out", "m.yaml", "--format", "plain"),
        ),
    ],
    "path": [
        ("place", place("--path", "bad.yaml")),
        ("evaluate", evaluate("--path", "bad.yaml")),
        ("simulate", simulate("--path", "bad.yaml")),
        ("maps-show", ("maps", "show", *PLAN, "--path", "bad.yaml", "--png", "m.png")),
    ],
    "candidates": [("place", place("--candidates", "bad.yaml"))],
    "filter-config": [("localize", localize("--config", "bad.yaml"))],
    "sheet-inputs": [
        ("sheet-deployment", ("sheet", "--deployment", "bad.yaml", *PLAN, "--out", "sh")),
        ("sheet-map", ("sheet", *DEP, "--map", "bad.yaml", "--out", "sh")),
        ("sheet-path", ("sheet", *DEP, *PLAN, "--path", "bad.yaml", "--out", "sh")),
    ],
}


#: Kinds for which an empty file means "all defaults" (a filter settings file).
EMPTY_IS_VALID = {"filter-config"}


def yaml_cases() -> list[Case]:
    cases = []
    # Every structural attack on the first reader of each YAML kind; the alias attacks on
    # every reader (the "in any YAML input").
    for kind, readers in READERS.items():
        for position, (reader, argv) in enumerate(readers):
            for name, (content, err) in STRUCTURAL.items():
                if position > 0 and "alias" not in name:
                    continue
                where = r"bad\.yaml" + ("" if err.startswith(":") else ".*")
                cases.append(
                    Case(f"{kind}-{name}-{reader}", argv, where + err, files={"bad.yaml": content})
                )
    # Every bad number in every kind (read by one command each).
    for kind, (template, where, argv) in TEMPLATES.items():
        for name, (value, err) in BAD_NUMBERS.items():
            cases.append(
                Case(
                    f"{kind}-{name}",
                    argv,
                    f"{where}: {err}",
                    files={"bad.yaml": template.format(v=value)},
                )
            )
    # Files that are not there or not files.
    for kind, readers in READERS.items():
        reader, argv = readers[0]
        cases += [
            Case(f"{kind}-missing-{reader}", argv, r"bad\.yaml: .*does not exist"),
            Case(
                f"{kind}-directory-{reader}",
                argv,
                r"bad\.yaml: cannot read .*: it is a directory",
                setup=lambda root: (root / "bad.yaml").mkdir(),
            ),
            Case(
                f"{kind}-oversize-{reader}",
                argv,
                r"bad\.yaml: .* is larger than 16 MiB",
                files={"bad.yaml": "# " + "x" * (16 * 1024 * 1024) + "\n"},
            ),
            Case(f"{kind}-a-list-{reader}", argv, r"bad\.yaml", files={"bad.yaml": "- 1\n- 2\n"}),
        ]
        if kind not in EMPTY_IS_VALID:
            cases.append(Case(f"{kind}-empty-{reader}", argv, r"bad\.yaml", files={"bad.yaml": ""}))
    return cases


# ------------------------------------------------------------------------ map images
def _pgm_header(width: int, height: int, maxval: int = 255) -> bytes:
    return f"P5\n{width} {height}\n{maxval}\n".encode() + b"\x00" * 64


def _png_header(width: int, height: int) -> bytes:
    """A PNG that is all header: IHDR claims width x height 8-bit grey, no image data."""
    import struct
    import zlib

    def chunk(kind: bytes, data: bytes) -> bytes:
        return (
            struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
        )

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IEND", b"")


def _ros(image: str) -> str:
    return f"image: {image}\nresolution: 0.05\norigin: [0, 0, 0]\n"


def map_image_cases() -> list[Case]:
    ros = {"bad.yaml": _ros("bad.pgm")}
    argv = evaluate("--map", "bad.yaml")
    return [
        Case("image-10000x10000-decompression-bomb", argv,
             r"bad\.pgm: map image would be more than twice the limit of 4e\+06 cells "
             r"\(raise it with --max-cells",
             files={**ros, "bad.pgm": _pgm_header(10000, 10000)}),
        Case("png-image-20000x20000-decompression-bomb", evaluate("--map", "png.yaml"),
             r"bomb\.png: map image would be more than twice the limit of 4e\+06 cells "
             r"\(raise it with --max-cells",
             files={"png.yaml": _ros("bomb.png"), "bomb.png": _png_header(20000, 20000)}),
        Case("image-2500x2500-over-the-cell-budget", argv,
             r"bad\.pgm: map image 2500 x 2500 px would be 6250000, over the limit of 4e\+06 "
             r"\(raise it with --max-cells",
             files={**ros, "bad.pgm": _pgm_header(2500, 2500)}),
        Case("image-over-a-lowered-cell-budget", evaluate("--map", "office.yaml", "--path",
             "office-route.yaml", "--max-cells", "40000"), r"office\.pgm: map image 300 x 200 px "
             r"would be 60000, over the limit of 40000 \(raise it with --max-cells"),
        Case("image-missing", argv, r"bad\.yaml:1: map image .*bad\.pgm does not exist",
             files=ros),
        Case("image-is-a-directory", argv, r"bad\.yaml:1: map image .*bad\.pgm is not a file",
             files=ros, setup=lambda root: (root / "bad.pgm").mkdir()),
        Case("image-is-text", argv, r"bad\.pgm: not a PGM/PNG image Pillow can read",
             files={**ros, "bad.pgm": "not an image\n"}),
        Case("image-16-bit", argv, r"bad\.pgm: map image has I(;16)? pixels; need 8-bit",
             files={**ros, "bad.pgm": _pgm_header(4, 4, 65535)}),
        Case("image-truncated", argv, r"bad\.pgm: not a PGM/PNG image Pillow can read",
             files={**ros, "bad.pgm": b"P5\n300 200\n255\n" + b"\xfe" * 100}),
        Case("image-all-walls", argv, r"bad\.pgm: map image has no free cells",
             files={**ros, "bad.pgm": b"P5\n4 4\n255\n" + b"\x00" * 16}),
        Case("image-is-the-yaml-itself", evaluate("--map", "self.yaml"),
             r"self\.yaml: not a PGM/PNG image Pillow can read",
             files={"self.yaml": _ros("self.yaml")}),
        Case("ros-map-origin-yaw", evaluate("--map", "bad.yaml"),
             r"bad\.yaml:3: field origin: yaw 1\.5 is not supported",
             files={"bad.yaml": "image: office.pgm\nresolution: 0.05\norigin: [0, 0, 1.5]\n"}),
        Case("ros-map-thresholds-crossed", evaluate("--map", "bad.yaml"),
             r"bad\.yaml:4: free_thresh 0\.9 is above occupied_thresh 0\.1",
             files={"bad.yaml": _ros("office.pgm") + "free_thresh: 0.9\noccupied_thresh: 0.1\n"}),
        Case("plain-map-spanning-a-continent", evaluate("--map", "bad.yaml"),
             r"bad\.yaml: the routing grid of .* in cells, would be .*, over the limit of "
             r"4e\+06 \(raise it with --max-cells",
             files={"bad.yaml": "walls: [[[0, 0], [100000, 0]]]\n"
                    "free: [[[0, 0], [100000, 0], [100000, 100000], [0, 100000]]]\n"}),
    ]  # fmt: skip


# ------------------------------------------------------------------------ size budgets
def budget_cases() -> list[Case]:
    truth_far = (
        '{"t": 0, "x": 1, "y": 1, "theta_deg": 0}\n{"t": 1e9, "x": 2, "y": 1, "theta_deg": 0}\n'
    )
    return [
        Case("place-sample-spacing-1e-9", place("--sample-spacing-m", "1e-9"),
             r"route\.yaml: .* m of route at sample spacing 1e-09 m, in samples, would be .*, "
             r"over the limit of 200000 \(raise it with --max-samples"),
        Case("path-file-sample-spacing-1e-9", place("--path", "bad.yaml"),
             r"over the limit of 200000 \(raise it with --max-samples",
             files={"bad.yaml": "sample_spacing_m: 1.0e-9\n"
                    "waypoints: [{x: 1, y: 1}, {x: 6, y: 1}]\n"}),
        Case("place-with-a-lowered-memory-budget", place("--max-memory-mb", "1",
                                                          "--sample-spacing-m", "0.001"),
             r"the working memory of the placement problem \(\d+ poses x \d+ samples\), in "
             r"MB, would be \d+, over the limit of 1 \(raise it with --max-memory-mb"),
        Case("evaluate-with-a-lowered-sample-budget", evaluate("--max-samples", "10"),
             r"would be 80\.3, over the limit of 10 \(raise it with --max-samples"),
        Case("localize-a-billion-particles", localize("--particles", "1000000000"),
             r"the particle count would be 1000000000, over the limit of 1e\+06 "
             r"\(raise it with --max-particles"),
        Case("place-orientations-1e8", place("--orientations", "100000000"),
             r"argument --orientations: 100000000 is outside 1\.\.3600", status=USAGE),
        Case("place-orientations-5000-digits", place("--orientations", "9" * 5000),
             r"argument --orientations: 9{20}\.\.\. is outside 1\.\.3600", status=USAGE),
        Case("simulate-speed-1e-6", simulate("--speed-mps", "1e-6"),
             r"the simulated run, in seconds, would be .*e\+06, over the limit of 86400 "
             r"\(raise it with --max-duration-s"),
        Case("simulate-lowered-duration-budget", simulate("--max-duration-s", "5"),
             r"over the limit of 5 \(raise it with --max-duration-s"),
        Case("maps-random-1000x1000-cells", ("maps", "random", "--seed", "1", "--out", "rnd",
             "--cols", "1000", "--rows", "1000"),
             r"a 1000 x 1000 hallway map at 10 px per cell, in pixels, would be .*, over the "
             r"limit of 4e\+06 \(raise it with --max-cells"),
        Case("score-truth-line-at-1e9-s", score(*DEP, "--truth", "far.jsonl"),
             r"far\.jsonl: the truth's time span, in seconds, would be 1e\+09, over the limit "
             r"of 86400 \(raise it with --max-duration-s", files={"far.jsonl": truth_far}),
        Case("score-ping-period-1e-9", score(*DEP, "--ping-period-s", "1e-9", "--truth", "old.jsonl"),
             r"the bound's time steps .* over the limit of 200000 \(raise it with --max-samples",
             files={"old.jsonl": "".join(f'{{"t": {k}, "x": 1, "y": 1, "theta_deg": 0}}\n' for k in range(30))}),
        Case("deployment-beacon-at-1e308", localize("--deployment", "bad.yaml"),
             r"bad\.yaml:3: field beacons\[0\]\.x: 1e\+308 is outside the accepted range",
             files={"bad.yaml": "format: beaconnav-deployment\nversion: 1\nbeacons: [{id: 1, "
                    "x: 1.0e+308, y: 0, theta_deg: 0}]\nmodel: {coverage: disc, max_range_m: 3}\n"}),
        Case("simulate-firmware-without-the-simulator",
             simulate("--firmware", "--sim-binary", "no-sim", "--odometry-out", "o.csv"),
             r"the firmware simulator no-sim is missing: build it with `make sim`"),
        Case("simulate-odometry-out-without-firmware", simulate("--odometry-out", "o.csv"),
             r"--odometry-out needs --firmware"),
        Case("simulate-beacon-130-m-off-the-map", simulate("--deployment", "far.yaml"),
             r"far\.yaml: beacon 9 \(beacons\[0\]\) at \(130, 2\) is off the map",
             files={"far.yaml": "format: beaconnav-deployment\nversion: 1\nmodel: {coverage: "
                    "disc, max_range_m: 10}\nbeacons: [{id: 9, x: 130, y: 2, theta_deg: 0}]\n"}),
        Case("localize-beacon-off-the-map", localize("--deployment", "far.yaml", *PLAN),
             r"far\.yaml: beacon 9 \(beacons\[0\]\) at \(130, 2\) is off the map",
             files={"far.yaml": "format: beaconnav-deployment\nversion: 1\nmodel: {coverage: "
                    "disc, max_range_m: 10}\nbeacons: [{id: 9, x: 130, y: 2, theta_deg: 0}]\n"}),
        Case("localize-half-angle-95-as-simulate-refuses", localize("--deployment", "wide.yaml"),
             r"wide\.yaml:3: field model\.half_angle_deg: 95 is greater than or equal to "
             r"the maximum of 90",
             files={"wide.yaml": "format: beaconnav-deployment\nversion: 1\nmodel: {coverage: "
                    "triangle, half_angle_deg: 95, max_range_m: 3}\nbeacons: [{id: 1, x: 1, y: 1, "
                    "theta_deg: 0}]\n"}),
        Case("evaluate-half-angle-95", evaluate("--deployment", "wide.yaml"),
             r"wide\.yaml:3: field model\.half_angle_deg: 95 is greater than or equal to",
             files={"wide.yaml": "format: beaconnav-deployment\nversion: 1\nmodel: {coverage: "
                    "triangle, half_angle_deg: 95, max_range_m: 3}\nbeacons: [{id: 1, x: 1, y: 1, "
                    "theta_deg: 0}]\n"}),
        Case("simulate-half-angle-95", simulate("--deployment", "wide.yaml"),
             r"wide\.yaml:3: field model\.half_angle_deg: 95 is greater than or equal to",
             files={"wide.yaml": "format: beaconnav-deployment\nversion: 1\nmodel: {coverage: "
                    "triangle, half_angle_deg: 95, max_range_m: 3}\nbeacons: [{id: 1, x: 1, y: 1, "
                    "theta_deg: 0}]\n"}),
        Case("localize-zero-range-noise", localize("--range-sigma-m", "0", "--range-sigma-per-m", "0"),
             r"ranges\.sigma0_m \(--range-sigma-m\) must be > 0"),
        Case("score-truth-at-1e9-without-a-bound", score("--truth", "far.jsonl"),
             r"", status=0, lines=0, files={"far.jsonl": '{"t": 0, "x": 1, "y": 1, '
             '"theta_deg": 0}\n{"t": 1e9, "x": 2, "y": 1, "theta_deg": 0}\n'}),
        Case("place-half-angle-nan", place("--half-angle-deg", "nan"),
             r"argument --half-angle-deg: 'nan' is not a finite number", status=USAGE),
        Case("place-time-limit-negative", place("--time-limit", "-1"),
             r"argument --time-limit: -1 must be > 0", status=USAGE),
        Case("place-zero-beacons", place("--beacons", "0"), r"--beacons must be at least 1"),
        Case("place-400-digit-beacons", place("--beacons", "9" * 400),
             r"argument --beacons: .*too long for a whole number", status=USAGE),
        Case("place-more-beacons-than-candidates", place("--beacons", "9"),
             r"--beacons 9 is more than the 5 candidate mounting points"),
    ]  # fmt: skip


# ------------------------------------------------------------------------ JSON lines
def json_lines_cases() -> list[Case]:
    nested = "[" * 100000 + "]" * 100000 + "\n"
    huge = '{"t": ' + "9" * 400 + ', "x": 1, "y": 1, "theta_deg": 0}\n'
    return [
        Case("score-truth-all-400-digit", score("--truth", "bad.jsonl"),
             r"bad\.jsonl", files={"bad.jsonl": huge * 3}, lines=None),
        Case("score-poses-deeply-nested", score("--poses", "bad.jsonl"),
             r"bad\.jsonl", files={"bad.jsonl": nested}, lines=None),
        Case("score-poses-empty", score("--poses", "bad.jsonl"),
             r"bad\.jsonl: no poses", files={"bad.jsonl": ""}),
        Case("score-truth-missing", score("--truth", "nope.jsonl"),
             r"nope\.jsonl: truth file does not exist"),
        Case("score-truth-binary", score("--truth", "bad.jsonl"),
             r"bad\.jsonl: cannot read truth file", files={"bad.jsonl": b"\xff\xfe\x00\x01"}),
        Case("localize-odometry-400-digit-line-refused", localize("--odometry", "bad.jsonl"),
             r"bad\.jsonl:2: ",
             files={"bad.jsonl": '{"t": 0, "x": 0, "y": 0, "theta": 0}\n'
                    '{"t": ' + "9" * 400 + ', "x": 0, "y": 0, "theta": 0}\n' + nested}),
        Case("localize-odometry-missing", localize("--odometry", "nope.jsonl"),
             r"nope\.jsonl"),
    ]  # fmt: skip


# ------------------------------------------------------------------------ output policy
def _hard_link(source: str, link: str) -> Setup:
    return lambda root: (root / link).hardlink_to(root / source)


def _symlink(source: str, link: str) -> Setup:
    return lambda root: (root / link).symlink_to(root / source)


SAME = r"is the same file as the input"
BOTH = r"are the same file; each output needs its own name"


def output_cases() -> list[Case]:
    return [
        Case("simulate-out-equals-truth", simulate("--out", "x", "--truth", "x"),
             rf"--truth x and --out x {BOTH}"),
        Case("simulate-out-is-the-deployment", simulate("--out", "deployment.yaml"),
             rf"--out deployment\.yaml {SAME} --deployment deployment\.yaml"),
        Case("simulate-truth-is-the-path", simulate("--truth", "route.yaml"),
             rf"--truth route\.yaml {SAME} --path route\.yaml"),
        Case("simulate-out-is-the-map-image", simulate(*OFFICE, "--path", "office-route.yaml",
             "--out", "office.pgm"), rf"--out office\.pgm {SAME} --map office\.pgm"),
        Case("simulate-out-hard-link-to-deployment", simulate("--out", "link.bin"),
             rf"--out link\.bin {SAME} --deployment deployment\.yaml",
             setup=_hard_link("deployment.yaml", "link.bin")),
        Case("simulate-truth-symlink-to-path", simulate("--truth", "link.jsonl"),
             rf"--truth link\.jsonl {SAME} --path route\.yaml",
             setup=_symlink("route.yaml", "link.jsonl")),
        Case("simulate-out-over-a-poses-file", simulate("--out", "poses.jsonl"),
             r"--out poses\.jsonl exists and is a poses file, not raw host-link bytes; "
             r"refusing to replace it"),
        Case("simulate-truth-over-a-poses-file", simulate("--truth", "poses.jsonl"),
             r"--truth poses\.jsonl exists and is a poses file, not a truth file"),
        Case("simulate-outputs-swapped", simulate("--out", "truth.jsonl", "--truth", "run.bin"),
             r"--out truth\.jsonl exists and is a truth file, not raw host-link bytes"),
        Case("simulate-out-missing-directory", simulate("--out", "nodir/s.bin"),
             r"nodir/s\.bin: directory nodir does not exist"),
        # Refused before the work: a placement or a run must not compute for minutes first.
        Case("place-out-missing-directory", place("--out", "nodir/d.yaml"),
             r"--out nodir/d\.yaml: directory nodir does not exist"),
        Case("localize-out-missing-directory", localize("--out", "nodir/p.jsonl"),
             r"--out nodir/p\.jsonl: directory nodir does not exist"),
        Case("simulate-out-is-a-directory", simulate("--out", "adir"),
             r"--out adir: cannot write: it is a directory",
             setup=lambda root: (root / "adir").mkdir()),
        Case("simulate-replaces-its-own-outputs", simulate("--out", "run.bin", "--truth",
             "truth.jsonl"), r"beaconnav simulate: .* bytes to run\.bin", status=0,
             changes=("run.bin", "truth.jsonl")),
        Case("score-json-equals-png", score("--json-out", "x", "--png", "x"),
             rf"--png x and --json-out x {BOTH}"),
        Case("score-json-is-the-truth", score("--json-out", "truth.jsonl"),
             rf"--json-out truth\.jsonl {SAME} --truth truth\.jsonl"),
        Case("score-png-is-the-poses", score("--png", "poses.jsonl"),
             rf"--png poses\.jsonl {SAME} --poses poses\.jsonl"),
        Case("score-png-over-a-route", score("--png", "office-route.yaml"),
             r"--png office-route\.yaml exists and is a path file, not a PNG image"),
        Case("score-json-over-a-png", score("--json-out", "coverage.png"),
             r"--json-out coverage\.png exists and is a PNG image, not a JSON file"),
        Case("localize-out-png-with-plot", localize("--out", "p.png", "--plot"),
             r"--plot p\.png and --out p\.png are the same file"),
        Case("localize-replay-equals-out", localize("--out", "run.bin"),
             rf"--out run\.bin {SAME} --replay run\.bin"),
        Case("localize-out-is-the-deployment", localize("--out", "deployment.yaml"),
             rf"--out deployment\.yaml {SAME} --deployment deployment\.yaml"),
        Case("localize-out-over-a-truth-file", localize("--out", "truth.jsonl"),
             r"--out truth\.jsonl exists and is a truth file, not a poses file"),
        Case("localize-plot-over-a-map-image", localize("--out", "office.jsonl", "--plot"),
             r"--plot office\.png exists and is a PGM image, not a PNG image",
             setup=lambda root: (root / "office.png").write_bytes((root / "office.pgm").read_bytes())),
        Case("localize-out-hard-link-to-replay", localize("--out", "hard.jsonl"),
             rf"--out hard\.jsonl {SAME} --replay run\.bin", setup=_hard_link("run.bin", "hard.jsonl")),
        Case("localize-record-over-an-existing-recording",
             ("localize", *DEP, "--port", "loop://", "--record", "rec.bnrec", "--out", "p.jsonl"),
             r"rec\.bnrec: exists; a recording is never replaced"),
        Case("localize-record-is-the-deployment",
             ("localize", *DEP, "--port", "loop://", "--record", "deployment.yaml", "--out", "p.jsonl"),
             rf"--record deployment\.yaml {SAME} --deployment deployment\.yaml"),
        Case("localize-record-equals-out",
             ("localize", *DEP, "--port", "loop://", "--record", "x", "--out", "x"),
             rf"--record x {SAME} --out x"),
        Case("localize-record-with-replay", localize("--record", "new.bnrec"),
             r"--record only applies to a live --port or --can-interface"),
        Case("localize-area-window-not-a-number", localize("--area-fix", "lost", "--area-window-s",
             "nan"), r"argument --area-window-s: 'nan' is not a finite number", status=USAGE),
        Case("localize-area-window-zero", localize("--area-fix", "lost", "--area-window-s", "0"),
             r"--area-fix: area fix window_s must be a positive number, not 0"),
        Case("localize-replaces-its-own-poses", localize("--out", "poses.jsonl"),
             r"beaconnav localize", status=0, lines=None, changes=("poses.jsonl",)),
        Case("place-path-equals-out", place("--out", "route.yaml"),
             rf"--out route\.yaml {SAME} --path route\.yaml"),
        Case("place-out-over-a-route", place("--out", "office-route.yaml"),
             r"--out office-route\.yaml exists and is a path file, not a deployment file"),
        Case("place-out-over-a-map-image", place("--out", "office.pgm"),
             r"--out office\.pgm exists and is a PGM image, not a deployment file"),
        Case("place-out-is-the-map-image", ("place", *OFFICE, "--path", "office-route.yaml",
             "--beacons", "2", "--out", "office.pgm"), rf"--out office\.pgm {SAME} --map office\.pgm"),
        Case("place-out-is-the-candidates", place("--out", "candidates.yaml"),
             rf"--out candidates\.yaml {SAME} --candidates candidates\.yaml"),
        Case("place-replaces-an-earlier-deployment", place("--out", "placed.yaml"),
             r"", status=0, lines=0, changes=("placed.yaml",)),
        Case("sheet-heatmap-is-not-a-heat-map", ("sheet", *DEP, *PLAN, "--heatmap", "plan.yaml",
             "--out", "sh", "--no-pdf"), r"plan\.yaml: not a heat map \(\.npz\) file"),
        Case("sheet-heatmap-missing", ("sheet", *DEP, *PLAN, "--heatmap", "none.npz", "--out",
             "sh", "--no-pdf"), r"none\.npz"),
        Case("evaluate-png-is-the-deployment", evaluate("--png", "deployment.yaml"),
             rf"--png deployment\.yaml {SAME} --deployment deployment\.yaml"),
        Case("evaluate-png-over-truth", evaluate("--png", "truth.jsonl"),
             r"--png truth\.jsonl exists and is a truth file, not a PNG image"),
        Case("evaluate-replaces-its-png", evaluate("--png", "coverage.png"), r"", status=0,
             lines=0, changes=("coverage.png",)),
        Case("maps-convert-onto-its-input", ("maps", "convert", *OFFICE, "--out", "office.yaml",
             "--format", "ros"), rf"--out office\.yaml {SAME} --map office\.yaml"),
        Case("maps-convert-yaml-named-like-its-image", ("maps", "convert", *OFFICE, "--out",
             "copy.pgm", "--format", "ros"), r"--out copy\.pgm: a ROS map's YAML needs a name "
             r"other than its image copy\.pgm"),
        Case("maps-convert-image-onto-input-image", ("maps", "convert", *OFFICE, "--out",
             "office.yml", "--format", "ros"), rf"--out image office\.pgm {SAME} --map office\.pgm"),
        Case("maps-convert-over-a-route", ("maps", "convert", *PLAN, "--out", "route.yaml",
             "--format", "plain"), r"--out route\.yaml exists and is a path file, not a map file"),
        Case("maps-show-png-is-the-map", ("maps", "show", *PLAN, "--png", "plan.yaml"),
             rf"--png plan\.yaml {SAME} --map plan\.yaml"),
        Case("maps-show-png-is-the-image", ("maps", "show", *OFFICE, "--png", "office.pgm"),
             rf"--png office\.pgm {SAME} --map office\.pgm"),
        Case("maps-show-png-over-poses", ("maps", "show", *PLAN, "--png", "poses.jsonl"),
             r"--png poses\.jsonl exists and is a poses file, not a PNG image"),
        Case("maps-random-into-a-file", ("maps", "random", "--seed", "1", "--out", "plan.yaml"),
             r"plan\.yaml: cannot write: it exists and is not a directory"),
        Case("maps-random-over-a-route", ("maps", "random", "--seed", "1", "--out", "rnd"),
             r"map\.yaml rnd/map\.yaml exists and is a path file, not a map file",
             setup=lambda root: ((root / "rnd").mkdir(),
                                 (root / "rnd" / "map.yaml").write_text("waypoints: []\n"))),
        Case("record-out-over-poses", ("record", "--port", "loop://", "--out", "poses.jsonl",
             "--duration-s", "0.1"), r"--out poses\.jsonl exists and is a poses file, not a recording"),
        Case("record-out-is-the-deployment", ("record", "--port", "loop://", "--out",
             "deployment.yaml", *DEP), rf"--out deployment\.yaml {SAME} --deployment"),
        Case("record-refuses-an-existing-recording", ("record", "--port", "loop://", "--out",
             "rec.bnrec", "--duration-s", "0.1"), r"rec\.bnrec exists; use --append"),
        Case("record-appends-when-asked", ("record", "--port", "loop://", "--out", "rec.bnrec",
             "--append", "--duration-s", "0.1"), r"rec\.bnrec: 0 bytes", status=0,
             changes=("rec.bnrec",)),
    ]  # fmt: skip


# ------------------------------------------------------------------------ recordings, replays
def _recording_with_clock_jump(root: Path) -> None:
    from beaconnav.ingest.recorder import Recorder

    wire = (root / "run.bin").read_bytes()
    cut = wire.index(b"\x00", len(wire) // 2) + 1
    start_ns = 1_700_000_000_000_000_000
    ten_years_ns = 10 * 365 * 24 * 3600 * 10**9
    with Recorder(root / "jump.bnrec") as rec:
        rec.write_host_link(wire[:cut], start_ns)
        rec.write_host_link(wire[cut:], start_ns + ten_years_ns)


def _recording_with_bad_meta(root: Path) -> None:
    from beaconnav.ingest.recorder import KIND_META, Recorder, _record

    wire = (root / "run.bin").read_bytes()
    with Recorder(root / "meta.bnrec") as rec:
        rec._write(_record(KIND_META, 1, b"[not, json"))
        rec.write_host_link(wire, 2)


OTHER_IDS = ("format: beaconnav-deployment\nversion: 1\nmodel: {coverage: disc, max_range_m: 10}\n"
             "beacons: [{id: 50, x: 1, y: 1, theta_deg: 0}, {id: 51, x: 2, y: 1, theta_deg: 0}]\n")  # fmt: skip


def replay_cases() -> list[Case]:
    return [
        Case("localize-garbage-replay", localize("--replay", "junk.bin"),
             r"no poses: no valid frames in 4081 bytes from junk\.bin; p\.jsonl not written",
             files={"junk.bin": bytes(range(1, 256)) * 16 + b"\x01"}),
        Case("localize-empty-replay", localize("--replay", "empty.bin"),
             r"no poses: empty\.bin gave no bytes", files={"empty.bin": b""}),
        Case("localize-recording-header-only", localize("--replay", "head.bnrec"),
             r"no poses: head\.bnrec gave no bytes", files={"head.bnrec": b"BNREC01\n"}),
        Case("localize-deployment-ids-never-heard", localize("--deployment", "other.yaml"),
             r"no poses: every RANGE frame is from a beacon not in other\.yaml \(ids 1, 2, 3, 4\)",
             files={"other.yaml": OTHER_IDS}, lines=None),
        Case("localize-replay-missing", localize("--replay", "nope.bin"),
             r"nope\.bin: replay file does not exist"),
        Case("localize-replay-directory", localize("--replay", "adir"),
             r"adir: cannot read replay file: Is a directory", setup=lambda r: (r / "adir").mkdir()),
        Case("localize-realtime-ten-year-clock-jump", localize("--replay", "jump.bnrec",
             "--realtime"), r"the recorded clock jumps by 3\.15e\+08 s; real-time replay skips",
             status=0, lines=None, setup=_recording_with_clock_jump, creates=("p.jsonl",)),
        Case("localize-recording-with-bad-metadata", localize("--replay", "meta.bnrec"),
             r"recording_bad_meta 1", status=0, lines=None, setup=_recording_with_bad_meta,
             creates=("p.jsonl",)),
        Case("decode-garbage", ("decode", "junk.bin"),
             r"junk\.bin: no valid frame in 4081 bytes \(0 frames, errors: .*garbage_bytes",
             files={"junk.bin": bytes(range(1, 256)) * 16 + b"\x01"}),
        Case("decode-empty", ("decode", "empty.bin"), r"empty\.bin: no valid frame in 0 bytes",
             files={"empty.bin": b""}),
        Case("decode-missing", ("decode", "nope.bin"), r"nope\.bin: no such file"),
        Case("decode-directory", ("decode", "adir"), r"adir: cannot read: it is a directory",
             setup=lambda r: (r / "adir").mkdir()),
        Case("decode-a-good-capture", ("decode", "run.bin"), r"beaconnav decode: \d+ frames, errors: none",
             status=0),
        Case("record-port-missing", ("record", "--port", "/dev/nonexistent-tty", "--out",
             "new.bnrec"), r"cannot open serial port /dev/nonexistent-tty"),
        Case("localize-port-missing-leaves-no-recording", ("localize", *DEP, "--port",
             "/dev/nonexistent-tty", "--record", "new.bnrec", "--out", "p.jsonl"),
             r"cannot open serial port /dev/nonexistent-tty"),
    ]  # fmt: skip


# ------------------------------------------------------------------------ command-line numbers
def argument_cases() -> list[Case]:
    bad = [
        ("localize-seed-negative", localize("--seed", "-1"), r"argument --seed: -1 is outside 0\.\.4294967295"),
        ("localize-seed-too-big", localize("--seed", "99999999999"), r"argument --seed: 99999999999 is outside"),
        ("localize-seed-float", localize("--seed", "1.5"), r"argument --seed: '1\.5' is not a whole number"),
        ("localize-particles-zero", localize("--particles", "0"), r"argument --particles: 0 is outside 1\.\."),
        ("localize-particles-word", localize("--particles", "many"), r"argument --particles: 'many' is not a whole number"),
        ("localize-particles-400-digits", localize("--particles", "9" * 400), r"argument --particles: 9{20}\.\.\. is outside 1\.\."),
        ("localize-baud-zero", localize("--baud", "0"), r"argument --baud: 0 is outside 1\.\."),
        ("localize-initial-pose-two-numbers", localize("--initial-pose", "1,2"), r"argument --initial-pose: '1,2' is not X,Y,THETA_DEG"),
        ("localize-initial-pose-nan", localize("--initial-pose", "nan,0,0"), r"argument --initial-pose: 'nan,0,0' has a non-finite number"),
        ("localize-range-sigma-negative", localize("--range-sigma-m", "-1"), r"argument --range-sigma-m: -1 must be >= 0"),
        ("localize-can-base-id-word", localize("--can-base-id", "zz"), r"argument --can-base-id: zz is not a CAN id"),
        ("localize-max-particles-zero", localize("--max-particles", "0"), r"argument --max-particles: 0 must be >= 1"),
        ("simulate-jitter-nan", simulate("--jitter-mm", "nan"), r"argument --jitter-mm: 'nan' is not a finite number"),
        ("simulate-speed-inf", simulate("--speed-mps", "inf"), r"argument --speed-mps: 'inf' is not a finite number"),
        ("simulate-odometry-hz-zero", simulate("--odometry-hz", "0"), r"argument --odometry-hz: 0 is outside \(0, 1000\]"),
        ("simulate-odometry-hz-1e7", simulate("--odometry-hz", "1e7"), r"argument --odometry-hz: 1e7 is outside \(0, 1000\]"),
        ("simulate-slot-too-short", simulate("--slot-us", "5"), r"argument --slot-us: 5 is outside the CONFIG range"),
        ("simulate-dead-beacon-999", simulate("--dead-beacon", "999"), r"argument --dead-beacon: 999 is outside 1\.\.254"),
        ("simulate-schedule-999", simulate("--schedule", "1,999"), r"argument --schedule: '1,999' is not a list of beacon ids 1\.\.254"),
        ("simulate-clock-start-2-32", simulate("--clock-start-us", str(2**32)), r"argument --clock-start-us: 4294967296 is not a 32-bit robot clock"),
        ("simulate-outlier-prob-2", simulate("--outlier-prob", "2"), r"argument --outlier-prob: 2 is not a probability"),
        ("simulate-max-duration-nan", simulate("--max-duration-s", "nan"), r"argument --max-duration-s: 'nan' is not a finite number"),
        ("maps-random-cols-one", ("maps", "random", "--seed", "1", "--out", "rnd", "--cols", "1"), r"argument --cols: 1 is outside 2\.\.1000"),
        ("maps-random-100000-cols", ("maps", "random", "--seed", "1", "--out", "rnd", "--cols", "100000", "--rows", "100000"), r"argument --cols: 100000 is outside 2\.\.1000"),
        ("maps-random-rows-zero", ("maps", "random", "--seed", "1", "--out", "rnd", "--rows", "0"), r"argument --rows: 0 is outside 1\.\.1000"),
        ("maps-random-cell-negative", ("maps", "random", "--seed", "1", "--out", "rnd", "--cell-m", "-1"), r"argument --cell-m: -1 is outside \[0\.01, 100\]"),
        ("maps-random-cell-1e-300", ("maps", "random", "--seed", "1", "--out", "rnd", "--cell-m", "1e-300", "--resolution-m", "1e-300"), r"argument --cell-m: 1e-300 is outside \[0\.01, 100\]"),
        ("maps-random-resolution-100", ("maps", "random", "--seed", "1", "--out", "rnd", "--resolution-m", "100"), r"argument --resolution-m: 100 is outside \[0\.001, 10\]"),
        ("maps-show-max-cells-word", ("maps", "show", *PLAN, "--png", "m.png", "--max-cells", "lots"), r"argument --max-cells: 'lots' is not a whole number"),
        ("score-ping-period-zero", score("--ping-period-s", "0"), r"argument --ping-period-s: 0 must be > 0"),
        ("record-duration-zero", ("record", "--port", "loop://", "--out", "r.bnrec", "--duration-s", "0"), r"argument --duration-s: 0 must be > 0"),
        ("place-seed-negative", place("--seed", "-5"), r"argument --seed: -5 is outside 0\.\."),
        ("place-unknown-algorithm", place("--algorithm", "magic"), r"argument --algorithm: invalid choice: 'magic'"),
        ("no-command", (), r"beaconnav: error: the following arguments are required: COMMAND"),
        ("unknown-command", ("fly",), r"argument COMMAND: invalid choice: 'fly'"),
    ]  # fmt: skip
    return [Case(name, argv, err, status=USAGE) for name, argv, err in bad]


# ------------------------------------------------------------------------ routes, smooth, sheet, ...
#: A route scenario on the plain floor plan (plan.yaml): trips between two points.
SCENARIO = ("format: beaconnav-scenario\nversion: 1\nmap: plan.yaml\ntrips: 5\nseed: 1\n"
            "points_of_interest: [{x: 1, y: 1}, {x: 6, y: 4}]\n")  # fmt: skip


def _npz_claiming(rows: int, cols: int) -> bytes:
    """A heat map file whose ``visits`` array header claims rows x cols cells (no data)."""
    import io
    import zipfile

    import numpy as np

    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        header, {"descr": "<f8", "fortran_order": False, "shape": (rows, cols)}
    )
    archive = io.BytesIO()
    with zipfile.ZipFile(archive, "w") as z:
        z.writestr("format.npy", _npy_scalar_text("beaconnav-heatmap"))
        z.writestr("visits.npy", b"\x93NUMPY\x01\x00" + header.getvalue()[8:])
    return archive.getvalue()


def _npy_scalar_text(text: str) -> bytes:
    import io

    import numpy as np

    buffer = io.BytesIO()
    np.save(buffer, np.array(text))
    return buffer.getvalue()


#: A route file's text (what a CSV or a deployment copy must never replace).
ROUTE_TEXT = "format: beaconnav-path\nversion: 1\nwaypoints: [{x: 1, y: 1}, {x: 6, y: 1}]\n"


def _routes(*extra: str) -> tuple[str, ...]:
    return ("routes", "heatmap", "--scenario", "sc.yaml", *extra)


def _routes_place(*extra: str) -> tuple[str, ...]:
    return ("routes", "place", "--scenario", "sc.yaml", "--sensors", "2", "--iterations", "10",
            *extra)  # fmt: skip


def _smooth(*extra: str) -> tuple[str, ...]:
    return ("smooth", *DEP, "--replay", "run.bin", "--particles", "50", *extra)


def _sheet(*extra: str) -> tuple[str, ...]:
    return ("sheet", *DEP, *PLAN, *ROUTE, "--no-pdf", "--out", "sh", *extra)


def _sheet_dir_with(name: str, content: str | bytes) -> Setup:
    def setup(root: Path) -> None:
        (root / "sh").mkdir()
        target = root / "sh" / name
        if isinstance(content, bytes):
            target.write_bytes(content)
        else:
            target.write_text(content)

    return setup


def _copy(source: str, target: str) -> Setup:
    return lambda root: (root / target).write_bytes((root / source).read_bytes())


def command_policy_cases() -> list[Case]:
    """The output and input policy of the commands the first table did not reach: routes,
    smooth, sheet, evaluate --monte-carlo, calibrate, configure; and every number option
    that used to be a plain int() / float()."""
    sc = {"sc.yaml": SCENARIO}
    pose_line = '{"t": 0.0, "x": 1.0, "y": 1.0, "theta_deg": 0.0}\n'
    return [
        # routes heatmap / place
        Case("routes-heatmap-png-is-the-scenario", _routes("--png", "sc.yaml"),
             rf"--png sc\.yaml {SAME} --scenario sc\.yaml", files=sc),
        Case("routes-heatmap-png-is-the-scenarios-map", _routes("--png", "plan.yaml"),
             rf"--png plan\.yaml {SAME} the scenario's map plan\.yaml", files=sc),
        Case("routes-heatmap-out-equals-png", _routes("--png", "h", "--out", "h"),
             rf"--out h and --png h {BOTH}", files=sc),
        Case("routes-heatmap-out-over-a-png", _routes("--out", "coverage.png"),
             r"--out coverage\.png exists and is a PNG image, not a heat map", files=sc),
        Case("routes-heatmap-nothing-to-write", _routes(), r"give --png and/or --out", files=sc),
        Case("routes-heatmap-trips-zero", _routes("--out", "h.npz", "--trips", "0"),
             r"argument --trips: 0 is outside 1\.\.100000", status=USAGE, files=sc),
        Case("routes-heatmap-seed-negative", _routes("--out", "h.npz", "--seed", "-1"),
             r"argument --seed: -1 is outside 0\.\.", status=USAGE, files=sc),
        Case("routes-heatmap-grid-1e-6", _routes("--out", "h.npz"),
             r"sc\.yaml: a \d+ x \d+ sensor field, in cells, would be .*, over the limit of "
             r"4e\+06 \(raise it with --max-cells",
             files={"sc.yaml": SCENARIO + "grid_m: 1.0e-6\n"}),
        Case("routes-heatmap-lowered-cell-budget", _routes("--out", "h.npz", "--max-cells", "10"),
             r"over the limit of 10 \(raise it with --max-cells", files=sc),
        Case("routes-heatmap-scenario-alias-bomb", _routes("--out", "h.npz"),
             r"sc\.yaml:1: anchors \(&name\) are not accepted", files={"sc.yaml": ALIAS_BOMB}),
        Case("routes-heatmap-writes-its-heat-map", _routes("--out", "h.npz"), r"", status=0,
             lines=0, files=sc, creates=("h.npz",)),
        Case("routes-place-out-is-the-scenario", _routes_place("--out", "sc.yaml"),
             rf"--out sc\.yaml {SAME} --scenario sc\.yaml", files=sc),
        Case("routes-place-out-is-the-heatmap", _routes_place("--heatmap", "h.npz", "--out",
             "h.npz"), rf"--out h\.npz {SAME} --heatmap h\.npz",
             files={**sc, "h.npz": _npz_claiming(2, 2)}),
        Case("routes-place-png-over-a-route", _routes_place("--out", "d.yaml", "--png",
             "route.yaml"), r"--png route\.yaml exists and is a path file, not a PNG image",
             files=sc),
        Case("routes-place-out-over-a-map", _routes_place("--out", "office.yaml"),
             r"--out office\.yaml exists and is a map file, not a deployment file", files=sc),
        Case("routes-place-heatmap-claiming-1e10-cells", _routes_place("--heatmap", "bomb.npz",
             "--out", "d.yaml"), r"bomb\.npz: its visits\.npy array, in cells, would be "
             r"10000000000, over the limit of 4e\+06 \(raise it with --max-cells",
             files={**sc, "bomb.npz": _npz_claiming(100_000, 100_000)}),
        Case("routes-place-heatmap-not-a-zip", _routes_place("--heatmap", "junk.npz", "--out",
             "d.yaml"), r"junk\.npz: not a heat map \(\.npz\) file",
             files={**sc, "junk.npz": b"not a zip\n"}),
        Case("routes-place-budget-nan", _routes_place("--out", "d.yaml", "--budget", "nan"),
             r"argument --budget: 'nan' is not a finite number", status=USAGE, files=sc),
        Case("routes-place-iterations-1e30", _routes_place("--out", "d.yaml", "--iterations",
             "1" + "0" * 30), r"argument --iterations: .* is outside 1\.\.10000000",
             status=USAGE, files=sc),
        Case("routes-place-sensors-zero", _routes_place("--out", "d.yaml", "--sensors", "0"),
             r"argument --sensors: 0 is outside 1\.\.", status=USAGE, files=sc),
        Case("routes-place-flip-weight-negative", _routes_place("--out", "d.yaml",
             "--flip-weight-m", "-1"), r"argument --flip-weight-m: -1 must be >= 0",
             status=USAGE, files=sc),
        Case("place-heatmap-claiming-1e10-cells", place("--heatmap", "bomb.npz"),
             r"bomb\.npz: its visits\.npy array, in cells, would be 10000000000, over the limit",
             files={"bomb.npz": _npz_claiming(100_000, 100_000)}),
        # smooth
        Case("smooth-out-is-the-replay", _smooth("--out", "run.bin"),
             rf"--out run\.bin {SAME} --replay run\.bin"),
        Case("smooth-out-is-the-deployment", _smooth("--out", "deployment.yaml"),
             rf"--out deployment\.yaml {SAME} --deployment deployment\.yaml"),
        Case("smooth-out-over-a-simulated-truth", _smooth("--out", "truth.jsonl"),
             r"--out truth\.jsonl exists and is a truth file, not a smoothed poses file"),
        Case("smooth-out-over-filter-poses", _smooth("--out", "poses.jsonl"),
             r"--out poses\.jsonl exists and is a poses file, not a smoothed poses file"),
        Case("localize-out-over-smoothed-poses", localize("--out", "sm.jsonl"),
             r"--out sm\.jsonl exists and is a file of t, x, y, theta_deg lines \(a truth without "
             r"its header, or smoothed\), not a poses file", files={"sm.jsonl": pose_line * 3}),
        Case("simulate-truth-replaces-a-truth-without-header", simulate("--truth", "old.jsonl"),
             r"beaconnav simulate: ", status=0, files={"old.jsonl": pose_line * 3},
             creates=("s.bin",), changes=("old.jsonl",)),
        Case("smooth-survey-out-equals-out", _smooth("--out", "x", "--survey", "--survey-out",
             "x"), rf"--survey-out x and --out x {BOTH}"),
        Case("smooth-survey-out-over-a-route", _smooth("--out", "sm.jsonl", "--survey",
             "--survey-out", "route.yaml"),
             r"--survey-out route\.yaml exists and is a path file, not a JSON file"),
        Case("smooth-survey-out-without-survey", _smooth("--out", "sm.jsonl", "--survey-out",
             "s.json"), r"--survey-out needs --survey"),
        Case("smooth-write-calibration-is-the-deployment", _smooth("--out", "sm.jsonl",
             "--calibrate", "--write-calibration", "deployment.yaml"),
             rf"--write-calibration deployment\.yaml {SAME} --deployment deployment\.yaml"),
        Case("smooth-refuses-plot", _smooth("--out", "sm.jsonl", "--plot"),
             r"--plot is a localize option; smooth does not use it"),
        Case("smooth-refuses-record", _smooth("--out", "sm.jsonl", "--record", "r.bnrec"),
             r"--record is a localize option; smooth does not use it"),
        Case("smooth-live-port-refused", ("smooth", *DEP, "--port", "loop://", "--out", "sm.jsonl"),
             r"smooth works on recorded runs"),
        Case("smooth-garbage-replay", _smooth("--replay", "junk.bin", "--out", "sm.jsonl"),
             r"beaconnav smooth: error: ", lines=None,
             files={"junk.bin": bytes(range(1, 256)) * 16 + b"\x01"}),
        Case("smooth-robust-k-zero", _smooth("--out", "sm.jsonl", "--robust-k", "0"),
             r"argument --robust-k: 0 must be > 0", status=USAGE),
        Case("smooth-replaces-its-own-output", _smooth("--out", "sm.jsonl"),
             r"beaconnav smooth: \d+ poses", status=0, lines=None, files={"sm.jsonl": pose_line},
             changes=("sm.jsonl",)),
        # localize --write-calibration
        Case("localize-write-calibration-is-the-deployment", localize("--calibrate",
             "--write-calibration", "deployment.yaml"),
             rf"--write-calibration deployment\.yaml {SAME} --deployment deployment\.yaml"),
        Case("localize-write-calibration-over-a-route", localize("--calibrate",
             "--write-calibration", "route.yaml"),
             r"--write-calibration route\.yaml exists and is a path file, not a deployment"),
        Case("localize-write-calibration-equals-out", localize("--calibrate",
             "--write-calibration", "p.jsonl"), rf"--write-calibration p\.jsonl and --out "
             rf"p\.jsonl {BOTH}"),
        # sheet
        Case("sheet-json-out-is-the-deployment", _sheet("--json-out", "deployment.yaml"),
             rf"--json-out deployment\.yaml {SAME} --deployment deployment\.yaml"),
        Case("sheet-json-out-is-the-sheet-page", _sheet("--json-out", "sh/sheet.html"),
             rf"--out sheet\.html sh/sheet\.html and --json-out sh/sheet\.html {BOTH}"),
        Case("sheet-csv-over-a-route", _sheet(), r"--out beacons\.csv sh/beacons\.csv exists "
             r"and is a path file, not a CSV table", setup=_sheet_dir_with("beacons.csv", ROUTE_TEXT)),
        Case("sheet-html-over-poses", _sheet(), r"--out sheet\.html sh/sheet\.html exists and "
             r"is a poses file, not an HTML page", setup=lambda root: (root / "sh").mkdir()
             or (root / "sh" / "sheet.html").write_bytes((root / "poses.jsonl").read_bytes())),
        Case("sheet-pdf-over-a-png", ("sheet", *DEP, *PLAN, *ROUTE, "--out", "sh"),
             r"--out sheet\.pdf sh/sheet\.pdf exists and is a PNG image, not a PDF document",
             setup=lambda root: (root / "sh").mkdir()
             or (root / "sh" / "sheet.pdf").write_bytes((root / "coverage.png").read_bytes())),
        Case("sheet-deployment-copy-over-a-route", _sheet(), r"--out deployment\.yaml "
             r"sh/deployment\.yaml exists and is a path file, not a deployment file",
             setup=_sheet_dir_with("deployment.yaml", ROUTE_TEXT)),
        Case("sheet-out-is-a-file", ("sheet", *DEP, *PLAN, *ROUTE, "--no-pdf", "--out",
             "route.yaml"), r"route\.yaml: --out is not a directory"),
        Case("sheet-lowered-cell-budget", _sheet("--max-cells", "10"),
             r"plan\.yaml: the routing grid .* over the limit of 10 \(raise it with --max-cells"),
        Case("sheet-bom-missing", _sheet("--bom", "nope.csv"), r"nope\.csv: --bom: no such file"),
        # evaluate --monte-carlo and evaluate's numbers
        Case("evaluate-monte-carlo-json-out-is-the-path", evaluate("--monte-carlo", "2",
             "--json-out", "route.yaml"), rf"--json-out route\.yaml {SAME} --path route\.yaml"),
        Case("evaluate-monte-carlo-json-out-over-a-png", evaluate("--monte-carlo", "2",
             "--json-out", "coverage.png"),
             r"--json-out coverage\.png exists and is a PNG image, not a JSON file"),
        Case("evaluate-monte-carlo-zero-runs", evaluate("--monte-carlo", "0"),
             r"argument --monte-carlo: 0 is outside 1\.\.100000", status=USAGE),
        Case("evaluate-monte-carlo-seed-negative", evaluate("--monte-carlo", "2", "--seed", "-1"),
             r"argument --seed: -1 is outside 0\.\.4294967295", status=USAGE),
        Case("evaluate-monte-carlo-with-png", evaluate("--monte-carlo", "2", "--png", "e.png"),
             r"--monte-carlo does not draw"),
        Case("evaluate-sigma0-nan", evaluate("--layer", "crb", "--layer-png", "l.png",
             "--sigma0-m", "nan"), r"argument --sigma0-m: 'nan' is not a finite number",
             status=USAGE),
        # calibrate / configure: refused before the port is opened (it does not exist)
        Case("calibrate-json-out-over-a-route", ("calibrate", "--port", "/dev/nonexistent-tty",
             "--beacon", "1", "--distances-mm", "500,1500", "--json-out", "route.yaml"),
             r"--json-out route\.yaml exists and is a path file, not a JSON file"),
        Case("calibrate-distances-nan", ("calibrate", "--port", "/dev/nonexistent-tty",
             "--beacon", "1", "--distances-mm", "500,nan"),
             r"argument --distances-mm: '500,nan': give two or more", status=USAGE),
        Case("calibrate-baud-huge", ("calibrate", "--port", "/dev/nonexistent-tty", "--beacon",
             "1", "--distances-mm", "500,1500", "--baud", "9" * 40),
             r"argument --baud: 9{20}\.\.\. is outside 1\.\.10000000", status=USAGE),
        Case("calibrate-port-missing", ("calibrate", "--port", "/dev/nonexistent-tty",
             "--beacon", "1", "--distances-mm", "500,1500"),
             r"cannot open serial port /dev/nonexistent-tty"),
        Case("calibrate-handover-without-board-scale", ("calibrate", "--port",
             "/dev/nonexistent-tty", "--from-deployment", "deployment.yaml", "--board-offset-us",
             "0"), r"--from-deployment needs --board-offset-us and --board-scale"),
        Case("calibrate-handover-no-block", ("calibrate", "--port", "/dev/nonexistent-tty",
             "--from-deployment", "deployment.yaml", "--board-offset-us", "0", "--board-scale",
             "1"), r"deployment\.yaml: no calibration block, nothing to hand over"),
        Case("calibrate-handover-temperature-nan", ("calibrate", "--port", "/dev/nonexistent-tty",
             "--from-deployment", "deployment.yaml", "--temperature-c", "nan"),
             r"argument --temperature-c: 'nan': give a temperature", status=USAGE),
        Case("score-prior-sigma-two-numbers", score(*DEP, "--prior-sigma", "0.05,5"),
             r"argument --prior-sigma: '0\.05,5' is not X_M,Y_M,THETA_DEG", status=USAGE),
        Case("configure-field-nan", ("configure", "--port", "/dev/nonexistent-tty", "CONFIG",
             "action=1", "beacon_ids=1", "slot_us=0", "temperature_override_cC=nan"),
             r"CONFIG\.temperature_override_cC: nan is not finite"),
        Case("configure-field-5000-digits", ("configure", "--port", "/dev/nonexistent-tty",
             "CONFIG", "action=1", "beacon_ids=1", "slot_us=0",
             "temperature_override_cC=" + "9" * 5000),
             r"CONFIG\.temperature_override_cC: inf is not finite"),
        Case("configure-field-out-of-range", ("configure", "--port", "/dev/nonexistent-tty",
             "BEACON_CONFIG", "beacon_id=3", "latency_trim_us=100000"),
             r"BEACON_CONFIG\.latency_trim_us: 100000 outside"),
        Case("configure-unknown-field", ("configure", "--port", "/dev/nonexistent-tty",
             "CONFIG", "colour=3"), r"CONFIG has no field 'colour' to set"),
        Case("configure-baud-zero", ("configure", "--port", "loop://", "--baud", "0", "CONFIG"),
             r"argument --baud: 0 is outside 1\.\.10000000", status=USAGE),
        # record / localize source numbers
        Case("record-baud-huge", ("record", "--port", "loop://", "--out", "r.bnrec", "--baud",
             "99999999999"), r"argument --baud: 99999999999 is outside 1\.\.10000000",
             status=USAGE),
        Case("localize-can-base-id-beyond-29-bits", localize("--can-base-id", "0x7fffffffffff"),
             r"argument --can-base-id: 0x7fffffffffff is outside the CAN ids 0\.\.0x1FFFFFFF",
             status=USAGE),
        # place's numbers (each a bounded parse now)
        Case("place-speed-nan", place("--speed-mps", "nan"),
             r"argument --speed-mps: 'nan' is not a finite number", status=USAGE),
        Case("place-quantile-2", place("--quantile", "2"),
             r"argument --quantile: 2 is outside \(0, 1\]", status=USAGE),
        Case("place-p-clean-zero", place("--p-clean", "0"),
             r"argument --p-clean: 0 is outside \(0, 1\]", status=USAGE),
        Case("place-max-blind-inf", place("--max-blind-m", "inf"),
             r"argument --max-blind-m: 'inf' is not a finite number", status=USAGE),
        Case("place-min-spacing-negative", place("--min-spacing-m", "-1"),
             r"argument --min-spacing-m: -1 must be >= 0", status=USAGE),
        Case("place-range-sigma-nan", place("--range-sigma-m", "nan"),
             r"argument --range-sigma-m: 'nan' is not a finite number", status=USAGE),
        Case("place-max-range-1e308", place("--max-range-m", "1e308"),
             r"argument --max-range-m: 1e308 is outside \(0, 1e\+06\]", status=USAGE),
        Case("place-sample-spacing-zero", place("--sample-spacing-m", "0"),
             r"argument --sample-spacing-m: 0 is outside \(0, 1e\+06\]", status=USAGE),
        Case("place-lattice-layers-5000-digits", ("place", *PLAN, "--strategy", "lattice",
             "--lattice-layers", "9" * 5000, "--out", "d.yaml"),
             r"argument --lattice-layers: 9{20}\.\.\. is too long", status=USAGE),
        Case("place-robust-negative", place("--robust", "-1"),
             r"argument --robust: -1 must be >= 0", status=USAGE),
    ]  # fmt: skip


# ------------------------------------------------------------------------ full disk
def full_disk_cases() -> list[Case]:
    too_big = r"cannot write: File too large"
    return [
        Case("simulate-disk-full", simulate(), rf"s\.(bin|jsonl): {too_big}", file_size_limit=4096),
        Case("simulate-disk-full-keeps-old-outputs", simulate("--out", "run.bin", "--truth", "truth.jsonl"),
             rf"(run\.bin|truth\.jsonl): {too_big}", file_size_limit=4096),
        Case("localize-disk-full", localize(), rf"p\.jsonl: {too_big}", file_size_limit=2048),
        Case("score-json-disk-full", score("--json-out", "s.json"), rf"s\.json: {too_big}",
             file_size_limit=256),
        Case("place-disk-full", place(), rf"d\.yaml: {too_big}", file_size_limit=256),
        Case("evaluate-png-disk-full", evaluate("--png", "e.png"), rf"e\.png: {too_big}",
             file_size_limit=1024),
        Case("maps-convert-disk-full", ("maps", "convert", *OFFICE, "--out", "m.yaml", "--format", "ros"),
             rf"m\.(yaml|pgm): {too_big}", file_size_limit=1024),
        Case("maps-random-disk-full", ("maps", "random", "--seed", "1", "--out", "rnd"),
             rf"{too_big}", file_size_limit=1024, setup=lambda root: (root / "rnd").mkdir()),
    ]  # fmt: skip


# ------------------------------------------------------------------------ sites, large floors
SITE_HEAD = "format: beaconnav-site\nversion: 1\n"
TWO_FLOORS = ("floors:\n  - {name: a, map: office.yaml, path: office-route.yaml}\n"
              "  - {name: b, map: plan.yaml, path: route.yaml}\n")  # fmt: skip
NO_SCHEDULER = "tcp://127.0.0.1:9"  # the discard port: nothing answers there


def site(*extra: str) -> tuple[str, ...]:
    return ("place", "--site", "site.yaml", "--algorithm", "gh", "--no-progress", "--out", "placed", *extra)  # fmt: skip


def large_floor_cases() -> list[Case]:
    return [
        Case("site-floor-map-missing", site(), r"site\.yaml:6: field floors\[1\]\.map: floor 'b': gone\.yaml does not exist",
             files={"site.yaml": SITE_HEAD + "beacons: 4\n" + TWO_FLOORS.replace("plan.yaml", "gone.yaml")}),
        Case("site-budget-below-floors", site(), r"site\.yaml:3: field beacons: 1 beacons cannot give each of the 2 floors",
             files={"site.yaml": SITE_HEAD + "beacons: 1\n" + TWO_FLOORS}),
        Case("site-floor-without-budget", site(), r"site\.yaml:\d+: .*floor 'a' has no beacons and the site no global budget",
             files={"site.yaml": SITE_HEAD + TWO_FLOORS}),
        Case("site-scheduler-unreachable", site("--scheduler", NO_SCHEDULER), rf"dask scheduler {NO_SCHEDULER} did not answer within 5 s",
             files={"site.yaml": SITE_HEAD + "beacons: 4\n" + TWO_FLOORS}),
        Case("site-with-map-too", site(*PLAN), r"--map is given per floor in the site file with --site",
             files={"site.yaml": SITE_HEAD + "beacons: 4\n" + TWO_FLOORS}),
        Case("place-regions-scheduler-unreachable", place("--region-m", "10", "--scheduler", NO_SCHEDULER),
             rf"dask scheduler {NO_SCHEDULER} did not answer within 5 s"),
        Case("place-regions-route-objective", place("--region-m", "10", "--objective", "route", "--algorithm", "best"),
             r"--region-m decomposes the additive paper objective"),
        Case("place-workers-without-regions", place("--workers", "2"), r"--workers is used with --region-m"),
        # the output policy of --site: a floor's deployment is never one of the site's inputs
        Case("site-floor-out-is-a-floor-map", ("place", "--site", "site.yaml", "--algorithm", "gh", "--no-progress", "--out", "."),
             rf"--out plan plan\.yaml {SAME} floor plan map plan\.yaml",
             files={"site.yaml": SITE_HEAD + "beacons: 4\n" + TWO_FLOORS.replace("name: b", "name: plan")}),
        Case("site-floor-out-is-a-floor-route", ("place", "--site", "site.yaml", "--algorithm", "gh", "--no-progress", "--out", "."),
             rf"--out route route\.yaml {SAME} floor route path route\.yaml",
             files={"site.yaml": SITE_HEAD + "beacons: 4\n" + TWO_FLOORS.replace("name: b", "name: route")}),
        Case("site-floor-out-over-poses", ("place", "--site", "site.yaml", "--algorithm", "gh", "--no-progress", "--out", "."),
             r"--out poses poses\.yaml exists and is a poses file, not a deployment file",
             files={"site.yaml": SITE_HEAD + "beacons: 4\n" + TWO_FLOORS.replace("name: b", "name: poses")},
             setup=_copy("poses.jsonl", "poses.yaml")),
        Case("site-file-alias-bomb", site(), r"site\.yaml:1: anchors \(&name\) are not accepted",
             files={"site.yaml": ALIAS_BOMB}),
        Case("site-out-is-a-file", ("place", "--site", "site.yaml", "--algorithm", "gh", "--no-progress", "--out", "route.yaml"),
             r"--out route\.yaml: with --site it names a directory, not a file",
             files={"site.yaml": SITE_HEAD + "beacons: 4\n" + TWO_FLOORS}),
        # simulate --scene-out (the firmware simulator's scene)
        Case("simulate-scene-out-equals-out", simulate("--scene-out", "s.bin"), rf"--scene-out s\.bin and --out s\.bin {BOTH}"),
        Case("simulate-scene-out-is-the-path", simulate("--scene-out", "route.yaml"), rf"--scene-out route\.yaml {SAME} --path route\.yaml"),
        Case("simulate-scene-out-over-poses", simulate("--scene-out", "poses.jsonl"),
             r"--scene-out poses\.jsonl exists and is a poses file, not a firmware-simulator scene"),
        # found by make fuzz (tests/fuzz/fuzz_loaders.py): a scenario's map name too long for the OS
        Case("routes-scenario-map-name-too-long", _routes("--out", "h.npz"), r"sc\.yaml:3: map: m9{20}.*: File name too long",
             files={"sc.yaml": SCENARIO.replace("map: plan.yaml", "map: m" + "9" * 5000)}),
        Case("score-runs-recording-without-truth", ("score", "--runs", ".", *DEP),
             r"--runs \.: run\.bin has no truth file \(run\.truth\.jsonl or run\.jsonl\)"),
        Case("score-runs-not-a-directory", ("score", "--runs", "plan.yaml", *DEP), r"--runs plan\.yaml: not a directory"),
        Case("score-runs-scheduler-unreachable", ("score", "--runs", "runs", *DEP, "--scheduler", NO_SCHEDULER),
             rf"dask scheduler {NO_SCHEDULER} did not answer within 5 s", setup=_runs_folder),
        Case("localize-recordings-not-a-directory", ("localize", "--recordings", "plan.yaml", *DEP,
             "--out-dir", "."), r"--recordings plan\.yaml: not a directory"),
        Case("localize-recordings-out-dir-missing", ("localize", "--recordings", "runs", *DEP,
             "--out-dir", "nowhere"), r"--out-dir nowhere: not a directory \(create it first\)",
             setup=_runs_folder),
        Case("localize-recordings-scheduler-unreachable", ("localize", "--recordings", "runs", *DEP,
             "--out-dir", ".", "--scheduler", NO_SCHEDULER),
             rf"dask scheduler {NO_SCHEDULER} did not answer within 5 s", setup=_runs_folder),
        Case("localize-workers-without-recordings", (*localize(), "--workers", "2"),
             r"--workers applies to --recordings DIR"),
    ]  # fmt: skip


def _runs_folder(root: Path) -> None:
    (root / "runs").mkdir()
    shutil.copy(root / "run.bin", root / "runs" / "a.bin")
    shutil.copy(root / "truth.jsonl", root / "runs" / "a.truth.jsonl")


ALL_CASES: list[Case] = [
    *command_policy_cases(),
    *full_disk_cases(),
    *yaml_cases(),
    *map_image_cases(),
    *budget_cases(),
    *json_lines_cases(),
    *output_cases(),
    *replay_cases(),
    *argument_cases(),
    *large_floor_cases(),
]
