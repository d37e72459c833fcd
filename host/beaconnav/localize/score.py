"""Scoring a localisation run against the truth: RMSE, p95, per-waypoint error, error / PCRB.

Inputs are JSON-lines files:

* truth: pose lines ``{"t", "x", "y", "theta_deg"}`` and waypoint markers
  ``{"t", "waypoint": i}`` (``x``, ``y`` optional: the truth pose at ``t`` is used otherwise);
  ``beaconnav simulate`` also writes its parameters ``{"world": {...}}`` (the true range and
  odometry noise, the schedule) and one line per ping ``{"t", "ping": beacon_id, "outcome",
  "reported", ...}``: the bound is computed from exactly those;
* poses: the localiser's output ``{"t", "x", "y", ...}``.

The error of an estimate is its distance from the truth interpolated (linearly) at the
estimate's time. The per-waypoint error follows the placement paper's Fig. 8: the distance
between waypoint i and where the robot believed it was when it reached it, i.e. the latest
estimate at or before the marker's time. Lines that are not JSON objects with finite numbers
are counted and skipped, never fatal; a file with no usable line is.

error / PCRB (:func:`run_bound`): the bound must use the model the data were made with,
and only the ranges that were measured. A simulated truth says both: its world header holds the
true range noise (Gaussian core, NLOS and outlier parts, dropout) and odometry alphas, its ping
lines which beacon was pinged when and whether a range came back. A heard ping adds the Fisher
information of the whole noise mixture (:func:`beaconnav.localize.pcrb.range_fisher_mixture`:
the estimator cannot tell a clean range from an outlier), a lost one nothing; the odometry
noise is propagated tick by tick, as the simulator draws it (the truth's pose lines are the
odometry ticks). For a real run the caller gives the schedule (the beacon ids the board pinged
in turn, one per ``ping_period_s``; a ping counts, with weight 1 - dropout, where coverage and
walls say it is heard) and the noise. The prior is how far the true start may be from the
estimator's start: by default the localiser's own prior around ``--initial-pose`` (5 cm, 5 cm,
5 degrees); a start known exactly (a docked robot, as in ``make demo``) is ``(0, 0, 0)``.

What the bound leaves out (:func:`bound_leaves_out`, printed by ``score``): information that
is not smooth in the position, which no Fisher bound can hold (:mod:`beaconnav.localize.pcrb`
says why): the walls of a map and which pings were not heard (a timeout tells a filter the
robot was outside that beam or behind a wall). One run's RMSE / PCRB is one draw: where much
of a route is unheard the error is a few stretches of dead reckoning, so :func:`run_bound` also
draws runs of an estimator that attains the bound and :func:`score_run` gives the 5-95 % range
of RMSE / PCRB such an estimator would have over the same run. A filter whose model matches
the data has pooled RMSE / PCRB >= 0.9 on every world of
``tests/host/localize/test_pcrb_bound.py``, ``make demo``'s (walls, beams) included.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from beaconnav._types import FloatArray
from beaconnav.deployment import Deployment
from beaconnav.errors import InputFileError
from beaconnav.limits import check_size, is_bounded_number, loads_json
from beaconnav.localize.coverage import BeaconTable, Visibility
from beaconnav.localize.maps import LocalizerMap
from beaconnav.localize.motion import OdometryNoise
from beaconnav.localize.pcrb import RangeNoiseModel, pcrb_and_efficient_errors, position_bound_m
from beaconnav.protocol.constants import TIMING_DEFAULT_SLOT_US

# The firmware's default ping slot (spec constants timing.default_slot_us, >= the SRF04 trigger
# interval).
DEFAULT_PING_PERIOD_S = TIMING_DEFAULT_SLOT_US / 1e6


@dataclass
class JsonLines:
    path: Path
    rows: list[dict[str, Any]] = field(default_factory=list)
    problems: list[tuple[int, str]] = field(default_factory=list)
    #: A simulated truth's ``{"world": {...}}`` header (true noise, schedule), if any.
    world: dict[str, Any] | None = None

    def summary(self, limit: int = 3) -> str:
        shown = "; ".join(f"line {n}: {p}" for n, p in self.problems[:limit])
        more = f" (+{len(self.problems) - limit} more)" if len(self.problems) > limit else ""
        return f"{self.path}: {len(self.problems)} lines skipped: {shown}{more}"


def read_json_lines(path: str | Path, what: str, required: tuple[str, ...]) -> JsonLines:
    source = Path(path)
    try:
        text = source.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputFileError(source, f"{what} file does not exist") from None
    except (OSError, UnicodeDecodeError) as error:
        raise InputFileError(source, f"cannot read {what} file: {error}") from None
    result = JsonLines(source)
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        try:
            row = loads_json(line)
        except ValueError as error:
            result.problems.append((number, f"not JSON ({getattr(error, 'msg', error)})"))
            continue
        if not isinstance(row, dict):
            result.problems.append((number, "not a JSON object"))
            continue
        if "world" in row:  # the simulated world's parameters: no time, nothing to check
            if isinstance(row["world"], dict):
                result.world = row["world"]
            continue
        keys = (
            ("t", "waypoint") if "waypoint" in row else ("t", "ping") if "ping" in row else required
        )
        bad = [k for k in keys if not _finite(row.get(k))]
        if bad:
            result.problems.append((number, f"missing or non-finite {', '.join(bad)}"))
            continue
        result.rows.append(row)
    return result


def _finite(value: Any) -> bool:
    return is_bounded_number(value)


@dataclass(frozen=True)
class WaypointError:
    waypoint: int
    t_s: float
    error_m: float | None


@dataclass
class Score:
    n_poses: int
    rmse_m: float
    p95_m: float
    max_m: float
    mean_m: float
    waypoints: list[WaypointError]
    pcrb_rms_m: float | None = None
    times_s: FloatArray = field(default_factory=lambda: np.zeros(0))
    errors_m: FloatArray = field(default_factory=lambda: np.zeros(0))
    bound_m: FloatArray | None = None
    #: 5 %, 50 %, 95 % of RMSE / PCRB over one run of an estimator that attains the bound.
    efficient_ratio: tuple[float, float, float] | None = None
    bound_leaves_out: list[str] = field(default_factory=list)

    @property
    def error_over_pcrb(self) -> float | None:
        if self.pcrb_rms_m is None or self.pcrb_rms_m <= 0.0:
            return None
        return self.rmse_m / self.pcrb_rms_m

    def to_json_dict(self) -> dict[str, Any]:
        return {
            "n_poses": self.n_poses,
            "rmse_m": self.rmse_m,
            "p95_m": self.p95_m,
            "max_m": self.max_m,
            "mean_m": self.mean_m,
            "pcrb_rms_m": self.pcrb_rms_m,
            "error_over_pcrb": self.error_over_pcrb,
            "efficient_error_over_pcrb_5_50_95": (
                None if self.efficient_ratio is None else list(self.efficient_ratio)
            ),
            "bound_leaves_out": self.bound_leaves_out,
            "waypoints": [
                {"waypoint": w.waypoint, "t": w.t_s, "error_m": w.error_m} for w in self.waypoints
            ],
        }


@dataclass
class Truth:
    poses: FloatArray  # (K, 4): t, x, y, theta_rad, sorted by t
    markers: list[tuple[float, int, float | None, float | None]]
    path: Path | None = None
    #: (t_s, beacon id, was heard: gave a RANGE) per ping of a simulated truth, in time order.
    pings: list[tuple[float, int, bool]] = field(default_factory=list)
    world: dict[str, Any] | None = None

    def at(self, times_s: FloatArray) -> FloatArray:
        t = self.poses[:, 0]
        return np.column_stack(
            (np.interp(times_s, t, self.poses[:, 1]), np.interp(times_s, t, self.poses[:, 2]))
        )


def parse_truth(lines: JsonLines) -> Truth:
    poses: list[tuple[float, float, float, float]] = []
    markers: list[tuple[float, int, float | None, float | None]] = []
    pings: list[tuple[float, int, bool]] = []
    for row in lines.rows:
        if "ping" in row:
            heard = row.get("reported") == "RANGE"
            pings.append((float(row["t"]), int(row["ping"]), heard))
            continue
        if "waypoint" in row:
            x = float(row["x"]) if _finite(row.get("x")) else None
            y = float(row["y"]) if _finite(row.get("y")) else None
            markers.append((float(row["t"]), int(row["waypoint"]), x, y))
        else:
            poses.append(
                (
                    float(row["t"]),
                    float(row["x"]),
                    float(row["y"]),
                    math.radians(float(row["theta_deg"])),
                )
            )
    if not poses:
        raise InputFileError(lines.path, "no truth poses ({t, x, y, theta_deg} lines)")
    array = np.array(sorted(poses), dtype=np.float64)
    return Truth(array, sorted(markers), lines.path, sorted(pings), lines.world)


def parse_poses(lines: JsonLines) -> FloatArray:
    rows = [
        (float(r["t"]), float(r["x"]), float(r["y"]))
        for r in lines.rows
        if "waypoint" not in r and "ping" not in r
    ]
    if not rows:
        raise InputFileError(lines.path, "no poses ({t, x, y} lines)")
    return np.array(sorted(rows), dtype=np.float64)


#: The bound's prior when nothing says how well the start was known: the localiser's default
#: around ``--initial-pose`` (5 cm, 5 cm, 5 degrees), in ``--prior-sigma`` units.
DEFAULT_PRIOR_SIGMA = (0.05, 0.05, 5.0)


def prior_covariance(sigma: tuple[float, float, float]) -> FloatArray:
    """diag(x_m, y_m, theta_deg)^2 as a (3, 3) covariance in m and rad."""
    x_m, y_m, theta_deg = sigma
    return np.diag([x_m * x_m, y_m * y_m, math.radians(theta_deg) ** 2])


@dataclass(frozen=True)
class RunBound:
    """The PCRB along one run and what it leaves out."""

    times_s: FloatArray
    #: sqrt(trace of the x-y block of the bound) at each ping.
    bound_m: FloatArray
    #: ``(draws, P)`` squared position errors of an estimator that attains the bound
    #: (:func:`beaconnav.localize.pcrb.pcrb_and_efficient_errors`); ``(0, P)`` if none drawn.
    efficient_squared_m2: FloatArray
    #: Pings that informed the bound (heard, or modelled as heard) and the others.
    informing_pings: int
    other_pings: int
    #: A floor plan was given (its walls can inform a filter that uses it).
    with_map: bool = False
    #: With a map: the least distance from the true path to a wall over the bound there, and
    #: where (t_s). A wall this many bound-sigmas away truncates (nearly) nothing of the
    #: posterior, so the map adds (nearly) no information there.
    wall_sigmas: tuple[float, float] | None = None


def run_bound(
    truth: Truth,
    deployment: Deployment,
    area: LocalizerMap | None = None,
    schedule: tuple[int, ...] | None = None,
    ping_period_s: float | None = None,
    sigma0_m: float | None = None,
    sigma_per_m: float | None = None,
    odometry: OdometryNoise | None = None,
    prior_sigma: tuple[float, float, float] = DEFAULT_PRIOR_SIGMA,
    draws: int = 0,
    seed: int = 0,
) -> RunBound:
    """The bound of one run: from the truth's pings and world header when it has them
    and neither ``schedule`` nor ``ping_period_s`` is given (noise arguments override only what
    they name); else from ``schedule`` (default: the board's, the deployment's first 8 beacons)
    at one ping per ``ping_period_s`` (default: the protocol's slot). ``prior_sigma``: how far
    the true start may be from the estimator's (x_m, y_m, theta_deg; zeros: known exactly).
    ``draws`` runs of an estimator that attains the bound are drawn (seeded with ``seed``)
    for the spread of RMSE / PCRB over one run."""
    beacons = BeaconTable.from_deployment(deployment)
    index = beacons.index_of()
    world = truth.world or {}
    recorded_noise = world.get("range_noise")
    noise = RangeNoiseModel.from_json_dict(
        recorded_noise if isinstance(recorded_noise, dict) else {}
    )
    if sigma0_m is not None:
        noise = replace(noise, sigma0_m=sigma0_m)
    if sigma_per_m is not None:
        noise = replace(noise, sigma_per_m=sigma_per_m)
    if odometry is None:
        recorded = world.get("odometry_noise")
        odometry = OdometryNoise(**recorded) if isinstance(recorded, dict) else OdometryNoise()
    receiver = world.get("receiver_height_m")
    heights = beacons.height_m - float(receiver) if receiver is not None else None
    where = str(truth.path) if truth.path is not None else "truth"
    start, stop = float(truth.poses[0, 0]), float(truth.poses[-1, 0])
    check_size(stop - start, "the truth's time span, in seconds,", "max_duration_s", where)
    if truth.pings and schedule is None and ping_period_s is None:
        unknown = sorted({b for _t, b, _h in truth.pings if b not in index})
        if unknown:
            raise InputFileError(
                where, f"pings of beacons {unknown} that the deployment does not have"
            )
        times = np.array([t for t, _b, _h in truth.pings])
        indices = [index[b] for _t, b, _h in truth.pings]
        # A ping that was heard informs the bound whatever kind of range it gave (the
        # estimator cannot tell a clean one from an outlier: the mixture's information).
        weights = [1.0 if heard else 0.0 for _t, _b, heard in truth.pings]
    else:
        ids = schedule if schedule is not None else tuple(deployment.beacon_ids()[:8])
        missing = [b for b in ids if b not in index]
        if missing:
            raise InputFileError(where, f"schedule names beacons {missing} not in the deployment")
        period_s = ping_period_s if ping_period_s is not None else DEFAULT_PING_PERIOD_S
        check_size(
            (stop - start) / period_s,
            f"the bound's time steps (one per --ping-period-s {period_s:g} s)",
            "max_samples",
            where,
        )
        times = np.arange(start, stop + 1e-9, period_s)
        indices = [index[ids[k % len(ids)]] for k in range(len(times))]
        visibility = Visibility(beacons, area)
        at = truth.at(times)
        heard_p = 1.0 - noise.dropout
        weights = [
            heard_p if bool(visibility.visible(i, at[k : k + 1, 0], at[k : k + 1, 1])[0]) else 0.0
            for k, i in enumerate(indices)
        ]
    bounds, squared = pcrb_and_efficient_errors(
        truth.poses,
        times,
        indices,
        weights,
        beacons,
        odometry,
        noise,
        prior_covariance(prior_sigma),
        heights,
        draws=draws,
        rng=np.random.default_rng(seed),
    )
    informing = sum(1 for w in weights if w > 0.0)
    return RunBound(
        times,
        position_bound_m(bounds),
        squared,
        informing,
        len(weights) - informing,
        with_map=area is not None,
        wall_sigmas=None if area is None else _wall_sigmas(truth, times, bounds, area.walls),
    )


def _wall_sigmas(
    truth: Truth, times: FloatArray, bounds: FloatArray, walls: FloatArray
) -> tuple[float, float] | None:
    """(least clearance / bound along the pings, its time): the bound's rms position error
    sqrt(P_xx + P_yy) is at least its sigma in any one direction, so this is a lower value."""
    bound_m = position_bound_m(bounds)
    segments = np.asarray(walls, dtype=np.float64).reshape(-1, 4)
    usable = bound_m > 0.0
    if not len(segments) or not np.any(usable):
        return None
    points = truth.at(times[usable])
    clearance = np.full(len(points), np.inf)
    start, along = segments[:, :2], segments[:, 2:] - segments[:, :2]
    length2 = np.maximum(np.einsum("ij,ij->i", along, along), 1e-18)
    chunk = max(1, 2_000_000 // len(segments))
    for first in range(0, len(points), chunk):
        block = points[first : first + chunk, None, :] - start[None, :, :]
        u = np.clip(np.einsum("pij,ij->pi", block, along) / length2, 0.0, 1.0)
        offset = block - u[:, :, None] * along[None, :, :]
        clearance[first : first + chunk] = np.sqrt(np.einsum("pij,pij->pi", offset, offset)).min(1)
    ratio = clearance / bound_m[usable]
    worst = int(np.argmin(ratio))
    return float(ratio[worst]), float(times[usable][worst])


def score_run(
    truth: Truth,
    estimates: FloatArray,
    bound: tuple[FloatArray, FloatArray] | RunBound | None = None,
) -> Score:
    """Errors of ``estimates`` against the truth; with ``bound`` also RMSE / PCRB (and, for a
    :class:`RunBound` with draws, the 5-95 % range of RMSE / PCRB an estimator that attains
    the bound has over one run, its errors taken at the same times)."""
    t0, t1 = float(truth.poses[0, 0]), float(truth.poses[-1, 0])
    inside = (estimates[:, 0] >= t0) & (estimates[:, 0] <= t1)
    used = estimates[inside]
    if len(used) == 0:
        raise ValueError("no estimate falls within the truth's time span")
    reference = truth.at(used[:, 0])
    errors = np.hypot(used[:, 1] - reference[:, 0], used[:, 2] - reference[:, 1])
    waypoints: list[WaypointError] = []
    for t_s, index, x, y in truth.markers:
        before = np.nonzero(estimates[:, 0] <= t_s + 1e-9)[0]
        if len(before) == 0:
            waypoints.append(WaypointError(index, t_s, None))
            continue
        last = estimates[before[-1]]
        if x is None or y is None:
            x, y = (float(v) for v in truth.at(np.array([t_s]))[0])
        waypoints.append(WaypointError(index, t_s, float(math.hypot(last[1] - x, last[2] - y))))
    result = Score(
        n_poses=len(used),
        rmse_m=float(math.sqrt(np.mean(errors * errors))),
        p95_m=float(np.percentile(errors, 95)),
        max_m=float(errors.max()),
        mean_m=float(errors.mean()),
        waypoints=waypoints,
        times_s=used[:, 0],
        errors_m=errors,
    )
    if bound is not None:
        bound_times, bound_m = (
            (bound.times_s, bound.bound_m) if isinstance(bound, RunBound) else bound
        )
        at_estimates = np.interp(used[:, 0], bound_times, bound_m)
        result.bound_m = at_estimates
        result.pcrb_rms_m = float(math.sqrt(np.mean(at_estimates * at_estimates)))
        if isinstance(bound, RunBound):
            result.bound_leaves_out = bound_leaves_out(bound)
            if len(bound.efficient_squared_m2) and result.pcrb_rms_m > 0.0:
                # Each estimate's time takes the efficient errors of the latest ping before it.
                at = np.clip(np.searchsorted(bound_times, used[:, 0], side="right") - 1, 0, None)
                mean_square = bound.efficient_squared_m2[:, at].mean(axis=1)
                ratios = np.sqrt(mean_square) / result.pcrb_rms_m
                low, median, high = np.percentile(ratios, [5.0, 50.0, 95.0])
                result.efficient_ratio = (float(low), float(median), float(high))
    return result


def bound_leaves_out(bound: RunBound) -> list[str]:
    """What the bound does not hold that a filter may use (none of it is smooth in the
    position, so no Fisher information holds it; docs/localize.md, "What the bound leaves
    out")."""
    notes = []
    if bound.with_map:
        where = ""
        if bound.wall_sigmas is not None:
            sigmas, t_s = bound.wall_sigmas
            where = (
                f" (along this run no wall comes closer than {sigmas:.1f} of the bound's sigmas, "
                f"at t = {t_s:.1f} s: "
                + (
                    "it can cut off (almost) nothing of the posterior)"
                    if sigmas >= 3.0
                    else "the filter may beat the bound there)"
                )
            )
        notes.append(
            "the walls: a filter that gives particles inside walls no weight knows the robot "
            "is in free space" + where
        )
    if bound.other_pings:
        notes.append(
            f"the {bound.other_pings} pings that gave no range: a filter that weighs timeouts "
            "learns the robot was outside that beam or behind a wall"
        )
    return notes
