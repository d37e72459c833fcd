"""The synthetic placement problem the search tests and the placement benchmark use."""

from __future__ import annotations

import numpy as np

from tests.host.placement.support import random_problem


def test_that_random_problems_are_reproducible_and_have_overlaps() -> None:
    a, b = random_problem(3, 40, 200), random_problem(3, 40, 200)
    assert np.array_equal(a.covers, b.covers) and np.array_equal(a.sample_xy, b.sample_xy)
    assert not np.array_equal(a.covers, random_problem(4, 40, 200).covers)
    assert a.k == 40 and a.s == 200 and a.covers.sum(axis=0).max() >= 3
    assert np.unique(a.candidate_location).size == 10
