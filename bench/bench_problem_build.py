"""How long building a placement problem takes (map, route, candidates, coverage matrix).

Writes bench/results/problem_build.md. Median of repeated runs on this machine.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import TypeVar

from beaconnav.deployment import CoverageModel
from beaconnav.maps.mapio import load_map
from beaconnav.maps.paths import load_path, sample_path
from beaconnav.maps.random_map import generate_random_map
from beaconnav.placement.build import build_problem
from beaconnav.placement.candidates import corner_candidates
from bench.notes import write_results

ROOT = Path(__file__).resolve().parents[1]
T = TypeVar("T")


def timed(work: Callable[[], T], repeats: int = 5) -> tuple[T, float]:
    times = []
    result = work()
    for _ in range(repeats):
        start = time.perf_counter()
        result = work()
        times.append(time.perf_counter() - start)
    return result, statistics.median(times)


def main() -> None:
    lines = [
        "# Placement problem build time",
        "",
        "Median of 5 runs. k = candidate poses, s = path samples.",
        "",
        "| input | k | s | route + sample | candidates | coverage matrix |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    plan = load_map(ROOT / "examples/office/office.yaml")
    spec = load_path(ROOT / "examples/office/office-route.yaml")
    for spacing, orientations in ((0.1, 16), (0.02, 16), (0.1, 64)):
        model = CoverageModel(sample_spacing_m=spacing, orientations=orientations)
        path_spec = replace(spec, sample_spacing_m=spacing)
        sampled, t_route = timed(lambda ps=path_spec: sample_path(plan, ps))
        cands, t_cand = timed(lambda o=orientations: corner_candidates(plan, o))
        problem, t_cov = timed(lambda m=model, s=sampled, c=cands: build_problem(plan, s, m, c))
        lines.append(
            f"| office, {spacing} m spacing, {orientations} headings | {problem.k} | {problem.s} "
            f"| {t_route * 1e3:.0f} ms | {t_cand * 1e3:.0f} ms | {t_cov * 1e3:.0f} ms |"
        )
    totals, ks, ss = [], [], []
    for seed in range(20):

        def full(seed: int = seed) -> object:
            generated = generate_random_map(seed)
            return build_problem(generated.plan, generated.path, CoverageModel())

        problem, elapsed = timed(full, 3)
        ks.append(problem.k)
        ss.append(problem.s)
        totals.append(elapsed)
    lines += [
        "",
        f"Random maps (seeds 0-19), generate + route + candidates + coverage: median "
        f"{statistics.median(totals) * 1e3:.0f} ms, max {max(totals) * 1e3:.0f} ms; "
        f"k {min(ks)}..{max(ks)} (mean {statistics.mean(ks):.0f}), "
        f"s {min(ss)}..{max(ss)} (mean {statistics.mean(ss):.0f}).",
        "",
    ]
    out = ROOT / "bench/results/problem_build.md"
    write_results(out, "\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
