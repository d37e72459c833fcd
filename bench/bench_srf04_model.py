"""Range error of the real images in the firmware simulator with the realistic SRF04 and
acoustics model switched on (hardware/sim/README.md, "SRF04 model"), after an offset + scale
calibration, and how it varies with range and with the angle off the beacon's axis; ranges per
second with 8 beacons at the default 50 ms slot (goal >= 18).

1. Calibration run: one beacon, the robot standing on a taped line at CAL_DISTANCES_M in turn
   (moved between stands), the firmware at its default (unit) calibration. The offset and scale
   are fitted from the RANGE frames of each stand with host/beaconnav/calibration.py's
   ``fit_offset_scale``, twice: from every sample, and from the samples within OUTLIER_MM of
   their stand's median (``drop_stand_outliers``: a dropped direct burst makes the receiver take
   a room reflection, a range 0.1-0.3 m long, which pulls a least-squares fit). The second is
   what ``beaconnav calibrate`` does.
2. Range run: the robust fit, rounded as the board stores it, sent to the robot as a
   CALIBRATION frame (calibration.py's fields, the firmware's default gates) on its serial port,
   8 beacons on their axes at RANGE_DISTANCES_M around it (they include the calibrated
   distances); the errors are of what the board then reports. Its RANGE rate is the
   ranges-per-second figure.
3. Angle run: the same calibration, 8 beacons at 2 m, the robot 0..70 deg off their axes.

Needs ``make firmware sim`` (built here if missing). Results: bench/results/srf04_model.md and
bench/results/srf04_model.png.
"""

from __future__ import annotations

import math
import os
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from beaconnav.boardlink import request_fields
from beaconnav.calibration import (
    STAND_OUTLIER_MM,
    UNIT,
    BoardCalibration,
    CalibrationFit,
    Gates,
    RangeSample,
    calibration_fields,
    drop_stand_outliers,
    fit_offset_scale,
)
from beaconnav.protocol import StreamDecoder, encode_frame
from beaconnav.protocol.constants import ANALOG_BANDGAP_NOMINAL_mV
from bench.bench_firmware_sim import BEACON_ELF, ROBOT_ELF, ROOT, SIM
from bench.notes import write_results

RESULTS = ROOT / "bench" / "results" / "srf04_model.md"
PLOT = ROOT / "bench" / "results" / "srf04_model.png"

#: The realistic module and room (README.md "SRF04 model" says what each one is).
REALISTIC_NOISE: dict[str, float | int] = {
    "jitter_us": 3.0,  # air turbulence, per arrival
    "nlos_extra_us": 0.0,
    "dropout": 0.01,
    "radio_loss": 0.0,
    "trigger_delay_us": 250.0,  # the PIC: TRIG's falling edge to the burst
    "trigger_jitter_us": 2.0,
    "threshold_us_per_m": 0.0,
    "ring_up_us": 100.0,  # receiver envelope time constant (transducer Q ~ 13 at 40 kHz)
    "detect_range_m": 8.0,
    "absorption_db_per_m": 1.3,  # air at 40 kHz, 20 C, ~50 % RH
    "beam_half_angle_deg": 35.0,
    "echo_tail_ms": 4.0,
    "echo_tail_count": 8,
    "echo_tail_gain": 0.3,
}
CAL_DISTANCES_M = (1.0, 2.0, 3.0)
CAL_STAND_S = 1.6
CAL_MOVE_S = 0.6
SETTLE_S = 0.2  # ranges this soon after the robot stops are dropped (as beaconnav calibrate)
RANGE_DISTANCES_M = (0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 5.8)
OUTLIER_MM = STAND_OUTLIER_MM  # beaconnav calibrate's --outlier-mm default
CALIBRATION_TOKEN = 0x5301
RANGE_RUN_S = 10.0
ANGLES_DEG = (0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0)
ANGLE_RUN_S = 6.0
SEED = 1


@dataclass(frozen=True)
class Run:
    frames: list[dict[str, Any]]  # RANGE and RANGE_TIMEOUT fields, in order, with "type"
    command: str
    acked: bool  # the robot acknowledged the CALIBRATION sent with --uart-in


def _scene(beacons: list[dict[str, Any]], trajectory: list[dict[str, float]], **robot: Any) -> str:
    scene = {
        "temperature_c": 20.0,
        "seed": SEED,
        "beacons": beacons,
        "trajectory": trajectory,
        "noise": REALISTIC_NOISE,
        "robot": {"power_on_s": 0.1, **robot},
    }
    return yaml.safe_dump(scene, sort_keys=False)


def _simulate(
    name: str, scene: str, duration_s: float, directory: Path, cal: BoardCalibration | None = None
) -> Run:
    """One run; with `cal`, the robot gets it as CALIBRATION at 0.5 s and only what it reports
    after its ACK is kept."""
    scene_file, frames_file = directory / f"{name}.yaml", directory / f"{name}.bin"
    scene_file.write_text(scene)
    command = [
        str(SIM),
        *("--scene", str(scene_file), "--duration-s", f"{duration_s:g}"),
        *("--robot-elf", str(ROBOT_ELF), "--beacon-elf", str(BEACON_ELF)),
        *("--frames-out", str(frames_file), "--quiet"),
    ]
    if cal is not None:
        fields = calibration_fields(cal, Gates(), ANALOG_BANDGAP_NOMINAL_mV)
        wire = encode_frame("CALIBRATION", request_fields("CALIBRATION", fields, CALIBRATION_TOKEN))
        (directory / f"{name}-cal.bin").write_bytes(wire)
        command += ["--uart-in", str(directory / f"{name}-cal.bin")]
    subprocess.run(command, check=True)
    frames: list[dict[str, Any]] = []
    acked = cal is None
    for f in StreamDecoder().feed(frames_file.read_bytes()):
        if f.type == "ACK" and f.fields["token"] == CALIBRATION_TOKEN:
            acked = f.fields["result"] == 0
            frames.clear()  # measured before the calibration applied
        elif f.type in ("RANGE", "RANGE_TIMEOUT"):
            frames.append({"type": f.type, **f.fields})
    shown = " ".join(Path(p).name if p.startswith(str(ROOT)) else p for p in command)
    return Run(frames=frames, command=shown.replace(str(directory) + "/", ""), acked=acked)


def _recalibrated_mm(frame: dict[str, Any], used: BoardCalibration, cal: BoardCalibration) -> float:
    """The range the board would have reported with `cal` stored, from a RANGE it reported with
    `used` (calibration.py's identities: raw_tof = tof_us + offset, c = range / (tof * scale))."""
    c = frame["range_mm"] / (frame["tof_us"] * used.scale)
    raw = frame["tof_us"] + used.offset_us
    return float(c * (raw - cal.offset_us) * cal.scale)


def _stored(fit: CalibrationFit) -> BoardCalibration:
    """What the board stores (CALIBRATION's wire resolution), as beaconnav calibrate sends it."""
    return BoardCalibration(round(fit.offset_us * 16) / 16, round(fit.scale * 65536) / 65536)


def calibration_run(
    directory: Path,
) -> tuple[Run, BoardCalibration, BoardCalibration, list[int], int]:
    """The robot on a taped line from beacon 1 (at the origin, facing +x)."""
    trajectory, stands = [], []
    t = 0.3
    for distance in CAL_DISTANCES_M:
        trajectory += [{"t": t, "x": distance, "y": 0.0, "theta_deg": 0.0}]
        stands.append((t + SETTLE_S, t + CAL_STAND_S, distance))
        t += CAL_STAND_S
        trajectory += [{"t": t, "x": distance, "y": 0.0, "theta_deg": 0.0}]
        t += CAL_MOVE_S
    beacons = [{"id": 1, "x": 0.0, "y": 0.0, "theta_deg": 0.0}]
    run = _simulate(
        "calibrate", _scene(beacons, trajectory, schedule=[1, 0, 0, 0, 0, 0, 0, 0]), t, directory
    )
    samples: list[RangeSample] = []
    for frame in run.frames:
        # t_us counts from the robot's power-on, 0.1 s after the scene's t = 0.
        t_s = frame["t_us"] / 1e6 + 0.1
        at = [d for start, end, d in stands if start <= t_s <= end]
        if frame["type"] == "RANGE" and at:
            samples.append(
                RangeSample(1000 * at[0], float(frame["tof_us"]), float(frame["range_mm"]))
            )
    plain = _stored(fit_offset_scale(samples, UNIT))
    kept, dropped = drop_stand_outliers(samples, OUTLIER_MM)
    robust = _stored(fit_offset_scale(kept, UNIT))
    per_stand = [sum(1 for s in samples if s.true_mm == 1000 * d) for d in CAL_DISTANCES_M]
    return run, plain, robust, per_stand, dropped


def _ring(distances_m: tuple[float, ...], off_axis_deg: tuple[float, ...]) -> list[dict[str, Any]]:
    beacons = []
    for k, (distance, off) in enumerate(zip(distances_m, off_axis_deg, strict=True)):
        bearing = 2 * math.pi * k / len(distances_m)
        x, y = distance * math.cos(bearing), distance * math.sin(bearing)
        facing_robot = math.degrees(bearing) + 180.0
        theta = (facing_robot + off + 180.0) % 360.0 - 180.0
        beacons.append({"id": k + 1, "x": round(x, 4), "y": round(y, 4), "theta_deg": theta})
    return beacons


def _errors(
    run: Run, truth_mm: dict[int, float], used: BoardCalibration, cal: BoardCalibration
) -> dict[int, list[float]]:
    """Per beacon: range minus truth, for a board that had `used` stored, as if it had `cal`."""
    errors: dict[int, list[float]] = {b: [] for b in truth_mm}
    for frame in run.frames:
        if frame["type"] == "RANGE":
            errors[frame["beacon_id"]].append(
                _recalibrated_mm(frame, used, cal) - truth_mm[frame["beacon_id"]]
            )
    return errors


def _p95(values: list[float]) -> float:
    return float(np.percentile(np.abs(values), 95)) if values else float("nan")


def _median(values: list[float]) -> float:
    return float(np.median(values)) if values else float("nan")


def _outliers(values: list[float]) -> int:
    return sum(1 for v in values if abs(v) > OUTLIER_MM)


def _rate(run: Run) -> float:
    times = [f["t_us"] for f in run.frames if f["type"] == "RANGE"]
    span_s = (max(times) - min(times)) / 1e6 if len(times) > 1 else 0.0
    return (len(times) - 1) / span_s if span_s > 0 else 0.0


def _plot(range_errors: dict[float, list[float]], angle_errors: dict[float, list[float]]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, (left, right) = plt.subplots(1, 2, figsize=(11, 4.2))
    for axis, data, label, ylim in (
        (left, range_errors, "range (m), on the beacon's axis", (-20.0, 40.0)),
        (right, angle_errors, "angle off the beacon's axis (deg), 2 m", (-30.0, 200.0)),
    ):
        xs = sorted(data)
        for x in xs:
            axis.plot([x] * len(data[x]), data[x], ".", color="tab:blue", alpha=0.35, ms=4)
        shown = [x for x in xs if data[x]]
        axis.plot(
            shown, [float(np.median(data[x])) for x in shown], "-o", color="k", label="median"
        )
        axis.plot(shown, [_p95(data[x]) for x in shown], "--", color="tab:red", label="p95 |error|")
        axis.plot(shown, [-_p95(data[x]) for x in shown], "--", color="tab:red")
        axis.axhspan(-5, 5, color="tab:green", alpha=0.1)
        axis.set_ylim(*ylim)  # outliers beyond it are counted in the tables
        axis.set_xlabel(label)
        axis.set_ylabel("range error after calibration (mm)")
        axis.grid(alpha=0.3)
        axis.legend(loc="upper left")
    for d in CAL_DISTANCES_M:
        left.axvline(d, color="tab:green", lw=0.8)
    figure.suptitle(
        "beaconnav-sim, realistic SRF04 + acoustics, offset+scale calibrated at 1/2/3 m"
    )
    figure.tight_layout()
    figure.savefig(PLOT, dpi=100)
    plt.close(figure)


def main() -> None:
    if not (SIM.exists() and ROBOT_ELF.exists() and BEACON_ELF.exists()):
        subprocess.run(["make", "--no-print-directory", "firmware", "sim"], cwd=ROOT, check=True)
    with tempfile.TemporaryDirectory() as tmp:
        directory = Path(tmp)
        cal_run, plain, cal, per_stand, dropped = calibration_run(directory)
        origin = [{"t": 0.0, "x": 0.0, "y": 0.0, "theta_deg": 0.0}]
        ring = _ring(RANGE_DISTANCES_M, (0.0,) * 8)
        range_run = _simulate("ranges", _scene(ring, origin), RANGE_RUN_S, directory, cal)
        at_2m = _ring((2.0,) * 8, ANGLES_DEG)
        angle_run = _simulate("angles", _scene(at_2m, origin), ANGLE_RUN_S, directory, cal)
    if not (range_run.acked and angle_run.acked):
        raise SystemExit("bench_srf04_model: the simulated robot did not take the CALIBRATION")
    truth = {k + 1: 1000 * d for k, d in enumerate(RANGE_DISTANCES_M)}
    by_id = _errors(range_run, truth, cal, cal)
    range_errors = {RANGE_DISTANCES_M[k - 1]: e for k, e in by_id.items()}
    raw = _errors(range_run, truth, cal, UNIT)
    with_plain = _errors(range_run, truth, cal, plain)
    angle_by_id = _errors(angle_run, {k + 1: 2000.0 for k in range(8)}, cal, cal)
    angle_errors = {ANGLES_DEG[k - 1]: e for k, e in angle_by_id.items()}
    timeouts = {
        k: sum(1 for f in range_run.frames if f["type"] == "RANGE_TIMEOUT" and f["beacon_id"] == k)
        for k in range(1, 9)
    }
    calibrated = [e for d in CAL_DISTANCES_M for e in range_errors[d]]
    calibrated_plain = [
        e
        for k, d in enumerate(RANGE_DISTANCES_M, start=1)
        if d in CAL_DISTANCES_M
        for e in with_plain[k]
    ]
    _plot(range_errors, angle_errors)
    load = os.getloadavg()
    lines = [
        "# Range error with the realistic SRF04 model, after calibration",
        "",
        "`python -m bench.bench_srf04_model` (part of `make bench`; needs `make firmware sim`): "
        "the real images in hardware/sim's beaconnav-sim with every non-ideal effect of the "
        "module and the room switched on (scene `noise` below), the robot's SRF04 transmitter "
        "removed, 20 C, seed 1. Calibration: offset and scale fitted with "
        "`beaconnav.calibration.fit_offset_scale` from the robot standing at "
        f"{', '.join(f'{d:g}' for d in CAL_DISTANCES_M)} m on a taped line from one beacon "
        f"({', '.join(str(n) for n in per_stand)} RANGE frames per stand), rounded as the "
        "board stores them. The robust fit (samples more than "
        f"{OUTLIER_MM:g} mm from their stand's median left out: {dropped} of them; what "
        "`beaconnav calibrate` does, `--outlier-mm`) is sent to "
        "the simulated robot as CALIBRATION (firmware default gates) before the range and "
        "angle runs, and the errors are of what it then reports. The fit from every sample "
        "(no outlier rejection) is evaluated on the same frames for comparison "
        "(range = c * (raw tof - offset) * scale).",
        "",
        f"Machine load average {load[0]:.1f} (the figures are simulated time, not wall time).",
        "",
        "Scene noise: `" + yaml.safe_dump(REALISTIC_NOISE, default_flow_style=True).strip() + "`",
        "",
        f"Robust fit (stored): offset {cal.offset_us:.4f} us, scale {cal.scale:.6f}. "
        f"Fit from every sample: offset {plain.offset_us:.4f} us, scale {plain.scale:.6f}.",
        "",
        f"**p95 |error| at the calibrated distances: {_p95(calibrated):.2f} mm** with the "
        f"robust fit, {_p95(calibrated_plain):.2f} mm with the fit from every sample "
        f"({len(calibrated)} ranges; goal <= 5 mm).",
        "",
        f"**Ranges per second with 8 beacons at the default 50 ms slot: {_rate(range_run):.2f}** "
        f"(RANGE frames between the first and the last of a {RANGE_RUN_S:g} s run; goal >= 18).",
        "",
        "## Error against range (robot on each beacon's axis)",
        "",
        "| range (m) | RANGE | RANGE_TIMEOUT | median error uncalibrated (mm) | "
        f"median error after (mm) | p95 abs error after (mm) | outliers (> {OUTLIER_MM:g} mm) |",
        "|---|---|---|---|---|---|---|",
    ]
    for k, d in enumerate(RANGE_DISTANCES_M, start=1):
        e, r = range_errors[d], raw[k]  # r: the same frames without the calibration
        lines.append(
            f"| {d:g} | {len(e)} | {timeouts[k]} | {_median(r):.2f} | {_median(e):.2f} | "
            f"{_p95(e):.2f} | {_outliers(e)} |"
        )
    lines += [
        "",
        "## Error against the angle off the beacon's axis (2 m)",
        "",
        "| off axis (deg) | RANGE | RANGE_TIMEOUT | median error after (mm) | p95 abs error (mm) | "
        f"outliers (> {OUTLIER_MM:g} mm) |",
        "|---|---|---|---|---|---|",
    ]
    for k, a in enumerate(ANGLES_DEG, start=1):
        e = angle_errors[a]
        lost = sum(
            1 for f in angle_run.frames if f["type"] == "RANGE_TIMEOUT" and f["beacon_id"] == k
        )
        lines.append(
            f"| {a:g} | {len(e)} | {lost} | {_median(e):.2f} | {_p95(e):.2f} | {_outliers(e)} |"
        )
    lines += [
        "",
        "Outliers are the direct burst lost (scene dropout 1 %) or too weak off the beacon's "
        "axis, and a room reflection taken instead: always too long. Past 50 deg the direct "
        "burst crosses the threshold late (weak) or not at all.",
        "",
        "Plot: `bench/results/srf04_model.png` (its y axes are clipped: the outliers are in "
        "the tables).",
        "",
        "Commands (from a temporary directory; scenes written by this module):",
        "",
        *[f"    {run.command}" for run in (cal_run, range_run, angle_run)],
        "",
    ]
    write_results(RESULTS, "\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
