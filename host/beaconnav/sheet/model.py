"""The numbers on a deployment sheet, computed once and rendered as HTML, PDF and CSV.

Hard errors (the sheet would be wrong): a beacon off the map or inside a wall, an id no radio
can address. Soft problems
become warning rows on the sheet: no well-conditioned pair of visible wall corners for the
tapes, a beam that starts into a wall, no mounting height.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from beaconnav._types import BoolArray
from beaconnav.deployment import Beacon, Deployment, Site, load_deployment
from beaconnav.errors import InputFileError
from beaconnav.geometry import DiscCoverage, TriangleCoverage, shape_for
from beaconnav.maps.floorplan import FloorPlan
from beaconnav.maps.mapio import load_map
from beaconnav.maps.paths import PathSpec
from beaconnav.placement.candidates import open_headings
from beaconnav.placement.inputs import deployment_candidates, load_inputs, problem_for
from beaconnav.placement.layers import flip_risk_zones
from beaconnav.placement.mobility.heatmap import HeatMap, load_heatmap
from beaconnav.sheet.analysis import RouteAnalysis, analyse_route
from beaconnav.sheet.bom import BomLine, deployment_bom
from beaconnav.sheet.orientation import Mounting, describe, facing_target, mounting_at
from beaconnav.sheet.tape import (
    LONG_TAPE_M,
    MAX_TAPE_M,
    MIN_ANGLE_DEG,
    TapePair,
    best_tape_pair,
)

#: A beacon this close to a map corner is mounted on it.
CORNER_MATCH_M = 0.01
#: What the sheet says when the deployment has no ``site`` section (the defaults live in
#: firmware/build_flags.py, not in the host package).
FIRMWARE_DEFAULT = "firmware default (firmware/build_flags.py)"


@dataclass(frozen=True)
class BeaconRow:
    beacon: Beacon
    mounting: Mounting
    words: str
    tapes: TapePair | None
    flash_pio: str
    warnings: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()

    @property
    def id(self) -> int:
        return self.beacon.id

    @property
    def theta_deg(self) -> float:
        return self.beacon.theta_deg % 360.0


@dataclass(frozen=True)
class Sheet:
    title: str
    deployment: Deployment
    deployment_file: Path
    plan: FloorPlan
    map_file: Path
    path_file: Path | None
    shape: TriangleCoverage | DiscCoverage
    rows: list[BeaconRow]
    route: RouteAnalysis | None
    path_spec: PathSpec | None
    radio_channel: str
    radio_address: str
    flash_robot: str
    bom: list[BomLine] | None
    bom_file: Path | None
    warnings: list[str] = field(default_factory=list)
    #: Cells (the map's grid) where three or more beacons are heard but range noise of three
    #: sigma could flip the fix to its mirror image (:func:`placement.layers.flip_risk_zones`).
    flip_risk: BoolArray | None = None
    flip_risk_area_m2: float = 0.0
    #: The route heat map (``beaconnav routes heatmap``: where trips go, P_i), drawn under the
    #: route, and the share of its visits that fall in flip-risk cells.
    heat: HeatMap | None = None
    heatmap_file: Path | None = None
    heat_at_flip_risk: float = 0.0

    @property
    def beacon_count(self) -> int:
        return len(self.rows)


#: Ids a PING can address (protocol/spec.yaml: 0 is no beacon, 255 every beacon).
RADIO_ID_RANGE = (1, 254)


def site_environment(site: Site) -> str:
    """The site's radio settings as firmware/build_flags.py reads them (empty: its defaults)."""
    parts = []
    if site.radio_channel is not None:
        parts.append(f"RADIO_CHANNEL={site.radio_channel}")
    if site.radio_address is not None:
        parts.append(f"RADIO_ADDRESS={site.radio_address}")
    return " ".join(parts)


def pio_flash_command(beacon_id: int, site: Site) -> str:
    """PlatformIO upload of the beacon image with its id and the site's radio settings
    (environment variables read by firmware/build_flags.py)."""
    env = " ".join(part for part in (f"BEACON_ID={beacon_id}", site_environment(site)) if part)
    return f"{env} pio run -e beacon -t upload"


def pio_robot_command(site: Site) -> str:
    env = site_environment(site)
    return f"{env} pio run -e robot -t upload" if env else "pio run -e robot -t upload"


def _check_on_floor(deployment: Deployment, source: Path, plan: FloorPlan) -> list[Mounting]:
    x0, y0, x1, y1 = plan.bounds
    mountings = []
    for index, beacon in enumerate(deployment.beacons):
        low, high = RADIO_ID_RANGE
        if not low <= beacon.id <= high:
            raise InputFileError(
                source,
                f"field beacons[{index}].id: beacon id {beacon.id} cannot be flashed into a "
                f"beacon (radio ids are {low}..{high})",
            )
        where = f"field beacons[{index}]: beacon {beacon.id} at ({beacon.x:g}, {beacon.y:g})"
        if not (x0 <= beacon.x <= x1 and y0 <= beacon.y <= y1):
            raise InputFileError(
                source,
                f"{where} is off the map {plan.name} (x {x0:g}..{x1:g}, y {y0:g}..{y1:g})",
            )
        mounting = mounting_at(plan, (beacon.x, beacon.y))
        if mounting.kind == "enclosed":
            raise InputFileError(
                source, f"{where} is inside a wall of {plan.name} (no free floor next to it)"
            )
        mountings.append(mounting)
    return mountings


def _row(
    beacon: Beacon,
    mounting: Mounting,
    plan: FloorPlan,
    shape: TriangleCoverage | DiscCoverage,
    path_spec: PathSpec | None,
    site: Site,
) -> BeaconRow:
    warnings: list[str] = []
    notes: list[str] = []
    target = None
    if path_spec is not None:
        target = facing_target(
            (beacon.x, beacon.y), beacon.theta_deg, path_spec.waypoints, shape, plan
        )
    words = describe(beacon.theta_deg, mounting, target)
    tapes = best_tape_pair(plan, (beacon.x, beacon.y))
    if tapes is None:
        tapes = best_tape_pair(plan, (beacon.x, beacon.y), LONG_TAPE_M)
        if tapes is not None:
            notes.append(f"no corner pair within {MAX_TAPE_M:g} m: these tapes need a long tape")
    if tapes is None:
        corner = _corner_at(plan, (beacon.x, beacon.y))
        where = (
            f"it sits on the wall corner at ({corner[0]:.2f}, {corner[1]:.2f}): find that "
            "corner on the plan"
            if corner is not None
            else "mark its position from the plan's grid instead"
        )
        warnings.append(
            f"no two wall corners within {LONG_TAPE_M:g} m are visible from this beacon at "
            f"{MIN_ANGLE_DEG:g}-{180 - MIN_ANGLE_DEG:g}° to each other; {where}"
        )
    elif tapes.mirror_in_free_space:
        mx, my = tapes.mirror_xy
        notes.append(
            f"the tapes' circles also cross at ({mx:.2f}, {my:.2f}) m, on open floor: "
            "use the crossing shown on the plan"
        )
    if shape.name == "triangle" and not bool(
        open_headings(plan, np.array([beacon.x, beacon.y]), np.array([beacon.theta_deg]))[0]
    ):
        warnings.append("the beam starts into a wall: check the heading")
    return BeaconRow(
        beacon=beacon,
        mounting=mounting,
        words=words,
        tapes=tapes,
        flash_pio=pio_flash_command(beacon.id, site),
        warnings=tuple(warnings),
        notes=tuple(notes),
    )


def _corner_at(plan: FloorPlan, xy: tuple[float, float]) -> tuple[float, float] | None:
    """The map corner the beacon is mounted on (within 1 cm), if any."""
    corners = np.asarray(plan.corner_xy, dtype=np.float64).reshape(-1, 2)
    if corners.shape[0] == 0:
        return None
    distance = np.hypot(corners[:, 0] - xy[0], corners[:, 1] - xy[1])
    nearest = int(np.argmin(distance))
    if distance[nearest] > CORNER_MATCH_M:
        return None
    return float(corners[nearest, 0]), float(corners[nearest, 1])


def resolve_path_file(deployment: Deployment, path_file: str | Path | None) -> Path | None:
    """``--path``, else the path the deployment was planned for (relative to its file)."""
    if path_file is not None:
        return Path(path_file)
    if deployment.path_file is None or deployment.source is None:
        return None
    candidate = (deployment.source.parent / deployment.path_file).resolve()
    return candidate if candidate.exists() else None


def resolve_heatmap_file(
    deployment: Deployment, heatmap_file: str | Path | None
) -> tuple[Path | None, str | None]:
    """``--heatmap``, else the heat map the deployment was weighted by (relative to its file),
    and a warning when the deployment names one that is not there."""
    if heatmap_file is not None:
        return Path(heatmap_file), None
    if deployment.heatmap_file is None or deployment.source is None:
        return None, None
    candidate = (deployment.source.parent / deployment.heatmap_file).resolve()
    if candidate.exists():
        return candidate, None
    return None, (
        f"the deployment was weighted by the heat map {deployment.heatmap_file}, which is not "
        "there: give --heatmap to draw it"
    )


def heat_share_in(heat: HeatMap, plan: FloorPlan, mask: BoolArray | None) -> float:
    """The share of the heat map's visits whose cell centre lies in a ``mask`` cell of ``plan``."""
    probability = heat.probability
    if mask is None or not np.any(probability):
        return 0.0
    rows, cols = np.nonzero(probability)
    x0, y0 = heat.origin_xy
    centres = np.stack([x0 + (cols + 0.5) * heat.grid_m, y0 + (rows + 0.5) * heat.grid_m], axis=1)
    inside = plan.in_bounds(centres)
    plan_rows, plan_cols = plan.world_to_cell(centres[inside])
    hit = mask[plan_rows, plan_cols]
    return float(probability[rows[inside][hit], cols[inside][hit]].sum())


def _check_heat_on_map(heat: HeatMap, source: Path, plan: FloorPlan) -> None:
    hx0, hy0, hx1, hy1 = heat.bounds
    x0, y0, x1, y1 = plan.bounds
    if hx1 <= x0 or hx0 >= x1 or hy1 <= y0 or hy0 >= y1:
        raise InputFileError(
            source,
            f"grid_m / origin_xy: the heat map covers x {hx0:g}..{hx1:g}, y {hy0:g}..{hy1:g}, "
            f"off the map {plan.name} (x {x0:g}..{x1:g}, y {y0:g}..{y1:g})",
        )


def build_sheet(
    deployment_file: str | Path,
    map_file: str | Path,
    path_file: str | Path | None = None,
    bom_file: Path | None = None,
    heatmap_file: str | Path | None = None,
) -> Sheet:
    source = Path(deployment_file)
    deployment = load_deployment(source)
    shape = shape_for(deployment.model)
    route_file = resolve_path_file(deployment, path_file)
    heat_file, heat_warning = resolve_heatmap_file(deployment, heatmap_file)
    heat = None if heat_file is None else load_heatmap(heat_file)
    route: RouteAnalysis | None = None
    path_spec: PathSpec | None = None
    if route_file is not None:
        inputs = load_inputs(
            map_file, route_file, deployment.model, deployment.model.sample_spacing_m
        )
        plan = inputs.plan
        mountings = _check_on_floor(deployment, source, plan)
        problem = problem_for(inputs, deployment_candidates(deployment, plan))
        route = analyse_route(deployment, inputs, problem)
        path_spec = inputs.spec
    else:
        plan = load_map(map_file)
        mountings = _check_on_floor(deployment, source, plan)
    if heat is not None and heat_file is not None:
        _check_heat_on_map(heat, heat_file, plan)
    rows = [
        _row(beacon, mounting, plan, shape, path_spec, deployment.site)
        for beacon, mounting in zip(deployment.beacons, mountings, strict=True)
    ]
    warnings = []
    if route_file is None:
        warnings.append(
            "no route: give --path (or plan the deployment with one) for coverage along it"
        )
    if all(row.beacon.height_m is None for row in rows):
        warnings.append(
            "no mounting heights in the deployment: the localiser takes each beacon to be at "
            "the robot receiver's height; mount them there or add height_m"
        )
    bom = None
    if bom_file is not None and bom_file.exists():
        bom = deployment_bom(bom_file, len(rows))
    else:
        warnings.append("no bill of materials: hardware/bom.csv not found (give --bom)")
    zones = flip_risk_zones(
        plan,
        np.array([[b.x, b.y] for b in deployment.beacons], dtype=np.float64),
        np.array([b.theta_deg for b in deployment.beacons], dtype=np.float64),
        shape,
    )
    if heat_warning is not None:
        warnings.append(heat_warning)
    site = deployment.site
    return Sheet(
        title=deployment.name or Path(map_file).stem,
        deployment=deployment,
        deployment_file=source,
        plan=plan,
        map_file=Path(map_file),
        path_file=route_file,
        shape=shape,
        rows=rows,
        route=route,
        path_spec=path_spec,
        radio_channel=(
            f"{site.radio_channel} ({2400 + site.radio_channel} MHz)"
            if site.radio_channel is not None
            else FIRMWARE_DEFAULT
        ),
        radio_address=site.radio_address if site.radio_address is not None else FIRMWARE_DEFAULT,
        flash_robot=pio_robot_command(site),
        bom=bom,
        bom_file=bom_file if bom is not None else None,
        warnings=warnings,
        flip_risk=zones.mask,
        flip_risk_area_m2=zones.area_m2,
        heat=heat,
        heatmap_file=heat_file,
        heat_at_flip_risk=0.0 if heat is None else heat_share_in(heat, plan, zones.mask),
    )


def fmt_m(value: float) -> str:
    return f"{value:.2f}"


def fmt_percent(value: float) -> str:
    return f"{100.0 * value:.1f} %"


def fmt_bound(value: float | None) -> str:
    if value is None or not math.isfinite(value):
        return "–"
    return f"{100.0 * value:.1f} cm"
