"""A site (a building or a campus): floors with a map and a route each, and a beacon budget.

The site file (``beaconnav/schemas/site.schema.json``)::

    format: beaconnav-site
    version: 1
    name: campus
    beacons: 40              # a global budget, split across the floors that give none
    floors:
      - {name: ground, map: ground.yaml, path: ground-route.yaml}
      - {name: first, map: first.yaml, path: first-route.yaml, beacons: 8}   # its own budget

Paths are relative to the site file. Every floor needs a budget: its own ``beacons``, or a
share of the global one (at least one beacon each).

**Splitting a global budget** (:func:`split_budget`): with ``U_f(b)`` the utility of floor
``f``'s placement of ``b`` beacons (every ``b`` from 1 up to what the floor can use, each
solved as one task on the engine), the split maximises ``sum_f U_f(b_f)`` subject to
``sum_f b_f <= B`` and ``b_f >= 1``: a knapsack, solved exactly by dynamic programming over
floors. The floors are independent (a beacon hears one floor's samples only), so the site's
utility is the sum of its floors' and the split is optimal for the solved ``U_f``; with
``--algorithm exact`` they are the optima, so the split is the site's optimum. The same DP
over the floors' upper bounds bounds the site (each floor's bound holds for its own ``b``,
and every split is one of the DP's choices), so the site answer carries a gap.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from beaconnav.errors import BeaconnavError
from beaconnav.yamlio import load_located_yaml, validate


@dataclass(frozen=True)
class SiteFloor:
    name: str
    map_file: Path
    path_file: Path
    candidates_file: Path | None
    beacons: int | None  # its own budget, or None: a share of the site's


@dataclass(frozen=True)
class Site:
    name: str
    floors: list[SiteFloor]
    beacons: int | None  # the global budget
    source: Path

    @property
    def sharing(self) -> list[int]:
        """Indices of the floors that share the global budget."""
        return [i for i, floor in enumerate(self.floors) if floor.beacons is None]

    @property
    def shared_budget(self) -> int:
        """What the global budget leaves for the sharing floors."""
        own = sum(floor.beacons or 0 for floor in self.floors)
        return (self.beacons or 0) - own


def schema() -> dict[str, Any]:
    import json

    text = resources.files("beaconnav").joinpath("schemas/site.schema.json").read_text()
    result: dict[str, Any] = json.loads(text)
    return result


def load_site(path: str | Path) -> Site:
    """Read and check a site file: schema, unique floor names, every file there, budgets that
    give every floor at least one beacon. Errors name the file, line and field."""
    located = load_located_yaml(path, "site file")
    validate(located, schema())
    data = located.data
    base = Path(path).parent
    floors: list[SiteFloor] = []
    seen: set[str] = set()
    for index, entry in enumerate(data["floors"]):
        name = str(entry["name"])
        if name in seen:
            raise located.error(("floors", index, "name"), f"floor name {name!r} is used twice")
        seen.add(name)
        files: dict[str, Path | None] = {}
        for key in ("map", "path", "candidates"):
            if key not in entry:
                files[key] = None
                continue
            file = base / str(entry[key])
            if not file.is_file():
                raise located.error(
                    ("floors", index, key),
                    f"field floors[{index}].{key}: floor {name!r}: {entry[key]} does not exist",
                )
            files[key] = file
        map_file, path_file = files["map"], files["path"]
        assert map_file is not None and path_file is not None  # required by the schema
        beacons = entry.get("beacons")
        floors.append(
            SiteFloor(
                name,
                map_file,
                path_file,
                files["candidates"],
                None if beacons is None else int(beacons),
            )
        )
    site = Site(str(data.get("name", Path(path).stem)), floors, data.get("beacons"), Path(path))
    sharing = site.sharing
    if sharing and site.beacons is None:
        floor = floors[sharing[0]]
        raise located.error(
            ("floors", sharing[0]),
            f"floor {floor.name!r} has no beacons and the site no global budget (give "
            "floors[].beacons or a top-level beacons)",
        )
    if site.beacons is not None:
        if not sharing:
            raise located.error(
                ("beacons",), "every floor has its own beacons: the global budget would be unused"
            )
        if site.shared_budget < len(sharing):
            own = sum(f.beacons or 0 for f in floors)
            raise located.error(
                ("beacons",),
                f"field beacons: {site.beacons} beacons cannot give each of the "
                f"{len(sharing)} floors without a budget of their own at least one"
                + (f" (the others take {own})" if own else ""),
            )
    return site


def split_budget(values: list[dict[int, float]], budget: int) -> tuple[list[int], float]:
    """The split ``b_f >= 1``, ``sum b_f <= budget`` maximising ``sum_f values[f][b_f]``
    (exact DP over floors); ``values[f]`` maps each budget solved for floor f to its value.
    Returns (b per floor, the maximum)."""
    n = len(values)
    if n == 0:
        return [], 0.0
    if budget < n:
        raise BeaconnavError(f"{budget} beacons cannot give each of {n} floors at least one")
    # best[f][c]: max value of floors f.. with c beacons left (c from 0..budget)
    neg = -math.inf
    best = [[neg] * (budget + 1) for _ in range(n + 1)]
    pick = [[0] * (budget + 1) for _ in range(n)]
    best[n] = [0.0] * (budget + 1)
    for f in range(n - 1, -1, -1):
        for c in range(budget + 1):
            for b, value in values[f].items():
                if 1 <= b <= c and best[f + 1][c - b] > neg:
                    total = value + best[f + 1][c - b]
                    if total > best[f][c]:
                        best[f][c], pick[f][c] = total, b
    if best[0][budget] == neg:
        raise BeaconnavError("no split of the budget gives every floor a solved placement")
    split: list[int] = []
    left = budget
    for f in range(n):
        split.append(pick[f][left])
        left -= pick[f][left]
    return split, float(best[0][budget])
