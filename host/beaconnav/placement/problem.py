"""The placement problem as solvers see it: who covers what, and what each class is worth.

This module is the interface between the model (maps, candidate poses, coverage, line of sight)
and the search / exact solvers in :mod:`beaconnav.placement.search` and
:mod:`beaconnav.placement.exact`. Everything a solver needs is a dense boolean matrix
``covers[i, j]`` (candidate pose ``i`` is heard at path sample ``j``: inside its coverage shape
and in line of sight) plus positions for the well-seen (convex hull) test.

A data-only leaf: it imports nothing else from ``beaconnav.placement`` (problems are built by
:func:`beaconnav.placement.build.build_problem`).

Classes per path sample (:class:`beaconnav.deployment.CoverageClass`), for a chosen set of
poses (paper, section IV-C/D):

====  ============  ===============================================================
 id   name          condition
====  ============  ===============================================================
 0    ``"0"``       no chosen beacon covers the sample
 1    ``"1"``       exactly one
 2    ``"2"``       exactly two
 3    well_heard    three or more, and the sample is *not* in their convex hull
 4    well_seen     three or more, and the sample lies in the closed convex hull of
                    the positions of the beacons that cover it
====  ============  ===============================================================

"In the closed convex hull" is decided by the half-plane test: a point ``x`` is outside the
hull of a point set ``P`` iff some open half-plane whose boundary passes through ``x`` holds
all of ``P``. Points on the hull boundary (collinear with two covering beacons and between
them) count as inside; a beacon exactly at the sample counts as inside. The test uses a
relative tolerance of ``HULL_SIN_TOLERANCE`` on the sine of the angle between directions.

The objective is ``f = sum_j sample_weight[j] * utility[class_j]``, where
``sample_weight[j] = w(x_j) * ds_j`` (path weight times the path length the sample stands
for), i.e. the paper's ``f(m, p, B) = integral of w(x) u(x) dx`` by the midpoint rule.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from beaconnav._types import BoolArray, FloatArray, IntArray
from beaconnav.deployment import CLASS_NAMES, CoverageClass

#: Two directions count as collinear when |sin(angle between them)| is below this.
HULL_SIN_TOLERANCE = 1e-9


def _frozen(array: Any, dtype: Any, name: str, ndim: int) -> Any:
    result = np.array(array, dtype=dtype, copy=True)
    if result.ndim != ndim:
        raise ValueError(f"PlacementProblem.{name} must have {ndim} dimensions, not {result.ndim}")
    result.setflags(write=False)
    return result


@dataclass(frozen=True)
class PlacementProblem:
    """Candidate poses x path samples, with everything the objective needs.

    ``candidate_location[i]`` is the id of the physical mounting point of pose ``i``; poses at
    the same point (different orientations) share it and at most one of them may be chosen.
    ``sample_length_m`` (optional) is the path length each sample stands for (``ds_j``);
    :func:`class_fractions` uses it to report fractions *by path length*. When absent (e.g. a
    solver merged samples), the fractions fall back to ``sample_weight``.
    Arrays are copied and made read-only on construction.
    """

    candidate_xy: FloatArray
    candidate_theta_deg: FloatArray
    covers: BoolArray
    sample_xy: FloatArray
    sample_weight: FloatArray
    utility: FloatArray
    candidate_location: IntArray
    sample_length_m: FloatArray | None = field(default=None)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "candidate_xy", _frozen(self.candidate_xy, np.float64, "candidate_xy", 2))
        set_(
            self,
            "candidate_theta_deg",
            _frozen(self.candidate_theta_deg, np.float64, "candidate_theta_deg", 1),
        )
        set_(self, "covers", _frozen(self.covers, np.bool_, "covers", 2))
        set_(self, "sample_xy", _frozen(self.sample_xy, np.float64, "sample_xy", 2))
        set_(self, "sample_weight", _frozen(self.sample_weight, np.float64, "sample_weight", 1))
        set_(self, "utility", _frozen(self.utility, np.float64, "utility", 1))
        set_(
            self,
            "candidate_location",
            _frozen(self.candidate_location, np.int64, "candidate_location", 1),
        )
        if self.sample_length_m is not None:
            set_(
                self,
                "sample_length_m",
                _frozen(self.sample_length_m, np.float64, "sample_length_m", 1),
            )
        k, s = self.covers.shape
        checks = [
            (self.candidate_xy.shape == (k, 2), "candidate_xy must be (k, 2)"),
            (self.candidate_theta_deg.shape == (k,), "candidate_theta_deg must be (k,)"),
            (self.candidate_location.shape == (k,), "candidate_location must be (k,)"),
            (self.sample_xy.shape == (s, 2), "sample_xy must be (s, 2)"),
            (self.sample_weight.shape == (s,), "sample_weight must be (s,)"),
            (
                self.utility.shape == (len(CoverageClass),),
                f"utility must have {len(CoverageClass)} entries",
            ),
            (
                self.sample_length_m is None or self.sample_length_m.shape == (s,),
                "sample_length_m must be (s,)",
            ),
            (bool(np.all(np.isfinite(self.candidate_xy))), "candidate_xy must be finite"),
            (bool(np.all(np.isfinite(self.sample_xy))), "sample_xy must be finite"),
            (bool(np.all(np.isfinite(self.sample_weight))), "sample_weight must be finite"),
            (bool(np.all(np.isfinite(self.utility))), "utility must be finite"),
        ]
        for ok, message in checks:
            if not ok:
                raise ValueError(f"PlacementProblem: {message} (k={k}, s={s})")

    @property
    def k(self) -> int:
        """Number of candidate poses."""
        return int(self.covers.shape[0])

    @property
    def s(self) -> int:
        """Number of path samples."""
        return int(self.covers.shape[1])

    def check_chosen(self, chosen: Sequence[int] | npt.ArrayLike) -> IntArray:
        """Return ``chosen`` as an int array; ValueError if an index is out of range or
        repeated, or two chosen poses share a mounting point."""
        index = np.asarray(chosen, dtype=np.int64).reshape(-1)
        if index.size and (index.min() < 0 or index.max() >= self.k):
            raise ValueError(f"chosen pose index out of range 0..{self.k - 1}: {index.tolist()}")
        if np.unique(index).size != index.size:
            raise ValueError(f"chosen poses repeat: {index.tolist()}")
        locations = self.candidate_location[index]
        if np.unique(locations).size != locations.size:
            raise ValueError(
                f"chosen poses {index.tolist()} put two beacons on one mounting point "
                f"(locations {locations.tolist()})"
            )
        return index

    def coverage_counts(self, chosen: Sequence[int] | npt.ArrayLike) -> IntArray:
        """How many chosen beacons cover each sample, shape (s,)."""
        index = self.check_chosen(chosen)
        return np.asarray(self.covers[index].sum(axis=0), dtype=np.int64)

    def classes(self, chosen: Sequence[int] | npt.ArrayLike) -> IntArray:
        """Class id 0..4 of every path sample for the chosen poses, shape (s,)."""
        index = self.check_chosen(chosen)
        covering = self.covers[index]  # (n, s)
        counts = covering.sum(axis=0)
        result = np.minimum(counts, CoverageClass.WELL_HEARD).astype(np.int64)
        crowded = np.flatnonzero(counts >= 3)
        if crowded.size:
            inside = in_closed_hull(
                self.sample_xy[crowded], self.candidate_xy[index], covering[:, crowded].T
            )
            result[crowded[inside]] = CoverageClass.WELL_SEEN
        return np.asarray(result, dtype=np.int64)

    def evaluate(self, chosen: Sequence[int] | npt.ArrayLike) -> float:
        """Reference objective f = sum_j weight_j * utility[class_j] (clear, not fast)."""
        return float(np.sum(self.sample_weight * self.utility[self.classes(chosen)]))


def in_closed_hull(points_xy: FloatArray, sites_xy: FloatArray, member: BoolArray) -> BoolArray:
    """For each point ``m``: is it in the closed convex hull of ``sites_xy[member[m]]``?

    ``points_xy`` (m, 2), ``sites_xy`` (n, 2), ``member`` (m, n). Vectorised half-plane test:
    the point is outside iff some member direction ``v_i = site_i - x`` has every other member
    strictly to its left or on the same ray (then all members fit in an open half-plane
    through ``x``). A point with no members is outside.
    """
    vectors = sites_xy[None, :, :] - points_xy[:, None, :]  # (m, n, 2)
    norms = np.hypot(vectors[..., 0], vectors[..., 1])  # (m, n)
    cross = (
        vectors[:, :, None, 0] * vectors[:, None, :, 1]
        - vectors[:, :, None, 1] * vectors[:, None, :, 0]
    )  # (m, i, j)
    dot = (
        vectors[:, :, None, 0] * vectors[:, None, :, 0]
        + vectors[:, :, None, 1] * vectors[:, None, :, 1]
    )
    tolerance = HULL_SIN_TOLERANCE * norms[:, :, None] * norms[:, None, :]
    left_or_same_ray = (cross > tolerance) | ((np.abs(cross) <= tolerance) & (dot > 0))
    # Non-members never block a witness.
    left_or_same_ray |= ~member[:, None, :]
    witness = member & (norms > 0) & left_or_same_ray.all(axis=2)
    has_member = member.any(axis=1)
    return np.asarray(has_member & ~witness.any(axis=1), dtype=np.bool_)


def class_fractions(
    problem: PlacementProblem, chosen: Sequence[int] | npt.ArrayLike
) -> dict[str, float]:
    """Fraction of path length in each exclusive class; keys ``CLASS_NAMES``, sums to 1."""
    lengths = problem.sample_length_m
    share = lengths if lengths is not None else problem.sample_weight
    total = float(np.sum(share))
    per_class = np.bincount(problem.classes(chosen), weights=share, minlength=len(CoverageClass))
    if total <= 0:
        return {name: 0.0 for name in CLASS_NAMES}
    return {name: float(per_class[i] / total) for i, name in enumerate(CLASS_NAMES)}
