"""The work directory every hostile case starts from: small, valid inputs and outputs.

Built once per session by running the real commands (simulate, localize, score, evaluate) on
a small plain floor plan, then copied into each case's own ``tmp_path`` (cases run in any
order, in parallel, and may wreck their copy).
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from beaconnav.cli import main
from beaconnav.ingest.recorder import Recorder
from tests.worlds import OPEN_ROOM_MAP

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "office"

ROUTE = """\
format: beaconnav-path
version: 1
sample_spacing_m: 0.1
waypoints:
  - {x: 1.0, y: 1.0}
  - {x: 6.0, y: 1.0}
  - {x: 6.0, y: 4.0}
"""

DEPLOYMENT = """\
format: beaconnav-deployment
version: 1
model: {coverage: disc, max_range_m: 10.0}
beacons:
  - {id: 1, x: 0.1, y: 0.1, theta_deg: 45}
  - {id: 2, x: 7.9, y: 0.1, theta_deg: 135}
  - {id: 3, x: 7.9, y: 4.9, theta_deg: 225}
  - {id: 4, x: 0.1, y: 4.9, theta_deg: 315}
"""

CANDIDATES = """\
format: beaconnav-candidates
version: 1
mounting_points:
  - {x: 0.1, y: 0.1, theta_deg: 45}
  - {x: 7.9, y: 0.1, theta_deg: 135}
  - {x: 7.9, y: 4.9, theta_deg: 225}
  - {x: 0.1, y: 4.9, theta_deg: 315}
  - {x: 4.0, y: 0.1, theta_deg: 90}
"""

ODOMETRY = "".join(
    f'{{"t": {0.1 * k:.1f}, "x": {0.01 * k:.2f}, "y": 0.0, "theta": 0.0}}\n' for k in range(50)
)


def _build(root: Path) -> None:
    (root / "plan.yaml").write_text(OPEN_ROOM_MAP)
    (root / "route.yaml").write_text(ROUTE)
    (root / "deployment.yaml").write_text(DEPLOYMENT)
    (root / "candidates.yaml").write_text(CANDIDATES)
    (root / "odometry.jsonl").write_text(ODOMETRY)
    for name in ("office.yaml", "office.pgm", "office-route.yaml"):
        shutil.copy(EXAMPLE / name, root / name)
    common = ["--deployment", str(root / "deployment.yaml")]
    plan = ["--map", str(root / "plan.yaml")]
    steps = [
        ["simulate", *plan, "--path", str(root / "route.yaml"), *common,
         "--out", str(root / "run.bin"), "--truth", str(root / "truth.jsonl")],
        ["localize", *common, "--replay", str(root / "run.bin"), "--particles", "200",
         "--out", str(root / "poses.jsonl")],
        ["score", "--truth", str(root / "truth.jsonl"), "--poses", str(root / "poses.jsonl"),
         "--json-out", str(root / "score.json")],
        ["evaluate", *plan, "--path", str(root / "route.yaml"), *common,
         "--png", str(root / "coverage.png")],
    ]  # fmt: skip
    for argv in steps:
        assert main(argv) == 0, argv
    wire = (root / "run.bin").read_bytes()
    with Recorder(root / "rec.bnrec", meta={"transport": "serial", "port": "test"}) as rec:
        for k in range(0, len(wire), 512):
            rec.write_host_link(wire[k : k + 512], 1_700_000_000_000_000_000 + k * 10_000)
    shutil.copy(root / "deployment.yaml", root / "placed.yaml")


@pytest.fixture(scope="session")
def world_template(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("hostile-world")
    _build(root)
    return root


@pytest.fixture
def world(world_template: Path, tmp_path: Path) -> Path:
    """A fresh copy of the template for one case."""
    target = tmp_path / "w"
    shutil.copytree(world_template, target)
    return target
