"""The warehouse generator: the same seed draws the same floor, aisles between rack rows with
corners to mount beacons on, docks on the south wall, and a route through every aisle."""

from __future__ import annotations

import numpy as np

from beaconnav.maps.floorplan import FREE
from beaconnav.maps.paths import sample_path
from beaconnav.maps.synthetic import WarehouseSpec, generate_warehouse

SMALL = WarehouseSpec(width_m=40.0, height_m=30.0, docks=3, trips=2, column_pitch_m=10.0)


def test_the_same_seed_draws_the_same_warehouse_and_another_seed_another() -> None:
    first, again, other = (generate_warehouse(s, SMALL) for s in (4, 4, 5))
    assert np.array_equal(first.plan.cell_state, again.plan.cell_state)
    assert first.path == again.path
    assert not np.array_equal(first.plan.cell_state, other.plan.cell_state)


def test_aisles_run_between_rack_rows_and_are_free_along_their_centre_line() -> None:
    warehouse = generate_warehouse(4, SMALL)
    plan = warehouse.plan
    assert len(warehouse.aisle_x_m) >= 4
    low, high = warehouse.rack_y_m
    for x in warehouse.aisle_x_m:
        col = round(x / plan.resolution_m)
        rows = slice(round(low / plan.resolution_m), round(high / plan.resolution_m))
        assert np.all(plan.cell_state[rows, col] == FREE), x
    # Rack segments are solid blocks with corners: many more mounting points than the hall's.
    assert plan.corner_xy.shape[0] > 20 * len(warehouse.aisle_x_m)


def test_the_route_serves_every_aisle_and_every_trip_starts_at_a_dock() -> None:
    warehouse = generate_warehouse(4, SMALL)
    labels = [w.label or "" for w in warehouse.path.waypoints]
    for number in range(1, len(warehouse.aisle_x_m) + 1):
        assert f"aisle {number}" in labels
    assert sum(label.startswith("pick") for label in labels) == SMALL.trips
    sampled = sample_path(warehouse.plan, warehouse.path)
    aisle_length_m = warehouse.rack_y_m[1] - warehouse.rack_y_m[0]
    assert sampled.length_m > len(warehouse.aisle_x_m) * aisle_length_m
