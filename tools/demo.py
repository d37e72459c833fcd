"""`make demo`: the main job on the bundled office example, end to end, into out/demo/.

1. plan where 8 beacons go for the robot's route (`beaconnav place`, its default objective:
   the robot's predicted worst position error along the route, with no stretch of route
   longer than 3 m unheard even with any one beacon dead, decided by the blind-stretch MILP;
   8 is what one robot board's CONFIG
   schedule holds) and picture the coverage classes along the route (`beaconnav evaluate`);
2. write the deployment sheet an installer carries (`beaconnav sheet`: sheet.html, sheet.pdf,
   beacons.csv);
3. three simulated runs of the robot driving the route (seeds 1-3) with noisy odometry and
   ranges, one dead beacon and outliers, each written as the host-link byte stream the robot
   board would send (`beaconnav simulate`), localised from those bytes with the particle
   filter (`beaconnav localize`) and scored against the truth and the posterior Cramer-Rao
   bound (`beaconnav score`);
4. the error at each waypoint over the three runs, as in the placement paper's Fig. 8, and a
   summary.md with the numbers and what each file is.

``--docs`` also refreshes the README's pictures in docs/images/ from this run (a browser
screenshot of sheet.html, the PDF's first page, the coverage, trajectory and waypoint plots).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import yaml

from beaconnav.cli import main as beaconnav

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "office"
OUT = ROOT / "out" / "demo"
DOCS_IMAGES = ROOT / "docs" / "images"
SEEDS = (1, 2, 3)
DEAD_BEACON = 3


def step(title: str, argv: list[str]) -> None:
    print(f"\n== {title}\n$ beaconnav {' '.join(argv)}", flush=True)
    started = time.perf_counter()
    status = beaconnav(argv)
    if status != 0:
        raise SystemExit(f"demo: `beaconnav {argv[0]}` failed with status {status}")
    print(f"   ({time.perf_counter() - started:.1f} s)", flush=True)


def relative(path: Path) -> str:
    try:
        return str(path.relative_to(ROOT))
    except ValueError:
        return str(path)


def waypoint_plot(path: Path, scores: dict[int, dict[str, Any]], labels: list[str]) -> None:
    """Error at each waypoint, one bar per run (the placement paper's Fig. 8)."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    figure, axes = plt.subplots(figsize=(8, 3.6), dpi=110)
    width = 0.8 / len(scores)
    for offset, (seed, score) in enumerate(sorted(scores.items())):
        indices = [w["waypoint"] for w in score["waypoints"] if w["error_m"] is not None]
        errors = [w["error_m"] for w in score["waypoints"] if w["error_m"] is not None]
        axes.bar(
            [i + (offset - (len(scores) - 1) / 2) * width for i in indices],
            errors,
            width=width,
            label=f"run {seed}",
        )
    axes.set_xticks(range(len(labels)), labels, fontsize=8)
    axes.set_xlabel("waypoint")
    axes.set_ylabel("error (m)")
    axes.set_title(
        "Error at each waypoint: distance from the waypoint to where the robot believed it was",
        fontsize=9,
    )
    axes.legend(fontsize=8)
    axes.grid(axis="y", color="0.9")
    figure.tight_layout()
    figure.savefig(path)
    plt.close(figure)


def worst_loss_text(totals: dict[str, Any]) -> str:
    worst = (totals.get("route") or {}).get("worst_single_beacon_loss")
    if worst is None:
        return "worst single-beacon loss: n/a"
    route = totals["route"]
    return (
        f"losing beacon {worst['beacon_id']} would hurt most: {worst['longest_blind_m']:.1f} m "
        f"unheard (now {route['longest_blind_m']:.1f} m), predicted worst error "
        f"{100 * worst['predicted_worst_error_m']:.1f} cm "
        f"(now {100 * route['predicted_worst_error_m']:.1f} cm)"
    )


def route_text(score: dict[str, Any]) -> str:
    route = score.get("route")
    if route is None:
        return f"placement paper's objective: utility {score['utility']:.3f}"
    return (
        f"route objective: predicted worst error {100 * route['worst_m']:.1f} cm, "
        f"longest stretch without a range {route['longest_blind_m']:.2f} m"
    )


def summary_text(
    deployment: dict[str, Any], scores: dict[int, dict[str, Any]], totals: dict[str, Any]
) -> str:
    fractions = deployment["score"]["class_fractions"]
    lines = [
        "# beaconnav demo: the office example",
        "",
        "Made by `make demo` (tools/demo.py). Everything here is regenerated on every run.",
        "",
        "## Headline numbers",
        "",
        f"- route heard by at least one beacon: {100 * (1 - fractions['0']):.1f} %, well-seen "
        f"{100 * fractions['well_seen']:.1f} % (8 beacons, "
        + route_text(deployment["score"])
        + ")",
    ]
    rmse = sorted(score["rmse_m"] for score in scores.values())
    lines.append(
        f"- localisation RMSE over {len(scores)} simulated runs (beacon {DEAD_BEACON} dead, "
        f"5 % outliers, 5 % NLOS): {', '.join(f'{value:.2f}' for value in rmse)} m"
    )
    ratios = [s["error_over_pcrb"] for s in scores.values() if s.get("error_over_pcrb")]
    if ratios:
        pooled = math.sqrt(
            sum(s["rmse_m"] ** 2 for s in scores.values())
            / sum(s["pcrb_rms_m"] ** 2 for s in scores.values())
        )
        spreads = [
            s["efficient_error_over_pcrb_5_50_95"]
            for s in scores.values()
            if s.get("efficient_error_over_pcrb_5_50_95")
        ]
        spread = (
            f"; one run of an estimator that attains the bound would score "
            f"{min(x[0] for x in spreads):.2f}-{max(x[2] for x in spreads):.2f} (5-95 %): "
            f"{100 * fractions['0']:.0f} % of the route is unheard, so a run's error is mostly a "
            "few stretches of dead reckoning"
            if spreads
            else ""
        )
        lines.append(
            "- RMSE over the posterior Cramer-Rao bound (docked start): "
            + ", ".join(f"{value:.2f}" for value in sorted(ratios))
            + f", pooled {pooled:.2f}"
            + spread
        )
    lines.append(f"- {worst_loss_text(totals)} (re-evaluated without each beacon)")
    bound = (totals.get("route") or {}).get("predicted_error_m")
    if bound is not None:
        lines.append(
            f"- predicted RMS position error along the route (placement's route model): median "
            f"{100 * bound['median']:.1f} cm, 95 % {100 * bound['p95']:.1f} cm"
        )
    lines += [
        "",
        "## Files",
        "",
        "| file | what |",
        "| --- | --- |",
        "| `deployment.yaml` | the 8 beacons (`beaconnav place`) |",
        "| `sheet.html`, `sheet.pdf` | the deployment sheet (`beaconnav sheet`) |",
        "| `beacons.csv` | the sheet's beacon table |",
        "| `sheet.json` | the sheet's totals (`beaconnav sheet --json-out`) |",
        "| `coverage.png` | coverage class along the route (`beaconnav evaluate`) |",
        "| `trajectory.png` | run 1: truth and estimate, error and bound over time |",
        "| `waypoint-errors.png` | error at each waypoint, runs 1-3 (paper's Fig. 8) |",
        "| `runs/run-N.bin` | run N as the robot board's host-link bytes (`beaconnav simulate`) |",
        "| `runs/truth-N.jsonl`, `runs/poses-N.jsonl` | true and estimated poses of run N |",
        "| `runs/score-N.json` | run N's scores (`beaconnav score`) |",
        "",
        "## Error at each waypoint (m)",
        "",
        "| waypoint | " + " | ".join(f"run {seed}" for seed in sorted(scores)) + " |",
        "| --- |" + " --- |" * len(scores),
    ]
    count = max(len(score["waypoints"]) for score in scores.values())
    for index in range(count):
        cells = []
        for seed in sorted(scores):
            waypoints = scores[seed]["waypoints"]
            error = waypoints[index]["error_m"] if index < len(waypoints) else None
            cells.append("–" if error is None else f"{error:.2f}")
        lines.append(f"| {index} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def refresh_docs_images() -> None:
    """README pictures from this run: a browser screenshot, the PDF's first page, plots."""
    from playwright.sync_api import sync_playwright

    DOCS_IMAGES.mkdir(parents=True, exist_ok=True)
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(
            executable_path="/usr/bin/chromium", args=["--no-sandbox"]
        )
        page = browser.new_page(viewport={"width": 1100, "height": 1400})
        page.goto((OUT / "sheet.html").as_uri(), wait_until="load")
        page.screenshot(path=str(DOCS_IMAGES / "sheet.png"), full_page=False)
        browser.close()
    subprocess.run(
        [
            "pdftoppm",
            "-r",
            "80",
            "-png",
            "-f",
            "1",
            "-l",
            "2",
            str(OUT / "sheet.pdf"),
            str(DOCS_IMAGES / "sheet-pdf"),
        ],
        check=True,
    )
    for name in ("coverage.png", "trajectory.png", "waypoint-errors.png"):
        shutil.copyfile(OUT / name, DOCS_IMAGES / name)
    print(f"demo: refreshed {relative(DOCS_IMAGES)}/")


def firmware_main() -> int:
    """`make demo-sim`: the demo's route through the real images (hardware/sim) over the
    simulated robot's pty instead of the Python world's model of the board; one run."""
    started = time.perf_counter()
    out = ROOT / "out" / "demo-sim"
    out.mkdir(parents=True, exist_ok=True)
    floor, route = EXAMPLE / "office.yaml", EXAMPLE / "office-route.yaml"
    deployment = out / "deployment.yaml"
    step(
        "1. place 8 beacons for the route (as `make demo` does)",
        f"place --map {floor} --path {route} --beacons 8 --algorithm exact --max-blind-m 3"
        " --robust 1 --seed 1"
        f" --out {deployment}".split(),
    )
    waypoints = yaml.safe_load(route.read_text(encoding="utf-8"))["waypoints"]
    (x0, y0), (x1, y1) = ((w["x"], w["y"]) for w in waypoints[:2])
    initial_pose = f"{x0},{y0},{math.degrees(math.atan2(y1 - y0, x1 - x0)):.1f}"
    seed = SEEDS[0]
    run, truth, odometry = out / "run.bin", out / "truth.jsonl", out / "odometry.csv"
    poses, score_file = out / "poses.jsonl", out / "score.json"
    build = ROOT / "build"
    step(
        f"2. drive the route through the firmware simulator: the real robot and beacon images, "
        f"1 cm range jitter, beacon {DEAD_BEACON} dead; the host reads the robot's pty",
        f"simulate --firmware --map {floor} --path {route} --deployment {deployment}"
        f" --seed {seed} --jitter-mm 10 --dead-beacon {DEAD_BEACON}"
        f" --sim-binary {build / 'sim' / 'beaconnav-sim'}"
        f" --robot-elf {build / 'avr' / 'robot' / 'robot.elf'}"
        f" --beacon-elf {build / 'avr' / 'beacon' / 'beacon.elf'}"
        f" --out {run} --truth {truth} --odometry-out {odometry}"
        f" --scene-out {out / 'scene.yaml'}".split(),
    )
    step(
        "3. localise from what the host read (particle filter, docked start, the world's "
        "odometry: the board sends none)",
        f"localize --deployment {deployment} --map {floor} --replay {run} --odometry {odometry}"
        f" --initial-pose {initial_pose} --seed {seed} --out {poses}".split(),
    )
    step(
        "4. score against the truth and the posterior Cramer-Rao bound",
        f"score --truth {truth} --poses {poses} --deployment {deployment} --map {floor}"
        f" --png {out / 'trajectory.png'} --json-out {score_file}".split(),
    )
    score = json.loads(score_file.read_text(encoding="utf-8"))
    ratio = score.get("error_over_pcrb")
    text = f"localisation RMSE {score['rmse_m']:.3f} m, p95 {score['p95_m']:.3f} m" + (
        f", RMSE over the PCRB {ratio:.2f}" if ratio else ""
    )
    (out / "summary.md").write_text(
        "# beaconnav demo-sim: the office route through the firmware simulator\n\n"
        "Made by `make demo-sim` (tools/demo.py --firmware). The robot and beacon images run in "
        "hardware/sim; the host read the simulated robot's USB serial port over a pty.\n\n"
        f"- {text} (one run, seed {seed}, beacon {DEAD_BEACON} dead)\n",
        encoding="utf-8",
    )
    print(f"\ndemo-sim: done in {time.perf_counter() - started:.0f} s; files in {relative(out)}/")
    print(f"demo-sim: {text}")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--docs", action="store_true", help="also refresh docs/images/")
    parser.add_argument(
        "--firmware",
        action="store_true",
        help="`make demo-sim`: one run through the firmware simulator, into out/demo-sim/",
    )
    args = parser.parse_args(argv)
    if args.firmware:
        return firmware_main()
    started = time.perf_counter()
    runs = OUT / "runs"
    runs.mkdir(parents=True, exist_ok=True)
    floor, route = EXAMPLE / "office.yaml", EXAMPLE / "office-route.yaml"
    deployment = OUT / "deployment.yaml"
    step(
        "1. place 8 beacons for the route (predicted error along it; no blind stretch > 3 m, "
        "even with any one beacon dead)",
        f"place --map {floor} --path {route} --beacons 8 --algorithm exact --max-blind-m 3"
        " --robust 1 --seed 1"
        f" --out {deployment}".split(),
    )
    step(
        "   coverage classes along the route",
        f"evaluate --map {floor} --path {route} --deployment {deployment}"
        f" --png {OUT / 'coverage.png'}".split(),
    )
    step(
        "2. the deployment sheet: plan, beacon table, tape distances, flash commands, totals",
        f"sheet --deployment {deployment} --map {floor} --path {route} --out {OUT}"
        f" --json-out {OUT / 'sheet.json'}".split(),
    )
    # The robot starts docked at the route's first waypoint facing the second, as a real one
    # would know; global initialisation also works but takes longer where the start is poorly
    # covered.
    waypoints = yaml.safe_load(route.read_text(encoding="utf-8"))["waypoints"]
    (x0, y0), (x1, y1) = ((w["x"], w["y"]) for w in waypoints[:2])
    initial_pose = f"{x0},{y0},{math.degrees(math.atan2(y1 - y0, x1 - x0)):.1f}"
    scores: dict[int, dict[str, Any]] = {}
    for seed in SEEDS:
        run, truth = runs / f"run-{seed}.bin", runs / f"truth-{seed}.jsonl"
        poses, score = runs / f"poses-{seed}.jsonl", runs / f"score-{seed}.json"
        step(
            f"3.{seed} simulate run {seed}: 1 cm range jitter, 5% outliers, 5% NLOS, "
            f"beacon {DEAD_BEACON} dead",
            f"simulate --map {floor} --path {route} --deployment {deployment} --seed {seed}"
            f" --jitter-mm 10 --outlier-prob 0.05 --nlos-prob 0.05 --dead-beacon {DEAD_BEACON}"
            f" --out {run} --truth {truth}".split(),
        )
        step(
            f"    localise run {seed} from its raw byte stream (particle filter, docked start)",
            f"localize --deployment {deployment} --map {floor} --replay {run}"
            f" --initial-pose {initial_pose} --seed {seed} --out {poses}".split(),
        )
        png = OUT / "trajectory.png" if seed == SEEDS[0] else runs / f"score-{seed}.png"
        step(
            f"    score run {seed} against the truth and the posterior Cramer-Rao bound",
            f"score --truth {truth} --poses {poses} --deployment {deployment} --map {floor}"
            # The robot starts docked, exactly at --initial-pose: the bound's prior is zero.
            f" --prior-sigma 0,0,0 --png {png} --json-out {score}".split(),
        )
        scores[seed] = json.loads(score.read_text(encoding="utf-8"))
    labels = [str(index) for index in range(len(waypoints))]
    waypoint_plot(OUT / "waypoint-errors.png", scores, labels)
    placed = yaml.safe_load(deployment.read_text(encoding="utf-8"))
    totals = json.loads((OUT / "sheet.json").read_text(encoding="utf-8"))
    (OUT / "summary.md").write_text(summary_text(placed, scores, totals), encoding="utf-8")
    if args.docs:
        refresh_docs_images()
    with (OUT / "beacons.csv").open(encoding="utf-8") as handle:
        beacon_count = sum(1 for _ in csv.DictReader(handle))
    fractions = placed["score"]["class_fractions"]
    rmse = [scores[seed]["rmse_m"] for seed in SEEDS]
    print(f"\ndemo: done in {time.perf_counter() - started:.0f} s; files in {relative(OUT)}/:")
    for name in ("sheet.html", "sheet.pdf", "summary.md", "waypoint-errors.png"):
        print(f"  {relative(OUT / name)}")
    print(
        f"demo: {beacon_count} beacons hear {100 * (1 - fractions['0']):.1f} % of the route "
        f"(well-seen {100 * fractions['well_seen']:.1f} %); localisation RMSE "
        f"{min(rmse):.2f}-{max(rmse):.2f} m over {len(rmse)} runs; "
        f"{worst_loss_text(totals)}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
