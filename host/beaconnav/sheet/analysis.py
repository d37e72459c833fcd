"""How well a deployment serves its route: classes, blind stretches, losses, predicted accuracy.

Everything comes from the placement evaluation (:mod:`beaconnav.placement`): the coverage
matrix of the deployed poses against the route samples, the class of every sample and the
objective. On top of it:

* **worst single-beacon loss**: the deployment re-evaluated with each beacon removed in turn;
* **blind stretches**: runs of consecutive route samples that no beacon covers;
* **predicted accuracy**: the placement's localisation-aware model
  (:mod:`beaconnav.placement.route_model`: an EKF covariance recursion along the ordered route,
  odometry between fixes, the board's round-robin pings), with the parameters the deployment
  was planned with (its ``score.route``) or that model's defaults. The single-beacon losses
  are :func:`beaconnav.placement.faults.single_beacon_losses` (a dead beacon keeps its slot).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from beaconnav._types import FloatArray, IntArray
from beaconnav.deployment import CLASS_NAMES, CoverageClass, Deployment
from beaconnav.placement.faults import single_beacon_losses
from beaconnav.placement.inputs import Inputs
from beaconnav.placement.problem import PlacementProblem, class_fractions
from beaconnav.placement.route_model import (
    RouteModel,
    RouteProblem,
    RouteScore,
    route_problem,
    score_placement,
)

#: Blind stretches shorter than this are not listed one by one (they still count in totals).
MIN_LISTED_BLIND_M = 0.5


@dataclass(frozen=True)
class BlindStretch:
    start_xy: tuple[float, float]
    end_xy: tuple[float, float]
    length_m: float


@dataclass(frozen=True)
class BeaconLoss:
    """The deployment without one beacon."""

    beacon_id: int
    utility: float
    utility_loss: float
    heard_fraction: float
    well_seen_fraction: float
    worst_error_m: float  # predicted worst (weighted) position error without the beacon
    longest_blind_m: float


@dataclass(frozen=True)
class RouteAnalysis:
    sample_xy: FloatArray
    sample_class: IntArray
    sample_length_m: FloatArray
    polyline_xy: FloatArray
    length_m: float
    utility: float
    fractions: dict[str, float]
    losses: list[BeaconLoss]
    #: Predicted RMS position error per sample (m), the route model's sigma.
    accuracy_m: FloatArray
    blind: list[BlindStretch]
    predicted: RouteScore
    #: Which number ranks the single-beacon losses: "route" (predicted worst error, the
    #: default objective of ``place``) or "paper" (the paper's utility).
    objective: str = "route"
    #: The blind-stretch limit the deployment was planned with (``place --max-blind-m``).
    max_blind_m: float | None = None

    @property
    def heard_fraction(self) -> float:
        return 1.0 - self.fractions["0"]

    @property
    def well_seen_fraction(self) -> float:
        return self.fractions["well_seen"]

    @property
    def worst_loss(self) -> BeaconLoss | None:
        """The beacon whose loss hurts most, by the objective the deployment was planned with
        (route: a broken blind-stretch limit first, then the predicted worst error)."""
        if not self.losses:
            return None
        if self.objective == "paper":
            return max(self.losses, key=lambda loss: (loss.utility_loss, -loss.beacon_id))
        limit = self.max_blind_m

        def key(loss: BeaconLoss) -> tuple[float, float, int]:
            # As ``place`` ranks placements: breaking the blind-stretch limit is worse than
            # any predicted error.
            violation = 0.0 if limit is None else max(0.0, loss.longest_blind_m - limit)
            return violation, loss.worst_error_m, -loss.beacon_id

        return max(self.losses, key=key)

    def accuracy_percentiles_m(self) -> tuple[float, float] | None:
        """(median, 95th percentile) of the predicted error by path length."""
        known = np.isfinite(self.accuracy_m)
        if not np.any(known):
            return None
        values = self.accuracy_m[known]
        weights = self.sample_length_m[known]
        order = np.argsort(values)
        ranked = values[order]
        cumulative = np.cumsum(weights[order]) / np.sum(weights)
        median = float(ranked[min(int(np.searchsorted(cumulative, 0.5)), ranked.size - 1)])
        p95 = float(ranked[min(int(np.searchsorted(cumulative, 0.95)), ranked.size - 1)])
        return median, p95


def planned_objective(deployment: Deployment) -> str:
    """ "route" or "paper": what ``place`` optimised (files from before the route objective
    carry the paper's utility only)."""
    score = deployment.score or {}
    if "objective" in score:
        return str(score["objective"])
    return "paper" if score and "route" not in score else "route"


def _planned_max_blind_m(deployment: Deployment) -> float | None:
    value = ((deployment.score or {}).get("route") or {}).get("max_blind_m")
    return None if value is None else float(value)


def route_model_of(deployment: Deployment) -> RouteModel:
    """The route model the deployment was planned with (``score.route``), else the default."""
    planned = (deployment.score or {}).get("route") or {}
    defaults = RouteModel()
    return RouteModel(
        speed_mps=float(planned.get("speed_mps", defaults.speed_mps)),
        range_sigma0_m=float(planned.get("range_sigma0_m", defaults.range_sigma0_m)),
        range_sigma_per_m=float(planned.get("range_sigma_per_m", defaults.range_sigma_per_m)),
        p_clean=float(planned.get("p_clean", defaults.p_clean)),
        quantile=float(planned.get("quantile", defaults.quantile)),
    )


def blind_stretches(
    sample_xy: FloatArray, sample_class: IntArray, sample_length_m: FloatArray
) -> list[BlindStretch]:
    """Runs of consecutive samples in class 0, longest first."""
    result: list[BlindStretch] = []
    blind = sample_class == CoverageClass.NONE
    padded = np.concatenate([[False], blind, [False]]).astype(np.int8)
    starts = np.flatnonzero(np.diff(padded) == 1)
    ends = np.flatnonzero(np.diff(padded) == -1)
    for start, end in zip(starts, ends, strict=True):
        length = float(np.sum(sample_length_m[start:end]))
        result.append(
            BlindStretch(
                start_xy=(float(sample_xy[start, 0]), float(sample_xy[start, 1])),
                end_xy=(float(sample_xy[end - 1, 0]), float(sample_xy[end - 1, 1])),
                length_m=length,
            )
        )
    result.sort(key=lambda stretch: -stretch.length_m)
    return result


def analyse_route(
    deployment: Deployment, inputs: Inputs, problem: PlacementProblem
) -> RouteAnalysis:
    """``problem`` has one candidate per deployed beacon, in the deployment's order."""
    everything = np.arange(problem.k, dtype=np.int64)
    classes = problem.classes(everything)
    utility = problem.evaluate(everything)
    fractions = class_fractions(problem, everything)
    model = route_model_of(deployment)
    path = inputs.path

    def route(n_beacons: int) -> RouteProblem:
        return route_problem(
            problem.covers,
            problem.candidate_xy,
            problem.sample_xy,
            path.sample_w,
            path.sample_length_m,
            n_beacons,
            model,
        )

    rp = route(problem.k)
    predicted = score_placement(rp, everything)
    losses = []
    if problem.k > 1:
        # A dead beacon keeps its slot in the board's round robin: the same route problem.
        faults = single_beacon_losses(problem, rp, everything.tolist())
        for beacon, fault in zip(deployment.beacons, faults, strict=True):
            without = class_fractions(problem, np.delete(everything, fault.position))
            losses.append(
                BeaconLoss(
                    beacon_id=beacon.id,
                    utility=fault.utility,
                    utility_loss=fault.utility_loss,
                    heard_fraction=1.0 - without["0"],
                    well_seen_fraction=without["well_seen"],
                    worst_error_m=fault.worst_m,
                    longest_blind_m=fault.longest_blind_m,
                )
            )
    sample_length = np.asarray(path.sample_length_m, dtype=np.float64)
    return RouteAnalysis(
        sample_xy=np.asarray(problem.sample_xy),
        sample_class=classes,
        sample_length_m=sample_length,
        polyline_xy=np.asarray(path.polyline_xy),
        length_m=path.length_m,
        utility=utility,
        fractions={name: float(fractions[name]) for name in CLASS_NAMES},
        losses=losses,
        accuracy_m=np.asarray(predicted.sigma_m, dtype=np.float64),
        blind=blind_stretches(np.asarray(problem.sample_xy), classes, sample_length),
        predicted=predicted,
        objective=planned_objective(deployment),
        max_blind_m=_planned_max_blind_m(deployment),
    )


__all__ = [
    "MIN_LISTED_BLIND_M",
    "BeaconLoss",
    "BlindStretch",
    "RouteAnalysis",
    "analyse_route",
    "blind_stretches",
    "route_model_of",
]
