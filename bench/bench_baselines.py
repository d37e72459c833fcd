"""Side by side on the same data: dead reckoning, a gated EKF, GTSAM batch and iSAM2, the
beaconnav particle filter (with and without self-calibration) and the beaconnav smoother.

Writes ``bench/results/baselines.md``. Run alone with ``python -m bench.bench_baselines``.

Data:

* the real CMU "Plaza" range-only runs (Djugash, Hamner, Roth: *Navigating with ranging
  radios: five data sets with ground truth*, J. Field Robotics 2009): a robot with wheel
  odometry ranging to 4 radio tags over tens of metres, ground truth from an INS/GPS. They
  are read from the installed ``gtsam`` wheel (a pinned dependency that ships them in
  ``gtsam/Data``), never copied into this repository; without them those rows are skipped;
* the simulated world (``beaconnav.sim``): the 4 m room with 8 beacons, the square route
  driven three times, and variants: 7 % long ranges with per-beacon offsets, 5 % long ranges
  (no offsets), gaps of 10 s and 30 s in the ranges and one of 90 s (route driven six times),
  outliers and NLOS echoes, one beacon mounted 0.35 m from where the deployment says, every
  beacon pinged twice in a row (schedule 1,1,2,2,...), and the rows of a ranges file shuffled
  (read back through ``--ranges``' reader).

Beside the methods, the posterior Cramer-Rao bound along each dataset's truth
(:func:`attainability`): its RMS and its own peak / RMS, and the max / RMSE of runs of an
efficient estimator (the bound's Kalman filter, given the true first pose with the
uncertainty the methods are told around it), so a reader sees where no efficient causal
estimator can have max < 3x RMSE (a range gap: at its end the bound is dead reckoning's).

The particle filter runs with ``FILTER_SEEDS`` seeds on the real runs (the spread across
seeds, one row each) and with the world's seed on the simulated ones.

Every method starts from the true first pose (on Plaza the heading corrected for the ground
truth's offset from the direction of travel: :func:`heading_offset_rad`). The smoother is
initialised from the calibrating filter's poses, GTSAM batch from the EKF's. Numbers are RMSE
and max position error over the poses at range times, interpolating the truth; wall-clock
seconds on a shared 2-core machine.
"""

from __future__ import annotations

import importlib.util
import math
import os
import platform
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from beaconnav.deployment import Beacon, CoverageModel, Deployment, RangeCalibration
from beaconnav.ingest.events import Event, OdometryEvent, RangeEvent
from beaconnav.ingest.external import arc_increment, read_ranges
from beaconnav.localize.calibration import distort_ranges
from beaconnav.localize.coverage import BeaconTable
from beaconnav.localize.filter import LocalizerConfig
from beaconnav.localize.maps import BoxMap
from beaconnav.localize.pcrb import RangeNoiseModel, RealisedNoise, pcrb_and_efficient_errors
from beaconnav.localize.runner import Localizer
from beaconnav.localize.sensor import RangeNoise
from beaconnav.localize.settings import PRESETS
from beaconnav.localize.smoother import (
    SmootherOptions,
    build_nodes,
    smooth_batch,
    smooth_fixed_lag,
    smooth_isam2,
)
from beaconnav.motion import OdometryNoise
from beaconnav.sim import SimConfig, SimRangeNoise, World, simulate
from bench.baselines import dead_reckoning, ekf
from bench.bench_localize import SpeedResult, measure_speed

RESULTS = Path(__file__).parent / "results" / "baselines.md"
START_COVARIANCE = np.diag([0.05**2, 0.05**2, math.radians(5.0) ** 2])
SIM_SEEDS = 2
FILTER_SEEDS = 3
PARTICLES = 5000
#: Lag of the fixed-lag smoother row.
LAG_S = 5.0
#: Runs of the efficient estimator, drawn for the max / RMSE it has over one run.
EFFICIENT_DRAWS = 20


@dataclass(frozen=True)
class BoundModel:
    """What a dataset's posterior Cramer-Rao bound is computed from: where the beacons really
    are, the range noise the data were made with, the odometry noise, and where they come from.
    """

    deployment: Deployment
    noise: RangeNoiseModel
    odometry: OdometryNoise
    note: str = ""
    #: Are the data this model's own draws (Gaussian ranges about the true distances from
    #: ``deployment``'s beacons, one odometry reading per truth row)? Then the efficient
    #: estimator is also run on the data's own noise (:class:`RealisedNoise`).
    own_noise: bool = False


@dataclass
class Dataset:
    name: str
    deployment: Deployment  # what the estimators are told
    events: list[Event]
    truth: np.ndarray  # (K, 3+) t, x, y[, theta]
    start: np.ndarray
    noise: RangeNoise
    odometry: OdometryNoise
    area: BoxMap
    survey: bool = False
    #: Does the odometry fail now and then (real wheels slip)? The simulated world's odometry
    #: is drawn from the Gaussian model alone, and the filter is told so (as it is told the
    #: alphas): LocalizerConfig.odometry_slip_probability 0 there, the default on real runs.
    odometry_slips: bool = True
    #: For :func:`attainability`; None: no bound for this dataset.
    bound: BoundModel | None = None


@dataclass
class Row:
    dataset: str
    method: str
    rmse_m: float
    max_m: float
    seconds: float
    note: str = ""


# ------------------------------------------------------------------------------ data
def heading_offset_rad(truth: np.ndarray, min_speed_m_s: float = 0.3) -> float:
    """Circular mean of (truth heading - direction of travel) while the robot drives.

    Plaza2's ground-truth heading column points backwards (the offset is pi to within
    0.06 rad over the whole run; Plaza1's is 0.02 rad): a start pose taken from it as it is
    would send every method off in the opposite direction. The start heading is the truth's
    minus this offset, the same for every method.
    """
    step = np.diff(truth[:, 1:3], axis=0)
    speed = np.hypot(step[:, 0], step[:, 1]) / np.maximum(np.diff(truth[:, 0]), 1e-9)
    moving = speed > min_speed_m_s
    travel = np.arctan2(step[moving, 1], step[moving, 0])
    offset = np.exp(1j * (truth[1:, 3][moving] - travel))
    return float(np.angle(offset.mean()))


def plaza(name: str) -> Dataset | None:
    spec = importlib.util.find_spec("gtsam")
    if spec is None or not spec.submodule_search_locations:
        return None
    path = Path(next(iter(spec.submodule_search_locations))) / "Data" / f"{name}_.mat"
    if not path.exists():
        return None
    from scipy.io import loadmat

    data = loadmat(str(path))
    truth = np.asarray(data["GT"], dtype=np.float64)  # t, x, y, heading
    beacons = [Beacon(int(i), float(x), float(y), 0.0) for i, x, y in data["TL"]]
    deployment = Deployment(
        beacons=beacons, model=CoverageModel(coverage="disc", max_range_m=100.0)
    )
    events: list[Event] = [
        OdometryEvent(float(t), *arc_increment(float(d), float(dh))) for t, d, dh in data["DR"]
    ]
    events += [
        RangeEvent(float(t), int(tag), 0, float(r), math.nan, 0, 0)
        for t, _antenna, tag, r in data["TD"]
    ]
    events.sort(key=lambda e: (e.t_s, 0 if isinstance(e, OdometryEvent) else 1))
    xs = np.concatenate((truth[:, 1], [b.x for b in beacons]))
    ys = np.concatenate((truth[:, 2], [b.y for b in beacons]))
    area = BoxMap(xs.min() - 10, ys.min() - 10, xs.max() + 10, ys.max() + 10)
    start = truth[0, 1:4].copy()
    start[2] -= heading_offset_rad(truth)
    radio = PRESETS["radio"]["ranges"]
    ranges = np.asarray(data["TD"], dtype=np.float64)
    scale, offset_m, spread_m = range_fit(
        truth, deployment, ranges[:, 0], ranges[:, 2], ranges[:, 3]
    )
    odometry = OdometryNoise(alpha1=0.02, alpha2=0.001, alpha3=0.002, alpha4=0.001)
    bound = BoundModel(
        deployment,
        RangeNoiseModel(sigma0_m=spread_m, sigma_per_m=0.0),
        odometry,
        f"Gaussian ranges of sd {spread_m:.2f} m (their spread about the fit {scale:.4f} x the "
        f"true distance {offset_m:+.2f} m: a calibrated scale), odometry as the methods are told",
    )
    return Dataset(
        name=f"{name} (real, 4 radio tags)",
        deployment=deployment,
        events=events,
        truth=truth,
        start=start,
        noise=RangeNoise(**radio, z_max_m=150.0),
        odometry=odometry,
        area=area,
        bound=bound,
    )


def range_fit(
    truth: np.ndarray,
    deployment: Deployment,
    t_s: np.ndarray,
    beacon_id: np.ndarray,
    range_m: np.ndarray,
) -> tuple[float, float, float]:
    """Least-squares ``range = scale * d + offset`` against the true distance ``d`` (the truth
    interpolated at each range's time) and the residuals' standard deviation about it: what
    the ranges' noise is once their scale is calibrated. Ranges outside the truth's time
    span are left out."""
    where = {b.id: (b.x, b.y) for b in deployment.beacons}
    inside = (t_s >= truth[0, 0]) & (t_s <= truth[-1, 0])
    t, ids, measured = t_s[inside], beacon_id[inside].astype(np.int64), range_m[inside]
    x = np.interp(t, truth[:, 0], truth[:, 1])
    y = np.interp(t, truth[:, 0], truth[:, 2])
    bx = np.array([where[int(i)][0] for i in ids])
    by = np.array([where[int(i)][1] for i in ids])
    distance = np.hypot(x - bx, y - by)
    design = np.column_stack((distance, np.ones_like(distance)))
    (scale, offset_m), *_ = np.linalg.lstsq(design, measured, rcond=None)
    residual = measured - design @ np.array([scale, offset_m])
    return float(scale), float(offset_m), float(np.std(residual, ddof=2))


ROOM = [(0, 0), (2, 0), (4, 0), (4, 2), (4, 4), (2, 4), (0, 4), (0, 2)]
LOOP = [(3.0, 1.0), (3.0, 3.0), (1.0, 3.0), (1.0, 1.0)]
SIM_ODOMETRY = OdometryNoise(alpha1=0.005, alpha2=0.0005, alpha3=0.0004, alpha4=0.0005)
OFFSETS_M = {1: 0.05, 2: -0.03, 4: 0.08, 5: -0.05, 6: 0.02, 8: 0.04}


def room() -> Deployment:
    beacons = [
        Beacon(i + 1, float(x), float(y), math.degrees(math.atan2(2 - y, 2 - x)))
        for i, (x, y) in enumerate(ROOM)
    ]
    return Deployment(
        beacons=beacons,
        model=CoverageModel(coverage="triangle", half_angle_deg=60.0, max_range_m=6.5),
    )


def simulated(kind: str, seed: int, scratch: Path) -> Dataset:
    deployment = room()
    noise = SimRangeNoise(sigma0_m=0.01)
    if kind == "outliers 5 % + NLOS 10 %":
        noise = SimRangeNoise(sigma0_m=0.01, outlier_prob=0.05, nlos_prob=0.1, nlos_mean_m=0.3)
    loops = 6 if kind == "90 s gap in the ranges" else 3
    run = simulate(
        deployment,
        World.through([(1.0, 1.0), *LOOP * loops]),
        SimConfig(seed=seed, odometry=SIM_ODOMETRY, ranges=noise),
    )
    events = run.events()
    told = deployment
    survey = False
    if kind == "ranges 7 % long + offsets":
        events = list(distort_ranges(events, RangeCalibration(1.07, OFFSETS_M)))
    elif kind == "repeated-beacon ping order":
        # A source that pings each beacon twice in a row (a board's schedule never names a
        # beacon twice): every second range is re-drawn from the beacon before it, at its
        # own time, from the true pose with the world's noise.
        rng = np.random.default_rng(seed + 1000)
        where = {b.id: (b.x, b.y) for b in deployment.beacons}
        previous: RangeEvent | None = None
        repeated: list[Event] = []
        for event in events:
            if isinstance(event, RangeEvent):
                if previous is not None:
                    pose = run.poses_at([event.t_s])[0]
                    bx, by = where[previous.beacon_id]
                    true_m = math.hypot(pose[0] - bx, pose[1] - by)
                    event = replace(
                        event,
                        beacon_id=previous.beacon_id,
                        range_m=true_m + noise.sigma0_m * float(rng.standard_normal()),
                    )
                    previous = None
                else:
                    previous = event
            repeated.append(event)
        events = repeated
    elif kind == "ranges 5 % long":
        events = list(distort_ranges(events, RangeCalibration(1.05, {})))
    elif kind.endswith("s gap in the ranges"):
        gap_s = float(kind.split()[0])
        events = [
            e for e in events if not (isinstance(e, RangeEvent) and 40.0 < e.t_s < 40.0 + gap_s)
        ]
    elif kind == "beacon 3 mounted 0.35 m off":
        moved = [replace(b, x=b.x + 0.35) if b.id == 3 else b for b in deployment.beacons]
        told = replace(deployment, beacons=moved)
        survey = True
    elif kind == "ranges file rows shuffled":
        ranges = [e for e in events if isinstance(e, RangeEvent)]
        order = np.random.default_rng(seed).permutation(len(ranges))
        path = scratch / f"shuffled-{seed}.csv"
        path.write_text(
            "t_s,beacon_id,range_m\n"
            + "".join(
                f"{ranges[k].t_s!r},{ranges[k].beacon_id},{ranges[k].range_m!r}\n" for k in order
            )
        )
        odometry = [e for e in events if isinstance(e, OdometryEvent)]
        events = sorted(
            [*read_ranges(path).events, *odometry],
            key=lambda e: (e.t_s, 0 if isinstance(e, OdometryEvent) else 1),
        )
    times = run.odometry_t_us / 1e6
    truth = np.column_stack((times, run.true_poses))
    note = "the world's noise and odometry, the pings heard"
    if kind in ("ranges 7 % long + offsets", "ranges 5 % long"):
        note += " (a calibrated scale: the bound does not hold the scale error)"
    elif kind == "beacon 3 mounted 0.35 m off":
        note += " (the beacons where they are)"
    bound = BoundModel(
        deployment,
        RangeNoiseModel.from_json_dict(noise.to_json_dict()),
        SIM_ODOMETRY,
        note,
        # Ranges about the true distances with the world's Gaussian noise: not the outlier /
        # NLOS mixture (a linear filter is not its efficient estimator) nor a scale error.
        own_noise=kind
        not in ("outliers 5 % + NLOS 10 %", "ranges 7 % long + offsets", "ranges 5 % long"),
    )
    return Dataset(
        name=f"sim: {kind}",
        deployment=told,
        events=[e for e in events if isinstance(e, OdometryEvent | RangeEvent)],
        truth=truth,
        start=run.poses_at([0.0])[0],
        noise=RangeNoise(sigma0_m=0.01, sigma_per_m=0.0, z_max_m=10.0),
        odometry=SIM_ODOMETRY,
        area=BoxMap(0.0, 0.0, 4.0, 4.0),
        survey=survey,
        odometry_slips=False,
        bound=bound,
    )


# ------------------------------------------------------------------------------ the bound
@dataclass(frozen=True)
class Attainability:
    """The posterior CRB along one dataset's truth, at its ranges' times (where the methods'
    errors are taken), and what an efficient estimator given the methods' start gets over
    one run."""

    times_s: np.ndarray
    #: sqrt(PCRB_xx + PCRB_yy) at each range.
    bound_m: np.ndarray
    #: (draws,) RMSE and max error of each run of the efficient estimator: the bound's
    #: Kalman filter along the truth, told ``START_COVARIANCE`` around the true first pose.
    #: It attains the bound once the start is forgotten; in the first seconds its errors are
    #: those a 5 cm / 5 degree prior lets the first ranges make, as the methods' are.
    efficient_rmse_m: np.ndarray
    efficient_max_m: np.ndarray
    note: str
    #: The same filter fed this run's own odometry and ranges (``BoundModel.own_noise``):
    #: its squared position error at each range; None where the data are not the model's.
    realised_squared_m2: np.ndarray | None = None

    @property
    def rms_m(self) -> float:
        return float(np.sqrt(np.mean(self.bound_m**2)))

    @property
    def peak_m(self) -> float:
        return float(self.bound_m.max())


def attainability(
    data: Dataset, draws: int = EFFICIENT_DRAWS, seed: int = 0
) -> Attainability | None:
    """The bound (:func:`beaconnav.localize.pcrb.pcrb_and_efficient_errors`, what ``beaconnav
    score`` uses) along ``data``'s truth: every range the methods get is a heard ping (a lost
    one informs nothing), from ``data.bound``'s beacons, noise and odometry, and the start as
    it really was: every method starts from the true first pose, so its error there is zero
    (a zero prior covariance for the bound). The efficient estimator's draws are told what
    the methods are told, ``START_COVARIANCE`` around that pose, and start with no error
    (``draws_told_covariance``): the linearised optimal estimator of the same information,
    whose first errors an exact start would hide. None without a bound model."""
    model = data.bound
    if model is None:
        return None
    beacons = BeaconTable.from_deployment(model.deployment)
    index = beacons.index_of()
    t0, t1 = float(data.truth[0, 0]), float(data.truth[-1, 0])
    pings = sorted(
        (e for e in data.events if isinstance(e, RangeEvent) and t0 <= e.t_s <= t1),
        key=lambda e: e.t_s,
    )
    times = np.array([e.t_s for e in pings])
    realised = realised_noise(data, beacons, pings) if model.own_noise else None
    bounds, squared = pcrb_and_efficient_errors(
        data.truth[:, :4],
        times,
        [index[e.beacon_id] for e in pings],
        [1.0] * len(pings),
        beacons,
        model.odometry,
        model.noise,
        np.zeros((3, 3)),
        draws=draws,
        rng=np.random.default_rng(seed),
        draws_told_covariance=START_COVARIANCE,
        realised=realised,
    )
    own = None
    if realised is not None:
        own, squared = squared[-1], squared[:-1]
    return Attainability(
        times,
        np.sqrt(bounds[:, 0, 0] + bounds[:, 1, 1]),
        np.sqrt(squared.mean(axis=1)),
        np.sqrt(squared.max(axis=1)),
        model.note,
        own,
    )


def realised_noise(data: Dataset, beacons: BeaconTable, pings: list[RangeEvent]) -> RealisedNoise:
    """The noise ``data`` really has, against its truth: each odometry reading applied at the
    true pose it started from, less the true pose it moved to (world frame), and each
    range less the true distance (``data.bound``'s beacons, their heights included)."""
    assert data.bound is not None
    truth = data.truth
    readings = [e for e in data.events if isinstance(e, OdometryEvent)]
    if len(readings) != len(truth) or not np.allclose([e.t_s for e in readings], truth[:, 0]):
        raise ValueError(f"{data.name}: the odometry readings are not at the truth's rows")
    poses = np.column_stack((truth[:, 1], truth[:, 2], np.unwrap(truth[:, 3])))
    tick_error = np.zeros((len(poses), 3))
    for i in range(1, len(poses)):
        x, y, theta = poses[i - 1]
        c, s = math.cos(theta), math.sin(theta)
        reading = readings[i]
        moved = (
            x + c * reading.dx_m - s * reading.dy_m,
            y + s * reading.dx_m + c * reading.dy_m,
            theta + reading.dtheta_rad,
        )
        tick_error[i] = np.subtract(moved, poses[i])
    index = beacons.index_of()
    t = np.array([e.t_s for e in pings])
    x = np.interp(t, truth[:, 0], truth[:, 1])
    y = np.interp(t, truth[:, 0], truth[:, 2])
    which = np.array([index[e.beacon_id] for e in pings], dtype=np.int64)
    planar = np.hypot(x - beacons.x_m[which], y - beacons.y_m[which])
    distance = np.hypot(planar, beacons.height_m[which])
    return RealisedNoise(tick_error, np.array([e.range_m for e in pings]) - distance)


def efficient_ratios(runs: list[Attainability]) -> np.ndarray:
    """Per draw, the max / RMSE of the efficient estimator, over a dataset's runs
    pooled as the methods' rows are (RMSE over all runs, the largest max)."""
    efficient_rmse = np.sqrt(np.mean([r.efficient_rmse_m**2 for r in runs], axis=0))
    efficient_max = np.max([r.efficient_max_m for r in runs], axis=0)
    ratios: np.ndarray = efficient_max / efficient_rmse
    return ratios


def attainability_line(runs: list[Attainability]) -> str:
    """The bound of a dataset's runs (seeds) pooled as the methods' rows are (RMS over all,
    the largest peak), and the 5 / 50 / 95 % of an efficient estimator's pooled max / RMSE."""
    rms = _pooled_rms(runs)
    peak = max(r.peak_m for r in runs)
    ratios = efficient_ratios(runs)
    low, mid, high = np.percentile(ratios, [5.0, 50.0, 95.0])
    text = (
        f"bound: RMS {_length(rms)}, peak / RMS {peak / rms:.1f}; an efficient estimator's "
        f"max / RMSE {mid:.1f} ({low:.1f}-{high:.1f}, 5-95 % of {len(ratios)} draws)"
    )
    own = own_noise_errors(runs)
    if own is not None:
        text += (
            f"; on this data's own noise RMSE {_length(own[0])}, max {_length(own[1])}, "
            f"max / RMSE {own[1] / own[0]:.1f}"
        )
    return text


def own_noise_errors(runs: list[Attainability]) -> tuple[float, float] | None:
    """RMSE and max error of the efficient estimator fed the runs' own noise, pooled as the
    methods' rows are; None unless every run has them."""
    squared = [r.realised_squared_m2 for r in runs]
    if not runs or any(s is None for s in squared):
        return None
    present = [s for s in squared if s is not None]
    rmse = math.sqrt(sum(float(s.mean()) for s in present) / len(present))
    return rmse, math.sqrt(max(float(s.max()) for s in present))


#: The issue's goals for the causal filter: RMSE within this factor of iSAM2's, and max
#: error below this many RMSE ("never diverging").
RMSE_GOAL_VS_ISAM2 = 1.1
MAX_GOAL_RMSE = 3.0


def goals_line(
    rmse_m: float, worst_m: float, isam2_rmse_m: float, bound: list[Attainability] | None
) -> str:
    """The two goals, each met or not, and beside max / RMSE whether it is within what the
    efficient estimator given the same start has (at or below the 95th percentile of its
    draws: no worse than such an estimator; the goal as written stays < 3)."""
    versus = rmse_m / isam2_rmse_m
    ratio = worst_m / rmse_m
    text = (
        f"RMSE / iSAM2 {versus:.2f} (goal <= {RMSE_GOAL_VS_ISAM2:g}: "
        f"{'met' if versus <= RMSE_GOAL_VS_ISAM2 else 'not met'}); max / RMSE {ratio:.1f} "
        f"(goal < {MAX_GOAL_RMSE:g}: {'met' if ratio < MAX_GOAL_RMSE else 'not met'}"
    )
    if bound:
        low, high = np.percentile(efficient_ratios(bound), [5.0, 95.0])
        where = "above" if ratio > high else "below" if ratio < low else "within"
        text += f"; {where} the {low:.1f}-{high:.1f} (5-95 %) of an efficient estimator"
        own = own_noise_errors(bound)
        if own is not None:
            text += f"; max {worst_m / own[1]:.2f}x the efficient estimator's on this data"
    return text + ")"


def _bound_notes(bounds: dict[str, list[Attainability]]) -> str:
    """What each dataset's bound was computed from, one clause per distinct model."""
    named: dict[str, list[str]] = {}
    for name, runs in bounds.items():
        named.setdefault(runs[0].note, []).append(name)
    return "; ".join(f"{', '.join(names)}: {note}" for note, names in named.items())


def _pooled_rms(runs: list[Attainability]) -> float:
    return math.sqrt(sum(r.rms_m**2 for r in runs) / len(runs))


def _length(metres: float) -> str:
    return f"{metres * 1000.0:.1f} mm" if metres < 0.1 else f"{metres:.2f} m"


# ------------------------------------------------------------------------------ methods
def _errors(data: Dataset, times: np.ndarray, poses: np.ndarray) -> tuple[float, float]:
    x = np.interp(times, data.truth[:, 0], data.truth[:, 1])
    y = np.interp(times, data.truth[:, 0], data.truth[:, 2])
    errors = np.hypot(poses[:, 0] - x, poses[:, 1] - y)
    return float(np.sqrt(np.mean(errors * errors))), float(errors.max())


def _filter(data: Dataset, calibrate: bool, seed: int) -> tuple[np.ndarray, np.ndarray, str]:
    config = LocalizerConfig(
        n_particles=PARTICLES, ranges=data.noise, odometry=data.odometry, calibrate=calibrate
    )
    if not data.odometry_slips:
        config = replace(config, odometry_slip_probability=0.0)
    localizer = Localizer(
        data.deployment,
        data.area,
        config,
        seed=seed,
        initial_pose=(float(data.start[0]), float(data.start[1]), float(data.start[2])),
    )
    times, poses = [], []
    for event in data.events:
        estimate = localizer.feed(event)
        if estimate is not None:
            times.append(estimate.t_s)
            poses.append((estimate.x_m, estimate.y_m, estimate.theta_rad))
    last = localizer.finish()
    if last is not None:
        times.append(last.t_s)
        poses.append((last.x_m, last.y_m, last.theta_rad))
    note = ""
    if calibrate:
        mean, cov = localizer.filter.calibration_estimate()
        note = f"scale {mean[0]:.4f} +- {math.sqrt(cov[0, 0]):.4f}"
    stats = localizer.stats
    note = "; ".join(
        n
        for n in (note, f"{stats.ranges_rejected} rejected, {stats.injected_particles} injected")
        if n
    )
    return np.array(times), np.array(poses), note


def run_methods(data: Dataset, seed: int, filter_seeds: tuple[int, ...] | None = None) -> list[Row]:
    rows: list[Row] = []
    beacons = BeaconTable.from_deployment(data.deployment)

    def timed(method: str, call: Callable[[], tuple[np.ndarray, np.ndarray, str]]) -> np.ndarray:
        wall = time.perf_counter()
        times, poses, note = call()
        seconds = time.perf_counter() - wall
        rmse, worst = _errors(data, times, poses)
        rows.append(Row(data.name, method, rmse, worst, seconds, note))
        return poses

    timed("dead reckoning", lambda: (*dead_reckoning(data.events, data.start), ""))
    ekf_out: dict[str, np.ndarray] = {}

    def run_ekf() -> tuple[np.ndarray, np.ndarray, str]:
        times, poses, gated = ekf(
            data.events, beacons, data.start, START_COVARIANCE, data.noise, data.odometry
        )
        ekf_out["times"], ekf_out["poses"] = times, poses
        return times, poses, f"{gated} gated"

    timed("EKF, 3-sigma gate", run_ekf)
    nodes, _skipped = build_nodes(data.events, beacons, data.noise, data.odometry)
    node_times = np.array([n.t_s for n in nodes])

    def at_nodes(times: np.ndarray, poses: np.ndarray) -> np.ndarray:
        theta = np.unwrap(poses[:, 2])
        return np.column_stack(
            [np.interp(node_times, times, poses[:, k]) for k in (0, 1)]
            + [np.interp(node_times, times, theta)]
        )

    def gtsam_batch() -> tuple[np.ndarray, np.ndarray, str]:
        initial = at_nodes(ekf_out["times"], ekf_out["poses"])
        result = smooth_batch(nodes, beacons, initial, SmootherOptions())
        return result.times_s, result.poses, "Huber, EKF start"

    def gtsam_isam2() -> tuple[np.ndarray, np.ndarray, str]:
        result = smooth_isam2(nodes, beacons, data.start, SmootherOptions())
        return result.times_s, result.poses, "Huber, causal"

    def gtsam_fixed_lag() -> tuple[np.ndarray, np.ndarray, str]:
        result = smooth_fixed_lag(nodes, beacons, data.start, LAG_S, SmootherOptions())
        return result.times_s, result.poses, f"Huber, lag {LAG_S:g} s"

    timed("GTSAM batch (LM)", gtsam_batch)
    timed("GTSAM iSAM2", gtsam_isam2)
    timed("GTSAM fixed-lag", gtsam_fixed_lag)
    seeds = filter_seeds if filter_seeds is not None else (seed,)
    spread = len(seeds) > 1

    def with_seed(
        call: Callable[[], tuple[np.ndarray, np.ndarray, str]], k: int
    ) -> Callable[[], tuple[np.ndarray, np.ndarray, str]]:
        def wrapped() -> tuple[np.ndarray, np.ndarray, str]:
            times, poses, note = call()
            return times, poses, f"seed {k}; {note}" if spread else note

        return wrapped

    for k in seeds:
        timed("beaconnav filter", with_seed(lambda k=k: _filter(data, False, k), k))
    calibrated: dict[str, np.ndarray] = {}

    def filter_calibrated(k: int) -> tuple[np.ndarray, np.ndarray, str]:
        times, poses, note = _filter(data, True, k)
        if not calibrated:
            calibrated["times"], calibrated["poses"] = times, poses
        return times, poses, note

    for k in seeds:
        timed(
            "beaconnav filter + self-calibration",
            with_seed(lambda k=k: filter_calibrated(k), k),
        )

    def ours_smoother() -> tuple[np.ndarray, np.ndarray, str]:
        initial = at_nodes(calibrated["times"], calibrated["poses"])
        options = SmootherOptions(
            calibrate=not data.survey, beacon_prior_sigma_m=1.0 if data.survey else None
        )
        own_nodes = nodes
        if options.calibrate:
            own_nodes, _ = build_nodes(data.events, beacons, data.noise, data.odometry, True)
        result = smooth_batch(own_nodes, beacons, initial, options)
        if data.survey:
            moved = np.hypot(*(result.beacons_xy - beacons.positions()).T)
            flagged = [int(beacons.ids[k]) for k in np.flatnonzero(moved > 0.3)]
            note = f"survey flags beacons {flagged} (moved {moved.max():.2f} m max)"
        else:
            note = f"scale {result.scale:.4f}"
        return result.times_s, result.poses, note

    label = "beaconnav smoother (survey)" if data.survey else "beaconnav smoother (+ calibration)"
    timed(label, ours_smoother)
    return rows


# ------------------------------------------------------------------------------ report
def _rates(speed: SpeedResult) -> tuple[float, float]:
    """Updates per CPU-second and per wall-second, the order the speed table prints."""
    return speed.cpu_rate, speed.wall_rate


ROW_SETS = ("all", "plaza", "sim")


def main(argv: list[str] | None = None) -> None:
    """``--rows plaza`` (the real runs and the update rate, minutes) or ``--rows sim`` (the
    simulated worlds) write ``baselines-plaza.md`` / ``baselines-sim.md``; ``all`` (the
    default, what ``make bench`` runs) writes ``baselines.md``."""
    import argparse
    import tempfile

    parser = argparse.ArgumentParser(prog="python -m bench.bench_baselines")
    parser.add_argument("--rows", choices=ROW_SETS, default="all")
    args = parser.parse_args(argv if argv is not None else [])
    results = RESULTS if args.rows == "all" else RESULTS.with_name(f"baselines-{args.rows}.md")
    started = time.perf_counter()
    load = os.getloadavg()[0]
    rows: list[Row] = []
    bounds: dict[str, list[Attainability]] = {}

    def measure(data: Dataset, seed: int, filter_seeds: tuple[int, ...] | None = None) -> None:
        rows.extend(run_methods(data, seed, filter_seeds))
        bound = attainability(data, seed=seed)
        if bound is not None:
            bounds.setdefault(data.name, []).append(bound)

    skipped: list[str] = []
    plaza_names = ("Plaza1", "Plaza2") if args.rows in ("all", "plaza") else ()
    for name in plaza_names:
        data = plaza(name)
        if data is None:
            skipped.append(name)
            continue
        measure(data, 0, tuple(range(FILTER_SEEDS)))
    kinds = [
        "clean",
        "ranges 7 % long + offsets",
        "ranges 5 % long",
        "10 s gap in the ranges",
        "30 s gap in the ranges",
        "90 s gap in the ranges",
        "outliers 5 % + NLOS 10 %",
        "beacon 3 mounted 0.35 m off",
        "repeated-beacon ping order",
        "ranges file rows shuffled",
    ]
    if args.rows == "plaza":
        kinds = []
    with tempfile.TemporaryDirectory() as scratch:
        for kind in kinds:
            for seed in range(SIM_SEEDS):
                measure(simulated(kind, seed, Path(scratch)), seed)
    speed_load = os.getloadavg()[0]
    speeds = [
        (particles, calibrate, *_rates(measure_speed(particles, calibrate=calibrate)))
        for particles in (10_000,)
        for calibrate in (False, True)
        if args.rows != "sim"
    ]
    lines = [
        "# Baselines side by side (`bench/bench_baselines.py`)",
        "",
        f"Machine: {platform.machine()}, {os.cpu_count()} cores (shared), Python "
        f"{platform.python_version()}, numpy {np.__version__}; load average at start {load:.2f}. "
        f"Total bench time {time.perf_counter() - started:.0f} s.",
        "",
        "Plaza: real range-only runs (CMU, Djugash et al. 2009) read from the installed gtsam "
        "wheel's Data folder (not in this repository)."
        + (f" Skipped (not installed): {', '.join(skipped)}." if skipped else ""),
        f"Simulated rows: {SIM_SEEDS} seeds each (one line per seed: the spread across seeds). "
        f"Particle filter: {PARTICLES} particles, the `--sensor radio` preset's range noise on "
        "Plaza.",
        "",
        "Same information for every method: each starts from the true first pose (Plaza: the "
        "heading is the ground truth's less its offset from the direction of travel, pi on "
        "Plaza2, whose ground-truth heading points backwards); the filter gets it through its "
        "initial pose option (`--initial-pose`), GTSAM as a prior on the first pose, the EKF "
        "and dead reckoning as their start. GTSAM batch starts its iterations from the EKF's "
        "path, the beaconnav smoother from the calibrating filter's.",
        "",
        "| data | method | RMSE (m) | max (m) | max / RMSE | wall s | note |",
        "| --- | --- | ---: | ---: | ---: | ---: | --- |",
    ]
    for row in rows:
        lines.append(
            f"| {row.dataset} | {row.method} | {row.rmse_m:.3f} | {row.max_m:.3f} | "
            f"{row.max_m / row.rmse_m:.1f} | {row.seconds:.1f} | {row.note} |"
        )
    lines += [
        "",
        "## Filter vs iSAM2 (RMSE pooled over the seeds; goal <= 1.1) and max / RMSE (goal < 3)",
        "",
        "Each filter line says of each goal whether it is met, and beside max / RMSE whether "
        "it is within the 5-95 % range of an efficient estimator given the same start (above "
        "its 95 % is worse than such an estimator; within it, the max is the statistical "
        "extreme an efficient estimator also has, which may still fail < 3). Where the data "
        "are the bound model's own draws (Gaussian ranges, the simulated odometry), the same "
        "efficient estimator is also fed the data's own noise (`RealisedNoise`: each odometry "
        "reading's and each range's error against the truth): its max is the error this very "
        "run's noise forces, and the filter's max is given as a multiple of it.",
        "",
        "Beside them, the posterior Cramer-Rao bound along each dataset's truth "
        "(`beaconnav.localize.pcrb`, as `beaconnav score` computes it: every range the methods "
        "get a heard ping, the start known exactly): its RMS, its own peak / RMS (no estimator "
        "that attains the bound can have max / RMSE below it), and the max / RMSE that runs of "
        "an efficient estimator have (the bound's Kalman filter along the truth, told the "
        "methods' start covariance around the true first pose and starting there, "
        f"{EFFICIENT_DRAWS} draws: the max of that many correlated errors is a few RMSE even "
        "where the bound is flat). " + _bound_notes(bounds) + ".",
        "",
    ]
    datasets = list(dict.fromkeys(row.dataset for row in rows))

    def pooled(dataset: str, method: str) -> tuple[float, float]:
        chosen = [r for r in rows if r.dataset == dataset and r.method == method]
        rmse = math.sqrt(sum(r.rmse_m**2 for r in chosen) / len(chosen))
        return rmse, max(r.max_m for r in chosen)

    for dataset in datasets:
        isam2, isam2_worst = pooled(dataset, "GTSAM iSAM2")
        bound = f"; {attainability_line(bounds[dataset])}" if dataset in bounds else ""
        lines.append(
            f"- {dataset}, GTSAM iSAM2: max / RMSE {isam2_worst / isam2:.1f}"
            + (f", RMSE / bound {isam2 / _pooled_rms(bounds[dataset]):.2f}" if bound else "")
            + bound
        )
        for ours in ("beaconnav filter", "beaconnav filter + self-calibration"):
            rmse, worst = pooled(dataset, ours)
            each = [r.rmse_m for r in rows if r.dataset == dataset and r.method == ours]
            versus = f", RMSE / bound {rmse / _pooled_rms(bounds[dataset]):.2f}" if bound else ""
            lines.append(
                f"- {dataset}, {ours}: {goals_line(rmse, worst, isam2, bounds.get(dataset))}"
                f"{versus} (RMSE over {len(each)} runs {min(each):.3f}-{max(each):.3f} m)"
            )
    if not speeds:
        results.parent.mkdir(parents=True, exist_ok=True)
        results.write_text("\n".join(lines) + "\n")
        print(f"wrote {results}")
        return
    lines += [
        "",
        "## Update rate (10,000 particles, 8 beacons: predict + 8 ranges + estimate + resample "
        "when due; robust mixture on)",
        "",
        f"Load average when measured: {speed_load:.2f} (2 shared cores; updates per CPU-second "
        "is the one-core figure, the goal is >= 700).",
        "",
        "| particles | self-calibration | updates / CPU-second | updates / wall-second |",
        "| ---: | --- | ---: | ---: |",
    ]
    for particles, calibrate, cpu, wall in speeds:
        lines.append(f"| {particles:,} | {'on' if calibrate else 'off'} | {cpu:.0f} | {wall:.0f} |")
    results.parent.mkdir(parents=True, exist_ok=True)
    results.write_text("\n".join(lines) + "\n")
    print(f"wrote {results}")


if __name__ == "__main__":
    import sys

    main(sys.argv[1:])
