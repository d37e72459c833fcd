"""A small two-room scenario for the route-placement tests (10 m x 6 m, a door at x = 5)."""

from __future__ import annotations

from pathlib import Path

ROOMS = """\
format: beaconnav-floorplan
version: 1
resolution_m: 0.1
walls:
  - [[0, 0], [10, 0], [10, 6], [0, 6], [0, 0]]
  - [[5, 0], [5, 2.5]]
  - [[5, 3.5], [5, 6]]
free:
  - [[0, 0], [10, 0], [10, 6], [0, 6]]
"""

SCENARIO = """\
format: beaconnav-scenario
version: 1
map: rooms.yaml
grid_m: 0.5
points_of_interest:
  - {x: 1.0, y: 1.0, label: a}
  - {x: 1.0, y: 5.0, label: b}
  - {x: 9.0, y: 3.0, label: c}
obstacles:
  - {polygon: [[7, 1], [8, 1], [8, 2], [7, 2]], material: furniture}
dynamic_areas:
  - {polygon: [[2, 2], [4, 2], [4, 4], [2, 4]], size_m: [1.0, 1.0], count: 1}
materials: {furniture: 0.25}
trips: 30
reuse: 0.5
seed: 3
sensors: {range_m: 4.0, beta_per_m: 0.2, cost: 1.0, spacing_m: 1.0,
          cost_areas: [{polygon: [[8, 0], [10, 0], [10, 6], [8, 6]], cost: 5.0}]}
"""


def write_scenario(directory: Path, scenario: str = SCENARIO) -> Path:
    (directory / "rooms.yaml").write_text(ROOMS)
    path = directory / "scenario.yaml"
    path.write_text(scenario)
    return path
