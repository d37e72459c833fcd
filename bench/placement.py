"""`make bench-placement`: the placement paper's Fig. 5 side by side with ours.

    python -m bench.placement [--maps 100] [--bf-maps 5] [--sweep-max 16] [--exact-maps 5]

Every size is configurable (also via the environment: BEACONNAV_BENCH_MAPS, _BF_MAPS,
_SWEEP_MAX, _EXACT_MAPS) so a reduced run is quick; the defaults are the paper's 100 maps.
Results go to bench/results/placement.md (written atomically at the end).

Sections:
1. Fig. 5(d): random maps, 3 beacons. The optimum comes from our exact enumeration on every
   map; the paper-faithful BF (plain objective over every triple) runs on the first
   ``--bf-maps`` maps only, because it takes minutes per map (that is the ratio's other side).
2. Fig. 5(b)/(c): utility and runtime as the beacon count goes 1 → ``--sweep-max`` on one map.
3. Single-beacon move evaluations per second (delta evaluator, all n × k swaps at once).
4. Exact solver for 8 and 16–20 beacons: time, bound, gap.
"""

from __future__ import annotations

import argparse
import logging
import os
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from beaconnav.maps.random_map import RandomMapSpec, generate_random_map
from beaconnav.placement.build import build_problem
from beaconnav.placement.problem import PlacementProblem
from beaconnav.placement.search import solve
from beaconnav.placement.search.compiled import compile_problem
from beaconnav.placement.search.delta import SwapState
from beaconnav.placement.search.paper import random_placement
from bench.machine import machine
from bench.notes import write_results
from tests.host.placement.support import random_problem

log = logging.getLogger("bench.placement")

RESULTS = Path(__file__).parent / "results" / "placement.md"
PAPER_5D = {  # algorithm: (runtime s, sigma, fraction of optimum, sigma)
    "bf": (403.085, 420.68, 1.000, 0.000),
    "hc": (0.344, 0.127, 0.895, 0.083),
    "sa": (0.403, 0.151, 0.890, 0.077),
    "gh": (0.408, 0.156, 0.895, 0.079),
    "cd": (0.295, 0.107, 0.888, 0.082),
}
PAPER_HC_RUNTIME_S = 0.344


def _maps_source() -> tuple[str, Callable[[int], PlacementProblem]]:
    """Random hallway maps (``beaconnav.maps.random_map``) + build_problem."""

    def make(seed: int, spacing: float | None = None) -> PlacementProblem:
        spec = RandomMapSpec() if spacing is None else RandomMapSpec(sample_spacing_m=spacing)
        generated = generate_random_map(seed, spec)
        return build_problem(generated.plan, generated.path)

    return "beaconnav.maps.random_map.generate_random_map(seed) + build_problem (defaults)", make


@dataclass
class Stat:
    runtimes: list[float] = field(default_factory=list)
    fractions: list[float] = field(default_factory=list)

    def cell(self, values: Sequence[float], digits: int) -> str:
        if not values:
            return "–"
        sd = statistics.pstdev(values) if len(values) > 1 else 0.0
        return f"{statistics.fmean(values):.{digits}f} ({sd:.{digits}f})"


def fig5d(make: Callable[[int], PlacementProblem], n_maps: int, bf_maps: int) -> list[str]:
    algorithms = ["bf", "hc", "sa", "gh", "cd", "best", "exact"]
    stats = {a: Stat() for a in algorithms}
    sizes: list[tuple[int, int]] = []
    bf_checks: list[str] = []
    for seed in range(n_maps):
        problem = make(seed)
        sizes.append((problem.covers.shape[0], problem.covers.shape[1]))
        exact = solve(problem, 3, "exact", seed=seed)
        optimum = exact.utility
        stats["exact"].runtimes.append(exact.runtime_s)
        stats["exact"].fractions.append(1.0)
        for algorithm in ("hc", "sa", "gh", "cd", "best"):
            sol = solve(problem, 3, algorithm, seed=seed)
            stats[algorithm].runtimes.append(sol.runtime_s)
            stats[algorithm].fractions.append(sol.utility / optimum if optimum > 0 else 1.0)
        if seed < bf_maps:
            bf = solve(problem, 3, "bf", seed=seed)
            stats["bf"].runtimes.append(bf.runtime_s)
            stats["bf"].fractions.append(bf.utility / optimum if optimum > 0 else 1.0)
            bf_checks.append(
                f"map {seed}: paper-faithful BF {bf.runtime_s:.1f} s ({bf.evaluations} "
                f"evaluations) vs exact enumeration {exact.runtime_s:.3f} s, "
                f"utilities {bf.utility:.4f} / {exact.utility:.4f} "
                f"(speed-up ×{bf.runtime_s / max(exact.runtime_s, 1e-9):.0f})"
            )
        log.info(
            "map %d: k=%d s=%d optimum %.2f  best %.3f  hc %.3f",
            seed,
            *sizes[-1],
            optimum,
            stats["best"].fractions[-1],
            stats["hc"].fractions[-1],
        )
    ks = [k for k, _ in sizes]
    ss = [s for _, s in sizes]
    lines = [
        f"## Fig. 5(d): {n_maps} random maps, 3 beacons",
        "",
        f"Candidate poses per map: mean {statistics.fmean(ks):.0f} (min {min(ks)}, max {max(ks)});"
        f" path samples: mean {statistics.fmean(ss):.0f}. Fraction of optimum is against the "
        "certified optimum (exact enumeration) of the same map.",
        "",
        "| algorithm | runtime s (σ) ours | fraction of optimum (σ) ours | maps ≥ 0.99 "
        "| paper runtime s (σ) | paper fraction (σ) |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for a in algorithms:
        st = stats[a]
        paper = PAPER_5D.get(a)
        paper_rt = f"{paper[0]:.3f} ({paper[1]:.3f})" if paper else "–"
        paper_fr = f"{paper[2]:.3f} ({paper[3]:.3f})" if paper else "–"
        good = sum(f >= 0.99 for f in st.fractions)
        label = {"best": "best (ours)", "exact": "exact (ours)", "bf": "BF (paper-faithful)"}.get(
            a, a.upper() + " (paper-faithful)"
        )
        count = f"{good}/{len(st.fractions)}" if st.fractions else "–"
        lines.append(
            f"| {label} | {st.cell(st.runtimes, 3)} | {st.cell(st.fractions, 3)} | {count} "
            f"| {paper_rt} | {paper_fr} |"
        )
    lines += ["", f"BF ran on the first {min(bf_maps, n_maps)} map(s) only:", ""]
    lines += [f"- {c}" for c in bf_checks] or ["- (not run)"]
    best = stats["best"]
    lines += [
        "",
        f"Targets: best ≥ 0.99 of optimum on average → **{statistics.fmean(best.fractions):.4f}**; "
        f"at ≤ {PAPER_HC_RUNTIME_S} s (paper HC) → **{statistics.fmean(best.runtimes):.3f} s** "
        f"(max {max(best.runtimes):.3f} s). 3-beacon optimum ≤ 1 s per map → mean "
        f"**{statistics.fmean(stats['exact'].runtimes):.3f} s**, max "
        f"**{max(stats['exact'].runtimes):.3f} s**.",
        "",
    ]
    return lines


def sweep(make: Callable[[int], PlacementProblem], seed: int, n_max: int) -> list[str]:
    problem = make(seed)
    algorithms = ["hc", "sa", "cd", "gh", "best", "exact"]
    lines = [
        f"## Fig. 5(b)/(c): beacon count 1 → {n_max} on map {seed} "
        f"(k = {problem.covers.shape[0]}, s = {problem.covers.shape[1]})",
        "",
        "Utility (runtime s); exact also shows the proven upper bound and gap "
        "(time limit 60 s per n).",
        "",
        "| n | " + " | ".join(algorithms) + " | exact bound / gap |",
        "| --- | " + " | ".join("---" for _ in algorithms) + " | --- |",
    ]
    for n in range(1, n_max + 1):
        cells = []
        exact_note = "–"
        for a in algorithms:
            sol = solve(problem, n, a, seed=seed, time_limit_s=60.0 if a == "exact" else None)
            cells.append(f"{sol.utility:.2f} ({sol.runtime_s:.3f})")
            if a == "exact" and sol.upper_bound is not None:
                exact_note = f"{sol.upper_bound:.2f} / {sol.gap:.4f}"
        lines.append(f"| {n} | " + " | ".join(cells) + f" | {exact_note} |")
        log.info("sweep n=%d done", n)
    return [*lines, ""]


def move_rate(make_map: Callable[..., PlacementProblem] | None) -> list[str]:
    cases: list[tuple[str, PlacementProblem, bool]] = []
    synthetic = random_problem(0, 200, 2000)
    cases.append(("random_problem(0, k=200, s=2000), samples merged", synthetic, True))
    cases.append(("random_problem(0, k=200, s=2000), no merging", synthetic, False))
    if make_map is not None:
        fine = make_map(1, 0.01)
        label = (
            f"random map 1 at 0.01 m spacing (k={fine.covers.shape[0]}, s={fine.covers.shape[1]})"
        )
        cases.append((label + ", samples merged", fine, True))
        cases.append((label + ", no merging", fine, False))
    lines = [
        "## Single-beacon move evaluations per second",
        "",
        "All n × k swaps of a placement scored at once by the delta evaluator "
        "(`SwapState.swap_values`), repeated for 1 s; one core of a shared 2-core machine.",
        "",
        "| problem | compiled samples | n = 3 | n = 8 | n = 16 |",
        "| --- | --- | --- | --- | --- |",
    ]
    for label, problem, merge in cases:
        cp = compile_problem(problem, merge_samples=merge)
        rng = np.random.default_rng(0)
        rates = []
        for n in (3, 8, 16):
            state = SwapState(cp, random_placement(n, cp.location, rng))
            started = time.perf_counter()
            while time.perf_counter() - started < 1.0:
                state.swap_values()
            rates.append(state.evaluations / (time.perf_counter() - started))
        lines.append(
            f"| {label} | {cp.n_samples} | " + " | ".join(f"{r:.2e}" for r in rates) + " |"
        )
    paper_rate = 591 / 0.344
    lines += [
        "",
        f"For scale: the paper's HC did T = (200 − 3)·3 = 591 evaluations in 0.344 s "
        f"(≈ {paper_rate:.0f} /s).",
        "",
    ]
    return lines


def exact_times(make: Callable[[int], PlacementProblem], n_maps: int) -> list[str]:
    lines = [
        f"## Exact solver, maps 0..{n_maps - 1}",
        "",
        "MILP (HiGHS, one thread) for n ≥ 4 after merging samples; time limit 15 s for n = 8 "
        "and 60 s for n = 16 and 20. `best` is our heuristic for comparison.",
        "",
        "| map | n | k | time s | utility | upper bound | gap | proven | best utility (s) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for seed in range(n_maps):
        problem = make(seed)
        for n, limit in ((8, 15.0), (16, 60.0), (20, 60.0)):
            sol = solve(problem, n, "exact", seed=seed, time_limit_s=limit)
            best = solve(problem, n, "best", seed=seed)
            proven = sol.gap == 0.0
            lines.append(
                f"| {seed} | {n} | {problem.covers.shape[0]} | {sol.runtime_s:.2f} | "
                f"{sol.utility:.2f} | {sol.upper_bound:.2f} | {sol.gap:.4f} | "
                f"{'yes' if proven else 'no'} | {best.utility:.2f} ({best.runtime_s:.3f}) |"
            )
            log.info("exact map %d n=%d: %.2f s gap %.4f", seed, n, sol.runtime_s, sol.gap or 0)
    return [*lines, ""]


def _env_int(name: str, default: int) -> int:
    value = os.environ.get(f"BEACONNAV_BENCH_{name}")
    return int(value) if value else default


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.placement", description=__doc__)
    parser.add_argument("--maps", type=int, default=_env_int("MAPS", 100))
    parser.add_argument("--bf-maps", type=int, default=_env_int("BF_MAPS", 5))
    parser.add_argument("--sweep-max", type=int, default=_env_int("SWEEP_MAX", 16))
    parser.add_argument("--exact-maps", type=int, default=_env_int("EXACT_MAPS", 5))
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s", stream=sys.stderr)

    source, make = _maps_source()
    make_map = make if "random_map" in source else None
    started = time.perf_counter()
    lines = [
        "# Placement search benchmark (`make bench-placement`)",
        "",
        f"Maps: {source}. Run: maps={args.maps}, bf_maps={args.bf_maps}, "
        f"sweep_max={args.sweep_max}, exact_maps={args.exact_maps}; "
        f"Machine: {machine()}, shared with other work. Paper figures are from "
        "Allen et al., Fig. 5(d), as published (their hardware, their maps).",
        "",
    ]
    lines += fig5d(make, args.maps, args.bf_maps)
    lines += move_rate(make_map)
    lines += exact_times(make, args.exact_maps)
    lines += sweep(make, 0, args.sweep_max)
    lines.append(f"Total benchmark time {time.perf_counter() - started:.0f} s.")
    write_results(args.out, "\n".join(lines) + "\n")
    log.info("wrote %s", args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
