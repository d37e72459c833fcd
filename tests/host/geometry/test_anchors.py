"""Anchor geometry (Dulman et al.): GDOP, CRB, the flip and the noise-resilience metric."""

from __future__ import annotations

import math

import numpy as np
import pytest

from beaconnav.geometry.anchors import (
    crb_m,
    flip_uncertainty,
    gdop,
    lateration_residual,
    mass_spring,
    noise_resilience,
    orthocenter,
    point_resilience,
    range_fisher_information,
    range_information,
    reflect,
)

SQUARE = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]])


def test_that_gdop_is_one_at_the_centre_of_a_square_of_anchors() -> None:
    assert gdop([[2.0, 2.0]], SQUARE)[0] == pytest.approx(1.0)


def test_that_gdop_and_the_crb_are_infinite_on_the_line_of_collinear_anchors() -> None:
    line = np.array([[0.0, 0.0], [2.0, 0.0], [5.0, 0.0]])
    assert math.isinf(gdop([[1.0, 0.0]], line)[0])
    assert math.isinf(crb_m([[1.0, 0.0]], line, 0.01, 0.01)[0])


def test_that_the_crb_grows_with_range_dependent_noise() -> None:
    near = crb_m([[2.0, 2.0]], SQUARE, 0.01, 0.0)[0]
    noisy = crb_m([[2.0, 2.0]], SQUARE, 0.01, 0.02)[0]
    # Four anchors on the diagonals: sum u u^T = 2 I, so J = 2 (1 + 2k^2) / sigma^2 I and
    # sqrt(trace(J^-1)) = sigma / sqrt(1 + 2k^2), sigma = sigma0 + k * sqrt(8).
    sigma = 0.01 + 0.02 * math.sqrt(8.0)
    assert near == pytest.approx(0.01, rel=1e-9)
    assert noisy == pytest.approx(sigma / math.sqrt(1.0 + 2.0 * 0.02**2), rel=1e-9)
    assert noisy > near


def test_that_the_lateration_residual_is_zero_at_the_true_point_and_its_mirror() -> None:
    pair = np.array([[0.0, 0.0], [4.0, 0.0]])
    ranges = np.hypot(*(pair - np.array([1.0, 1.5])).T)
    residual = lateration_residual([[1.0, 1.5], [1.0, -1.5], [1.0, 0.0]], pair, ranges)
    assert residual[:2] == pytest.approx([0.0, 0.0], abs=1e-12)
    assert residual[2] > 0.1


def test_that_the_mirror_image_keeps_the_distances_to_the_line_anchors() -> None:
    a, b = np.array([0.0, 1.0]), np.array([3.0, 2.5])
    z = np.array([[1.0, 4.0]])
    mirrored = reflect(z, a, b)
    assert np.hypot(*(mirrored[0] - a)) == pytest.approx(np.hypot(*(z[0] - a)))
    assert np.hypot(*(mirrored[0] - b)) == pytest.approx(np.hypot(*(z[0] - b)))
    assert flip_uncertainty(z, a, b)[0] == pytest.approx(np.hypot(*(z[0] - mirrored[0])))


def test_that_nr_is_zero_when_the_third_anchor_is_collinear_with_the_other_two() -> None:
    a, b = np.array([0.0, -2.0]), np.array([0.0, 3.0])
    z = np.array([[-10.0, 0.0]])
    for y in (-7.0, 0.5, 12.0):
        assert noise_resilience(z, [0.0, y], a, b)[0] == pytest.approx(0.0, abs=1e-12)


def test_that_nr_is_largest_on_the_line_through_z_and_its_mirror_outside_the_segment() -> None:
    a, b = np.array([0.0, -2.0]), np.array([0.0, 3.0])
    z = np.array([[-10.0, 0.0]])  # mirror image (10, 0): |z - z'| = 20
    flip = flip_uncertainty(z, a, b)[0]
    assert flip == pytest.approx(20.0)
    for x in (-30.0, -10.0, 10.0, 25.0):  # beyond z or beyond z' (ends included)
        assert noise_resilience(z, [x, 0.0], a, b)[0] == pytest.approx(flip)
    rng = np.random.default_rng(5)
    elsewhere = rng.uniform(-40.0, 40.0, size=(2000, 2))
    values = noise_resilience(np.repeat(z, len(elsewhere), axis=0), elsewhere, a, b)
    assert values.max() <= flip + 1e-9
    between = noise_resilience(z, [3.0, 0.0], a, b)[0]
    assert between < flip - 1.0


def test_that_point_resilience_of_three_anchors_is_their_weakest_nr() -> None:
    anchors = np.array([[0.0, 0.0], [5.0, 0.5], [1.0, 4.0]])
    z = np.array([[2.0, 1.5]])
    each = [
        noise_resilience(z, anchors[i], *[anchors[j] for j in range(3) if j != i])[0]
        for i in range(3)
    ]
    assert point_resilience(z, anchors)[0] == pytest.approx(min(each))


def test_that_the_single_node_mass_spring_ends_with_the_node_at_the_orthocenter() -> None:
    rng = np.random.default_rng(8)
    spread = 0
    for _ in range(10):
        angles = np.sort(rng.uniform(0.0, 2.0 * math.pi, 3))
        radii = rng.uniform(0.5, 2.0, 3)
        start = np.stack([radii * np.cos(angles), radii * np.sin(angles)], axis=1)
        final, _ = mass_spring([[0.0, 0.0]], start, steps=1500, gain=0.05)
        if np.hypot(final[:, 0], final[:, 1]).min() < 1e-3:
            continue  # an anchor collapsed onto the node (the paper's rule; see the bench)
        spread += 1
        assert orthocenter(final) == pytest.approx([0.0, 0.0], abs=1e-6)
    assert spread >= 5


def test_that_the_many_node_mass_spring_moves_anchors_out_depending_on_the_start() -> None:
    rng = np.random.default_rng(2)
    nodes = rng.uniform(0.0, 1.0, size=(200, 2))

    def to_boundary(points: np.ndarray) -> np.ndarray:
        return np.minimum(
            np.minimum(points[:, 0], 1 - points[:, 0]), np.minimum(points[:, 1], 1 - points[:, 1])
        )

    starts = [
        np.array([[0.3, 0.3], [0.7, 0.35], [0.5, 0.7]]),
        np.array([[0.2, 0.5], [0.6, 0.2], [0.6, 0.8]]),
    ]
    finals = [mass_spring(nodes, start, steps=300, gain=0.05)[0] for start in starts]
    for start, final in zip(starts, finals, strict=True):
        assert to_boundary(final).mean() < to_boundary(start).mean() - 0.05
    assert np.abs(finals[0] - finals[1]).max() > 0.1


def test_that_the_range_information_of_high_anchors_uses_the_3d_range() -> None:
    anchors = np.array([[0.0, 0.0], [4.0, 0.0], [0.0, 3.0]])
    heights = np.array([0.0, 1.5, 0.5])
    sigma0, k = 0.02, 0.01
    information = range_information([[1.0, 1.0]], anchors, sigma0, k, heights)[0]
    # By hand: (1 + 2k^2)/sigma(r)^2 g g^T, r the 3-D range, g = (x - a) / r.
    expected = np.zeros((2, 2))
    for (ax, ay), h in zip(anchors, heights, strict=True):
        r = math.sqrt((1.0 - ax) ** 2 + (1.0 - ay) ** 2 + h * h)
        g = np.array([1.0 - ax, 1.0 - ay]) / r
        expected += range_fisher_information(r, sigma0, k) * np.outer(g, g)
    assert information == pytest.approx(expected, rel=1e-12)
    assert float(range_fisher_information(2.0, sigma0, k)) == pytest.approx(
        (1 + 2 * k * k) / (sigma0 + 2 * k) ** 2
    )
