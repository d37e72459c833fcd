"""`make bench-papers`: the three papers' headline findings regenerated next to their numbers.

    python -m bench.papers [--runs 100] [--sensors 5,7,...,25] [--iterations 1500]

One report, bench/results/papers.md (written atomically at the end), plots in
bench/results/papers/. Every number in the report is computed here, by the project's code
(beaconnav.geometry.anchors, beaconnav.placement.lattice, beaconnav.placement.mobility,
beaconnav.localize.lateration.area_centroid); the paper's numbers are quoted beside them.
Seeded: a re-run gives the same numbers.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from beaconnav.deployment import Beacon, CoverageModel, Deployment, save_deployment
from beaconnav.geometry import DiscCoverage
from beaconnav.geometry.anchors import (
    crb_m,
    flip_uncertainty,
    gdop,
    mass_spring,
    noise_resilience,
    orthocenter,
)
from beaconnav.localize.coverage import BeaconTable, Visibility
from beaconnav.localize.lateration import area_centroid
from beaconnav.localize.maps import BoxMap
from beaconnav.placement.grid_render import write_grid_png
from beaconnav.placement.lattice import (
    SECOND_LAYER_OFFSETS,
    hexagon_expected_area,
    prune_redundant,
    tla_count_formula,
    triangular_lattice,
)
from beaconnav.placement.layers import anchor_layer, flip_risk_zones
from beaconnav.placement.mobility.heatmap import HeatMap, route_heatmap, save_heatmap, sensor_field
from beaconnav.placement.mobility.minmax import (
    anneal,
    lattice_start,
    minmax_value,
    positioning_error,
    route_problem,
    uniform_grid,
)
from beaconnav.placement.mobility.scenario import Scenario, load_scenario
from bench.machine import machine
from bench.notes import write_results

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "bench" / "results"
PLOTS = RESULTS / "papers"
WARD = ROOT / "examples" / "ward" / "ward-scenario.yaml"
SQRT3 = math.sqrt(3.0)


def _plt():  # type: ignore[no-untyped-def]
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    return plt


def _save(figure, name: str) -> str:  # type: ignore[no-untyped-def]
    import io

    buffer = io.BytesIO()
    figure.tight_layout()
    figure.savefig(buffer, format="png", dpi=100)
    _plt().close(figure)
    from beaconnav.fileio import write_bytes_atomic

    write_bytes_atomic(PLOTS / name, buffer.getvalue())
    return f"papers/{name}"


# ---------------------------------------------------------------------------- lattice paper
def lattice_section(runs: int, nodes: int) -> list[str]:
    lines = ["## 1. Triangular lattices and area localisation (Lasla et al., ICC 2015)", ""]
    box = (0.0, 0.0, 100.0, 100.0)
    r = 10.0
    formula = tla_count_formula(100.0, 100.0, r)
    per_factor = math.ceil(100.0 / (SQRT3 * r)) * math.ceil(100.0 / (1.5 * r))
    corner = triangular_lattice(box, r)
    grid_gap = _uncovered_share(_columns_by_rows(box, r), box, r)
    counts = []
    best_offset = (0.0, 0.0)
    best_count = 10**9
    for ox in np.linspace(0.0, SQRT3 * r, 8, endpoint=False):
        for oy in np.linspace(0.0, 3.0 * r, 12, endpoint=False):
            pruned = prune_redundant(triangular_lattice(box, r, (ox, oy)), box, r)
            counts.append(len(pruned))
            if len(pruned) < best_count:
                best_count, best_offset = len(pruned), (float(ox), float(oy))
    lines += [
        "### 1-TLA anchor count, 100 m x 100 m, R = 10 m",
        "",
        "| quantity | ours | paper |",
        "| --- | --- | --- |",
        f"| m = ceil(2LW / (3 sqrt3 R^2)), eq. (1) | **{formula}** | 39 (the formula) |",
        f"| whole columns x whole rows, ceil(L/(sqrt3 R)) x ceil(W/(1.5 R)) | **{per_factor}**"
        ' | "about 42" (simulation) |',
        f"| lattice points whose hexagon cell meets the square (origin at a corner) | "
        f"{len(corner)} | - |",
        f"| covering layout after dropping redundant discs, best of {len(counts)} lattice "
        f"offsets (worst) | **{best_count}** ({max(counts)}) | - |",
        "",
        "Why they differ: eq. (1) divides the area by one lattice cell (a hexagon of side R, "
        f"3 sqrt3/2 R^2 = {1.5 * SQRT3 * r * r:.1f} m^2), as if cells could be cut at the "
        "border. A lattice that really covers the square also needs the discs whose cells "
        f'stick out over the four edges. The paper\'s "about 42" matches rounding columns and '
        f"rows up separately ({math.ceil(100 / (SQRT3 * r))} x {math.ceil(100 / (1.5 * r))} = "
        f"{per_factor}); that layout (rows from the bottom edge, odd rows shifted by half a "
        f"side) leaves {100 * grid_gap:.1f} % of the square uncovered (R/20 raster), so a "
        f"layout with no gap needs {best_count} or more, depending on the offset.",
        "",
    ]
    rng = np.random.default_rng(13)
    three, three_pieces = hexagon_expected_area(SECOND_LAYER_OFFSETS["three"], 1.0, 400_000, rng)
    four, four_pieces = hexagon_expected_area(SECOND_LAYER_OFFSETS["four"], 1.0, 400_000, rng)
    lines += [
        "### 2-TLA: E[X] in the hexagon approximation (pieces measured by 400 000 samples)",
        "",
        "| second layer | pieces (R^2) | E[X] ours (R^2) | E[X] paper |",
        "| --- | --- | --- | --- |",
        f"| shift (0, R): three equal parts | {', '.join(f'{p:.4f}' for p in three_pieces)} | "
        f"**{three:.4f}** | sqrt3/2 = {SQRT3 / 2:.4f} (eq. 3) |",
        f"| shift (0, 1.5R): four parts | {', '.join(f'{p:.4f}' for p in four_pieces)} | "
        f"**{four:.4f}** | 13/(8 sqrt3) = {13 / (8 * SQRT3):.4f} (eq. 4); pieces 5sqrt3/8 = "
        f"{5 * SQRT3 / 8:.4f}, sqrt3/8 = {SQRT3 / 8:.4f} |",
        "",
    ]
    lines += _residence_simulation(box, r, runs, nodes, best_offset)
    return lines


def _columns_by_rows(box: tuple[float, float, float, float], r: float) -> np.ndarray:
    """ceil(L / (sqrt3 R)) x ceil(W / (1.5 R)) lattice points: whole columns and rows from the
    lower-left corner, every other row shifted by half a side."""
    cols = math.ceil((box[2] - box[0]) / (SQRT3 * r))
    rows = math.ceil((box[3] - box[1]) / (1.5 * r))
    points = [
        (box[0] + (c + 0.5 * (row % 2)) * SQRT3 * r, box[1] + row * 1.5 * r)
        for row in range(rows)
        for c in range(cols)
    ]
    return np.asarray(points, dtype=np.float64)


def _uncovered_share(points: np.ndarray, box: tuple[float, float, float, float], r: float) -> float:
    """Share of an R/20 raster of ``box`` no disc of radius ``r`` around ``points`` covers."""
    step = r / 20.0
    xs = np.arange(box[0] + step / 2, box[2], step)
    ys = np.arange(box[1] + step / 2, box[3], step)
    grid = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    covered = np.zeros(len(grid), dtype=bool)
    for x, y in points:
        covered |= (grid[:, 0] - x) ** 2 + (grid[:, 1] - y) ** 2 <= r * r
    return float(np.mean(~covered))


def _residence_simulation(
    box: tuple[float, float, float, float],
    r: float,
    runs: int,
    nodes: int,
    offset: tuple[float, float],
) -> list[str]:
    patterns: list[tuple[str, tuple[float, float], str]] = [
        ("(a) three equal parts, shift (0, R)", SECOND_LAYER_OFFSETS["three"], "0.8 / 3.0"),
        ("(b) four parts, shift (0, 1.5R)", SECOND_LAYER_OFFSETS["four"], "0.92 / 3.17"),
        ("(c) arbitrary shift (0.3 sqrt3 R, 0.4R)", (0.3 * SQRT3, 0.4), "0.99 / 5.02"),
    ]
    cell_m = 0.5
    area = BoxMap(*box)
    rows = []
    orders: list[tuple[float, float]] = []
    started = time.perf_counter()
    for label, shift, paper in patterns:
        first = prune_redundant(triangular_lattice(box, r, offset), box, r)
        second_offset = (offset[0] + shift[0] * r, offset[1] + shift[1] * r)
        second = prune_redundant(triangular_lattice(box, r, second_offset), box, r)
        anchors = np.concatenate([first, second])
        deployment = Deployment(
            beacons=[
                Beacon(id=i, x=float(x), y=float(y), theta_deg=0.0)
                for i, (x, y) in enumerate(anchors)
            ],
            model=CoverageModel(coverage="disc", max_range_m=r),
        )
        visibility = Visibility(BeaconTable.from_deployment(deployment), area, cell_m=cell_m)
        shape = DiscCoverage(max_range_m=r)
        rng = np.random.default_rng(2015)
        cache: dict[tuple[tuple[int, ...], bool], float] = {}
        means = {False: [], True: []}  # type: dict[bool, list[float]]
        spreads = {False: [], True: []}  # type: dict[bool, list[float]]
        for _run in range(runs):
            points = rng.uniform([box[0], box[1]], [box[2], box[3]], size=(nodes, 2))
            heard = np.stack([shape.covers(a, 0.0, points) for a in anchors], axis=1)
            for exclusive in (False, True):
                areas = []
                for row in heard:
                    key = (tuple(np.flatnonzero(row).tolist()), exclusive)
                    if key not in cache:
                        missed = np.flatnonzero(~row).tolist() if exclusive else []
                        result = area_centroid(visibility, key[0], missed, area, cell_m)
                        cache[key] = math.nan if result is None else result.area_m2
                    areas.append(cache[key])
                values = np.asarray(areas)
                means[exclusive].append(float(np.nanmean(values)))
                spreads[exclusive].append(float(np.nanstd(values)))
        orders.append((float(np.mean(means[False])), float(np.mean(means[True]))))
        rows.append(
            f"| {label} | {len(first)} + {len(second)} | "
            f"{np.mean(means[False]):.1f} m^2 = **{np.mean(means[False]) / r**2:.3f} R^2** / "
            f"{np.mean(spreads[False]):.1f} m^2 | "
            f"{np.mean(means[True]):.1f} m^2 = **{np.mean(means[True]) / r**2:.3f} R^2** / "
            f"{np.mean(spreads[True]):.1f} m^2 | {paper} |"
        )
    elapsed = time.perf_counter() - started
    heard_mu = [mu for mu, _ in orders]
    exclusive_mu = [mu for _, mu in orders]
    ordering = "The ordering (a) < (b) < (c) of the paper holds for " + (
        "both columns."
        if heard_mu == sorted(heard_mu) and exclusive_mu == sorted(exclusive_mu)
        else "the heard-discs column only."
        if heard_mu == sorted(heard_mu)
        else "the heard-and-not-heard column only."
        if exclusive_mu == sorted(exclusive_mu)
        else "neither column."
    )
    return [
        f"### Simulation: 100 m x 100 m, R = {r:g} m, {nodes} nodes, {runs} runs (Fig. 7)",
        "",
        "Residence area of each node = the region every heard disc covers (the circle-based "
        "estimator, `localize.lateration.area_centroid`, on a "
        f"{cell_m:g} m raster, clipped to the square); mean and standard deviation over the "
        "nodes, averaged over the runs. Second column: also excluding the discs *not* heard "
        "(the partition cell Theorem 1 is about).",
        "",
        "| 2-TLA pattern | anchors (layer 1 + 2) | heard discs: mu / sigma | heard and not "
        "heard: mu / sigma | paper mu / sigma |",
        "| --- | --- | --- | --- | --- |",
        *rows,
        "",
        f"{ordering} The paper gives no unit for mu and sigma "
        "(sigma > mu rules out R^2 for sigma); we report m^2 and R^2. "
        f"Lattice offset of layer 1: ({offset[0]:.2f}, {offset[1]:.2f}) m. "
        f"({elapsed:.0f} s)",
        "",
    ]


# ---------------------------------------------------------------------------- resilience
def resilience_section() -> list[str]:
    lines = ["## 2. Geometric noise resilience (Dulman et al., MELT'08)", ""]
    a, b = np.array([0.0, -2.0]), np.array([0.0, 3.0])
    z = np.array([[-10.0, 0.0]])
    flip = float(flip_uncertainty(z, a, b)[0])
    xs = np.linspace(-30.0, 30.0, 601)
    grid = np.stack(np.meshgrid(xs, xs), axis=-1).reshape(-1, 2)
    nr = noise_resilience(np.repeat(z, len(grid), axis=0), grid, a, b)
    at_max = grid[nr >= flip - 1e-9]
    on_line_outside = np.all(np.abs(at_max[:, 1]) < 1e-9) and np.all(
        np.abs(at_max[:, 0]) >= 10.0 - 1e-9
    )
    where_max = (
        "all on the line (z, z') outside the segment"
        if on_line_outside
        else "NOT only on the line (z, z') outside the segment"
    )
    collinear = noise_resilience(
        np.repeat(z, 50, axis=0), np.stack([np.zeros(50), np.linspace(-40, 40, 50)], 1), a, b
    )
    plt = _plt()
    figure, axes = plt.subplots(figsize=(6, 5))
    image = axes.imshow(
        nr.reshape(len(xs), len(xs)), origin="lower", extent=(-30, 30, -30, 30), cmap="viridis"
    )
    axes.plot([0, 0], [-30, 30], "w--", linewidth=0.8)
    axes.scatter([a[0], b[0]], [a[1], b[1]], c="red", label="a1, a2")
    axes.scatter([-10, 10], [0, 0], c="white", edgecolors="black", label="z, z'")
    axes.set_title("nr_3 over the plane (paper Fig. 7), node at (-10, 0)")
    figure.colorbar(image, ax=axes, label="nr_3 (m)")
    axes.legend(loc="upper right")
    fig7 = _save(figure, "resilience-fig7.png")
    lines += [
        "### The noise-resilience metric nr_3 (Fig. 7: a1, a2 on the y axis, z = (-10, 0))",
        "",
        "| property | ours | paper |",
        "| --- | --- | --- |",
        f"| nr_3 for a3 on the line (a1, a2), 50 positions | max {collinear.max():.1e} m | 0 |",
        f"| max nr_3 over a 601 x 601 grid of a3 positions | {nr.max():.6f} m = abs(z - z') = "
        f"{flip:.6f} m | abs(z - z') |",
        f"| where the maximum is reached ({len(at_max)} grid points) | "
        f"{where_max} | on (-inf, z) and (z', inf) |",
        "",
        f"![nr_3]({fig7})",
        "",
    ]
    # CRB against the flip: anchors in a line through the node.
    line = np.array([[-3.0, 0.0], [1.0, 0.0], [4.0, 0.0]])
    on = np.array([[0.0, 0.0]])
    off = np.array([[0.0, 2.0]])
    lines += [
        "### CRB and GDOP against the flip (section 4): three anchors on y = 0",
        "",
        "| node | CRB (sigma = 1 cm + 0.2 % r) | GDOP | flip abs(z - z') |",
        "| --- | --- | --- | --- |",
        f"| (0, 0), on the anchors' line | {crb_m(on, line, 0.01, 0.002)[0]} | "
        f"{gdop(on, line)[0]} | {flip_uncertainty(on, line[0], line[1])[0]:.3f} m |",
        f"| (0, 2), off the line | {crb_m(off, line, 0.01, 0.002)[0]:.4f} m | "
        f"{gdop(off, line)[0]:.3f} | {flip_uncertainty(off, line[0], line[1])[0]:.3f} m |",
        "",
        (
            "The paper's point, reproduced: the CRB is infinite exactly where the node sits on "
            "the anchors' line (where the fix is unique, flip 0) and finite off it, where the "
            f"fix can jump {flip_uncertainty(off, line[0], line[1])[0]:.0f} m to the mirror "
            "image."
            if math.isinf(crb_m(on, line, 0.01, 0.002)[0])
            and math.isfinite(crb_m(off, line, 0.01, 0.002)[0])
            and flip_uncertainty(on, line[0], line[1])[0] < 1e-12
            else "NOT reproduced: the CRB is not infinite on the line / finite off it."
        ),
        "",
    ]
    # Single-node mass-spring.
    rng = np.random.default_rng(8)
    clean: list[float] = []
    collapsed: list[float] = []
    trajectories = []
    for trial in range(20):
        angles = np.sort(rng.uniform(0.0, 2.0 * math.pi, 3))
        radii = rng.uniform(0.5, 2.0, 3)
        start = np.stack([radii * np.cos(angles), radii * np.sin(angles)], axis=1)
        final, path = mass_spring([[0.0, 0.0]], start, steps=2000, gain=0.05)
        miss = float(np.hypot(*orthocenter(final)))
        if np.min(np.hypot(final[:, 0], final[:, 1])) < 1e-3:
            collapsed.append(miss)
        else:
            clean.append(miss)
        if trial < 3:
            trajectories.append(path)
    figure, axes = plt.subplots(figsize=(5, 5))
    for path in trajectories:
        for i in range(3):
            axes.plot(path[:, i, 0], path[:, i, 1], linewidth=0.8)
        final = path[-1]
        axes.fill(final[:, 0], final[:, 1], fill=False, edgecolor="black")
    axes.scatter([0], [0], c="red", zorder=5, label="node")
    axes.set_aspect("equal")
    axes.set_title("single-node mass-spring (paper Fig. 8)")
    axes.legend()
    fig8 = _save(figure, "resilience-fig8.png")
    off = ", ".join(f"{value:.3f}" for value in collapsed)
    lines += [
        "### Mass-spring anchor relaxation, one node (section 5.1, Fig. 8)",
        "",
        "20 random starts (anchors 0.5-2 m around the node at the origin), 2000 steps of gain "
        f"0.05. In {len(clean)} runs the anchors end around the node and the distance from the "
        f"node to the orthocenter of the final triangle is at most **{max(clean):.1e} m** "
        "(paper: the node ends at the orthocenter). In the other "
        f"{len(collapsed)} runs one anchor ends *on* the node (the paper's rule sends an anchor "
        "to z when its projection falls between z and z', and the other two then have no "
        f"reason to move): there the node is {off} m from the orthocenter. The paper does not "
        'mention this case ("behavior in special cases as when an anchor position overlaps '
        'the position of the node could be considered in more detail").',
        "",
        f"![mass-spring]({fig8})",
        "",
    ]
    # 200 nodes in the unit square.
    nodes = np.random.default_rng(2).uniform(0.0, 1.0, size=(200, 2))
    starts = [
        np.array([[0.3, 0.3], [0.7, 0.35], [0.5, 0.7]]),
        np.array([[0.2, 0.5], [0.6, 0.2], [0.6, 0.8]]),
        np.array([[0.4, 0.6], [0.45, 0.3], [0.75, 0.55]]),
    ]
    figure, axes = plt.subplots(figsize=(5, 5))
    axes.scatter(nodes[:, 0], nodes[:, 1], s=4, c="grey")
    rows = []
    spread: list[int] = []
    collapsed_starts: list[int] = []
    finals: list[np.ndarray] = []
    for index, start in enumerate(starts):
        final, path = mass_spring(nodes, start, steps=400, gain=0.05)
        before = np.minimum(start, 1.0 - start).min(axis=1).mean()
        after = np.minimum(final, 1.0 - final).min(axis=1).mean()
        size = max(float(np.hypot(*(final[i] - final[j]))) for i in range(3) for j in range(i))
        if size < 1e-3:
            collapsed_starts.append(index + 1)
        elif after < before:
            spread.append(index + 1)
            finals.append(final)
        rows.append(
            f"| {index + 1} | {np.round(start, 2).tolist()} | {np.round(final, 3).tolist()} | "
            f"{before:.3f} -> **{after:.3f}** |"
        )
        for i in range(3):
            axes.plot(path[:, i, 0], path[:, i, 1], linewidth=1.0)
        axes.fill(final[:, 0], final[:, 1], fill=False, edgecolor="black")
    axes.set_xlim(-0.05, 1.05)
    axes.set_ylim(-0.05, 1.05)
    axes.set_aspect("equal")
    axes.set_title("200 nodes, three starts (paper Fig. 9)")
    fig9 = _save(figure, "resilience-fig9.png")
    lines += [
        "### Mass-spring, 200 nodes in the unit square (section 5.2, Fig. 9)",
        "",
        "| start | anchors at the start | after 400 steps | mean distance to the square's edge |",
        "| --- | --- | --- | --- |",
        *rows,
        "",
        _fig9_text(spread, collapsed_starts, finals, len(starts)),
        "",
        f"![200 nodes]({fig9})",
        "",
    ]
    return lines


def _fig9_text(
    spread: list[int], collapsed: list[int], finals: list[np.ndarray], total: int
) -> str:
    """What the 200-node runs showed, from their numbers."""
    parts = []
    if spread:
        distinct = all(
            np.abs(finals[i] - finals[j]).max() > 1e-2 for i in range(len(finals)) for j in range(i)
        )
        parts.append(
            f"Start{'s' if len(spread) > 1 else ''} {', '.join(map(str, spread))}: as in the "
            "paper, the anchors move toward the boundary (the mean distance to the edge "
            "falls)"
            + (
                " and end in different configurations for different starts."
                if distinct and len(spread) > 1
                else "."
            )
        )
    if collapsed:
        parts.append(
            f"Start{'s' if len(collapsed) > 1 else ''} {', '.join(map(str, collapsed))}: all "
            "three anchors collapse onto one point, the degenerate end of the same rule as the "
            "single-node collapse above (the paper shows only starts that spread)."
        )
    rest = total - len(spread) - len(collapsed)
    if rest:
        parts.append(f"{rest} start(s) neither spread toward the boundary nor collapsed.")
    return " ".join(parts)


# ---------------------------------------------------------------------------- route paper
def route_section(sensors: Sequence[int], iterations: int, random_layouts: int) -> list[str]:
    lines = ["## 3. Route-based placement (Montelo & Chen)", ""]
    scenario = load_scenario(WARD)
    field = sensor_field(scenario)
    x0, y0, x1, y1 = scenario.plan.bounds
    width_m, height_m = x1 - x0, y1 - y0
    started = time.perf_counter()
    heat, _ = route_heatmap(scenario, field)
    heat_s = time.perf_counter() - started
    values = np.where(heat.navigable, heat.probability, np.nan)
    write_grid_png(
        scenario.plan,
        values,
        PLOTS / "route-heatmap.png",
        title=f"route heat map: {heat.trips} A* trips, dynamic obstacles per trip",
        label="P_i",
        colour_map="YlOrRd",
        clip_quantile=None,
        values_bounds=heat.bounds,
        polylines=[o.polygon for o in scenario.obstacles]
        + [a.polygon for a in scenario.dynamic_areas],
        points_xy=scenario.poi_xy,
    )
    problem = route_problem(scenario, field, heat)
    rows = []
    series: dict[str, list[float]] = {
        "optimised (SA, min-max)": [],
        "manual (uniform grid)": [],
        "random": [],
    }
    last_chosen = None
    for n in sensors:
        start = lattice_start(problem, n, scenario.sensors.range_m)
        result = anneal(problem, n, None, start, iterations, seed=n)
        grid = uniform_grid(problem, n)
        layout_rng = np.random.default_rng(1000 + n)
        randoms = [
            np.sort(layout_rng.choice(problem.m, n, replace=False)) for _ in range(random_layouts)
        ]

        def error(chosen: np.ndarray) -> float:
            return positioning_error(problem, chosen, np.random.default_rng(7), draws=20)

        e_opt, e_grid = error(result.chosen), error(grid)
        e_rand = float(np.mean([error(c) for c in randoms]))
        series["optimised (SA, min-max)"].append(e_opt)
        series["manual (uniform grid)"].append(e_grid)
        series["random"].append(e_rand)
        grid_score = minmax_value(problem, grid)
        rand_j = float(np.mean([minmax_value(problem, c).j_m for c in randoms]))
        rows.append(
            f"| {n} | **{e_opt:.2f}** | {e_grid:.2f} | {e_rand:.2f} | {result.score.j_m:.2f} "
            f"({result.score.uncovered}) | {grid_score.j_m:.2f} ({grid_score.uncovered}) | "
            f"{rand_j:.2f} |"
        )
        last_chosen = result.chosen
    plt = _plt()
    figure, axes = plt.subplots(figsize=(7, 4))
    for label, values_m in series.items():
        axes.plot(list(sensors), values_m, marker="o", label=label)
    axes.set_xlabel("sensors")
    axes.set_ylabel("mean positioning error on the routes (m)")
    axes.set_title("optimised vs manual vs random (paper Fig. 12)")
    axes.legend()
    axes.grid(alpha=0.3)
    fig12 = _save(figure, "route-fig12.png")
    if last_chosen is not None:
        write_grid_png(
            scenario.plan,
            values,
            PLOTS / "route-placed.png",
            title=f"{len(last_chosen)} sensors, min-max SA",
            label="P_i",
            colour_map="YlOrRd",
            clip_quantile=None,
            values_bounds=heat.bounds,
            points_xy=scenario.poi_xy,
            beacon_xy=problem.candidate_xy[last_chosen],
        )
    opt, grid_e, rand_e = (np.array(v) for v in series.values())
    full = [
        row.split(" |")[0].strip("| ") for row in rows if row.split("|")[5].strip().endswith("(0)")
    ]
    first_full = full[0] if full else "no count"
    short = [
        row.split(" |")[0].strip("| ")
        for row in rows
        if not row.split("|")[5].strip().endswith("(0)")
    ]
    beats_random = int(np.sum(opt < rand_e))
    beats_grid = [n for n, o, g in zip(sensors, opt, grid_e, strict=True) if o < g]
    lines += [
        f"Scenario `examples/ward/ward-scenario.yaml` ({width_m:g} m x {height_m:g} m ward, "
        f"{len(scenario.poi_xy)} points of interest, {len(scenario.obstacles)} static obstacles, "
        f"{len(scenario.dynamic_areas)} dynamic-obstacle areas), grid "
        f"{scenario.grid_m:g} m: {int(field.navigable.sum())} navigable cells, "
        f"{problem.m} candidate sensor locations; {heat.trips} trips ({heat.failed_trips} "
        f"without a route) in {heat_s:.1f} s. Sensors: r = {scenario.sensors.range_m:g} m, "
        f"P(detect) = exp(-{scenario.sensors.beta_per_m:g} d), obstacle transmission "
        f"{', '.join(sorted({f'{o.transmission:g}' for o in scenario.obstacles}))}, walls 0.",
        "",
        "![heat map](papers/route-heatmap.png)",
        "",
        "Positioning error: at every route cell (weighted by P_i) 20 draws of the detections, "
        "each sensor detecting with its p_ik; the fix is the cell of highest posterior "
        "(prior P_i, floored). Optimised: simulated annealing on J from the lattice start "
        f"({iterations} steps); manual: a uniform grid of the same count; random: mean of "
        f"{random_layouts} random layouts. J in metres, uncovered navigable cells in brackets.",
        "",
        "| sensors | error optimised (m) | manual | random | J optimised (uncovered) | J manual "
        "(uncovered) | J random |",
        "| --- | --- | --- | --- | --- | --- | --- |",
        *rows,
        "",
        f"![Fig. 12]({fig12})",
        "",
        f"What we get: optimised beats random at {beats_random} of {len(sensors)} sensor "
        f"counts and the uniform grid at {len(beats_grid)} ({', '.join(map(str, beats_grid))}). "
        "The paper: similar to manual for 5-8 sensors, better than manual from 9 to 20, "
        "manual better after 20, better than random everywhere. Our SA optimises J (the "
        "worst ambiguity), not the mean error the table shows, so the two need not move "
        "together. "
        + (
            f"Full coverage (constraint 6) is not reached with {', '.join(short)} sensors "
            "(uncovered cells in the J column); the uniform grid often leaves cells unheard "
            "(it ignores walls), the optimised layouts cover every cell from "
            f"{first_full} sensors on."
            if short
            else "Every optimised layout covers every navigable cell."
        ),
        "",
        "![placed](papers/route-placed.png)",
        "",
    ]
    return lines


def layers_section() -> list[str]:
    scenario = load_scenario(WARD)
    field = sensor_field(scenario)
    heat, _ = route_heatmap(scenario, field, trips=60)
    problem = route_problem(scenario, field, heat)
    result = anneal(problem, 10, None, lattice_start(problem, 10, scenario.sensors.range_m), 500, 3)
    beacon_xy = problem.candidate_xy[result.chosen]
    theta = np.zeros(len(beacon_xy))
    shape = DiscCoverage(max_range_m=scenario.sensors.range_m)
    lines = [
        "## 4. The layers on the ward (10 sensors from the route placement)",
        "",
        "`beaconnav evaluate --layer crb|gdop|resilience` draws these for any deployment.",
        "",
    ]
    for name, label in (("crb", "CRB (m)"), ("gdop", "GDOP"), ("resilience", "resilience (m)")):
        layer = anchor_layer(scenario.plan, beacon_xy, theta, shape, name, 0.01, 0.002)
        zones = (
            flip_risk_zones(scenario.plan, beacon_xy, theta, shape)
            if name == "resilience"
            else None
        )
        write_grid_png(
            scenario.plan,
            layer.values,
            PLOTS / f"layer-{name}.png",
            title=f"{name}" + (" (flip-risk zones hatched)" if zones else ""),
            label=label,
            beacon_xy=beacon_xy,
            zones=None if zones is None else zones.mask,
            colour_map="viridis_r" if name == "resilience" else "magma",
            clip_quantile=None if name == "resilience" else 0.95,
        )
        finite = layer.values[np.isfinite(layer.values)]
        extra = f", flip-risk zones {zones.area_m2:.1f} m^2" if zones else ""
        lines.append(
            f"- {name}: median {np.median(finite):.4g} over {finite.size} cells{extra}  "
            f"![{name}](papers/layer-{name}.png)"
        )
    lines.append("")
    lines += _sheet_lines(scenario, heat, beacon_xy)
    return lines


def _sheet_lines(scenario: Scenario, heat: HeatMap, beacon_xy: np.ndarray) -> list[str]:
    """The deployment sheet of the same 10 sensors, with the heat map from the deployment."""
    import shutil
    import subprocess
    import tempfile

    from beaconnav.sheet.model import build_sheet
    from beaconnav.sheet.render import render_pdf

    with tempfile.TemporaryDirectory() as scratch:
        work = Path(scratch)
        save_heatmap(heat, work / "heat.npz")
        deployment = Deployment(
            beacons=[
                Beacon(id=i + 1, x=float(x), y=float(y), theta_deg=0.0)
                for i, (x, y) in enumerate(beacon_xy)
            ],
            model=CoverageModel(coverage="disc", max_range_m=scenario.sensors.range_m),
            heatmap_file="heat.npz",
        )
        save_deployment(work / "deployment.yaml", deployment)
        sheet = build_sheet(work / "deployment.yaml", scenario.map_file)
        (work / "sheet.pdf").write_bytes(render_pdf(sheet))
        subprocess.run(
            ["pdftoppm", "-r", "70", "-f", "1", "-l", "1", "-png", "sheet.pdf", "page"],
            cwd=work,
            check=True,
        )
        shutil.copy(next(work.glob("page*.png")), PLOTS / "sheet-ward.png")
    assert sheet.heat is not None
    return [
        "### The deployment sheet of these sensors (`beaconnav sheet`)",
        "",
        f"The deployment names its heat map (`heatmap: {{file: heat.npz}}`, {sheet.heat.trips} "
        "trips); the sheet draws it under the plan with the flip-risk zones: "
        f"{sheet.flip_risk_area_m2:.1f} m^2 of floor at flip risk, holding "
        f"{100 * sheet.heat_at_flip_risk:.1f} % of the trips' visits.",
        "",
        "![sheet](papers/sheet-ward.png)",
        "",
    ]


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--runs", type=int, default=int(os.environ.get("BEACONNAV_BENCH_RUNS", 100))
    )
    parser.add_argument("--nodes", type=int, default=300)
    parser.add_argument("--sensors", default="5,7,9,11,13,15,17,19,21,23,25")
    parser.add_argument("--iterations", type=int, default=1500)
    parser.add_argument("--random-layouts", type=int, default=5)
    args = parser.parse_args(argv)
    sensors = [int(part) for part in args.sensors.split(",")]
    PLOTS.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    body: list[str] = []
    body += lattice_section(args.runs, args.nodes)
    body += resilience_section()
    body += route_section(sensors, args.iterations, args.random_layouts)
    body += layers_section()
    header = [
        "# The three papers, regenerated (`make bench-papers`)",
        "",
        f"Machine: {machine()}; {time.perf_counter() - started:.0f} s in all. "
        f"Command: `python -m bench.papers "
        f"--runs {args.runs} --nodes {args.nodes} --sensors {args.sensors} --iterations "
        f"{args.iterations}`. Ours in bold where a paper's number stands beside it.",
        "",
    ]
    write_results(RESULTS / "papers.md", "\n".join(header + body) + "\n")
    print(f"wrote {RESULTS / 'papers.md'}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
