"""Regenerate the bundled large floor: ``floor.yaml`` + ``floor.pgm`` + ``floor-route.yaml``.

A 60 m x 30 m office floor at 0.1 m/cell, stored as a ROS map_server map, to show how the
tools scale and how a deployment sheet tiles a large floor at 1:100:

* a 2 m main corridor along the whole floor (y 13.6 .. 15.6) and a 2 m cross corridor running
  south from it (x 28 .. 30);
* north-west: six 4 m cellular offices; north-middle: a 24 m x 14 m open-plan area with a
  6 m grid of 0.4 m columns; north-east: two meeting rooms;
* south-west: three labs; south-east: a store with four rows of shelving.

Walls: 0.2 m outer and partition walls, 1 m doors. The route starts at the docking station
in the middle lab (weight 3), crosses the open-plan area, visits the big meeting room, and
ends in the store's aisles (weight 2); it keeps 0.3 m from walls.

Run from the repository root: ``.venv/bin/python examples/floor/make_floor.py``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from beaconnav.maps.floorplan import floor_plan_from_grid
from beaconnav.maps.paths import PathSpec, Waypoint, save_path
from beaconnav.maps.ros import write_ros_map
from beaconnav.maps.synthetic import Canvas

RESOLUTION_M = 0.1
WIDTH_M, HEIGHT_M = 60.0, 30.0
WALL_M = 0.2
DOOR_M = 1.0
HERE = Path(__file__).resolve().parent


def floor_grid() -> np.ndarray:
    canvas = Canvas(WIDTH_M, HEIGHT_M, RESOLUTION_M)
    block = canvas.block

    def door_in_horizontal_wall(x: float, y: float) -> None:
        canvas.clear(x, y, x + DOOR_M, y + WALL_M)

    def door_in_vertical_wall(x: float, y: float) -> None:
        canvas.clear(x, y, x + WALL_M, y + DOOR_M)

    canvas.outer_walls(WALL_M)
    # Main corridor y 13.6 .. 15.6 between walls at 13.4 and 15.6.
    south_wall, north_wall = 13.4, 15.6
    block(0, south_wall, WIDTH_M, south_wall + WALL_M)
    block(0, north_wall, WIDTH_M, north_wall + WALL_M)
    # Cross corridor x 28 .. 30 to the south: walls at 27.8 and 30, open onto the corridor.
    block(27.8, 0, 28.0, south_wall)
    block(30.0, 0, 30.2, south_wall)
    canvas.clear(28.0, south_wall, 30.0, south_wall + WALL_M)
    # North-west: six cellular offices, 4 m wide, x 0 .. 24.
    for x in np.arange(4.0, 24.0 + 0.1, 4.0):
        block(x - WALL_M / 2, north_wall, x + WALL_M / 2, HEIGHT_M)
    for x in np.arange(0.0, 24.0, 4.0):
        door_in_horizontal_wall(x + 1.5, north_wall)
    # North-middle: open plan x 24 .. 48, one wide opening and columns on a 6 m grid.
    block(48.0 - WALL_M / 2, north_wall, 48.0 + WALL_M / 2, HEIGHT_M)
    canvas.clear(30.0, north_wall, 42.0, north_wall + WALL_M)  # 12 m open front
    for cx in (30.0, 36.0, 42.0):
        for cy in (20.0, 26.0):
            block(cx - 0.2, cy - 0.2, cx + 0.2, cy + 0.2)
    # North-east: two meeting rooms x 48 .. 60, split at y 23.
    block(48.0, 23.0 - WALL_M / 2, WIDTH_M, 23.0 + WALL_M / 2)
    door_in_horizontal_wall(52.0, north_wall)
    door_in_vertical_wall(48.0 - WALL_M / 2, 25.0)  # upper room, from the open plan
    # South-west: three labs x 0 .. 27.8, walls at 9.2 and 18.5.
    for x in (9.2, 18.5):
        block(x - WALL_M / 2, 0, x + WALL_M / 2, south_wall)
    for x in (4.0, 13.5, 22.5):
        door_in_horizontal_wall(x, south_wall)
    # South-east: a store x 30.2 .. 60 with four rows of shelving, open from the cross corridor.
    door_in_vertical_wall(30.0, 6.0)
    canvas.clear(30.0, 9.0, 30.2, 11.0)
    for y in (2.5, 5.5, 8.5, 11.0):
        block(34.0, y, 56.0, y + 0.6)
    return canvas.state


def floor_route() -> PathSpec:
    return PathSpec(
        waypoints=[
            Waypoint(14.0, 6.0, weight=3.0, radius_m=1.5, label="lab docking station"),
            Waypoint(14.0, 14.6, label="main corridor"),
            Waypoint(27.0, 18.0, label="open plan, west"),
            Waypoint(45.0, 28.0),
            Waypoint(45.0, 17.5, label="open plan, east"),
            Waypoint(54.0, 19.5, label="meeting room"),
            Waypoint(29.0, 14.6),
            Waypoint(29.0, 7.0, label="cross corridor"),
            Waypoint(45.0, 4.0, weight=2.0, radius_m=2.0, label="store aisle"),
            Waypoint(45.0, 10.0, weight=2.0, radius_m=2.0),
        ],
        sample_spacing_m=0.1,
        weight_radius_m=0.5,
        default_weight=1.0,
        clearance_m=0.3,
    )


def main(out_dir: Path = HERE) -> None:
    plan = floor_plan_from_grid(floor_grid(), RESOLUTION_M, (0.0, 0.0))
    write_ros_map(plan, out_dir / "floor.yaml")
    save_path(floor_route(), out_dir / "floor-route.yaml")


if __name__ == "__main__":
    main()
