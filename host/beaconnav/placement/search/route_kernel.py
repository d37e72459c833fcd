"""The route search's covariance recursion compiled with numba, one placement (row) at a time.

The same recursion as :func:`beaconnav.placement.route_model.sigma_along_route` and
:meth:`.route.RouteState._keys_numpy` (the numpy reference the tests compare with): predict
``F P F^T + Q`` with the step's odometry noise, then, where the placement hears the sample,
the information update ``P <- (P^-1 + I)^-1`` with the same closed-form 3x3 inverse
(:func:`~beaconnav.placement.route_model.inverse_sym3`).

Compiled, each row runs alone: a row whose weighted error passes the cutoff stops at once,
and a row is updated only where its own information is non-zero (the numpy version updates
every row of a sample where any row hears it, which leaves the others unchanged up to
rounding). ``cache=True`` keeps the machine code beside the module, so only the first run on
a machine pays the compilation (a few seconds).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba
import numpy as np

from beaconnav._types import BoolArray, FloatArray, IntArray

F = TypeVar("F", bound=Callable[..., Any])


def _compiled(function: F) -> F:
    return cast(F, numba.njit(cache=True, nogil=True)(function))


@_compiled
def _inverse(
    a: float, b: float, c: float, d: float, e: float, f: float
) -> tuple[float, float, float, float, float, float]:
    """``inverse_sym3`` for one matrix (xx xy xt yy yt tt), the same operations."""
    c00 = d * f - e * e
    c01 = c * e - b * f
    c02 = b * e - c * d
    c11 = a * f - c * c
    c12 = b * c - a * e
    c22 = a * d - b * b
    det = a * c00 + b * c01 + c * c02
    inv_det = 1.0 / det
    return (
        c00 * inv_det,
        c01 * inv_det,
        c02 * inv_det,
        c11 * inv_det,
        c12 * inv_det,
        c22 * inv_det,
    )


@_compiled
def _predict(
    p: tuple[float, float, float, float, float, float],
    step_m: float,
    heading: float,
    q: FloatArray,
) -> tuple[float, float, float, float, float, float]:
    """``route_model.predict`` for one matrix."""
    fx = -step_m * math.sin(heading)
    fy = step_m * math.cos(heading)
    xx, xy, xt, yy, yt, tt = p
    return (
        xx + 2 * fx * xt + fx * fx * tt + q[0],
        xy + fx * yt + fy * xt + fx * fy * tt + q[1],
        xt + fx * tt + q[2],
        yy + 2 * fy * yt + fy * fy * tt + q[3],
        yt + fy * tt + q[4],
        tt + q[5],
    )


@_compiled
def _update(
    p: tuple[float, float, float, float, float, float], ix: float, ixy: float, iyy: float
) -> tuple[float, float, float, float, float, float]:
    y0, y1, y2, y3, y4, y5 = _inverse(p[0], p[1], p[2], p[3], p[4], p[5])
    return _inverse(y0 + ix, y1 + ixy, y2, y3 + iyy, y4, y5)


@_compiled
def trajectories(
    info: FloatArray,
    initial: FloatArray,
    step_m: FloatArray,
    heading: FloatArray,
    process: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """Prior covariance (m, s, 6) and posterior RMS error (m, s) of ``m`` placements whose
    summed range information is ``info`` (m, s, 3), from ``initial`` at the first sample."""
    m, s = info.shape[0], info.shape[1]
    prior = np.empty((m, s, 6))
    sigma = np.empty((m, s))
    for i in range(m):
        p = (initial[0], initial[1], initial[2], initial[3], initial[4], initial[5])
        for j in range(s):
            if j > 0:
                p = _predict(p, step_m[j], heading[j], process[j])
            for c in range(6):
                prior[i, j, c] = p[c]
            ix, ixy, iyy = info[i, j, 0], info[i, j, 1], info[i, j, 2]
            if ix != 0.0 or ixy != 0.0 or iyy != 0.0:
                p = _update(p, ix, ixy, iyy)
            sigma[i, j] = math.sqrt(max(p[0] + p[3], 0.0))
    return prior, sigma


@_compiled
def add_rows(
    base: IntArray,
    added: IntArray,
    start: IntArray,
    base_info: FloatArray,
    base_prior: FloatArray,
    prefix_worst: FloatArray,
    prefix_sum: FloatArray,
    prefix_plain: FloatArray,
    table: FloatArray,
    step_m: FloatArray,
    heading: FloatArray,
    process: FloatArray,
    weight: FloatArray,
    length_m: FloatArray,
    cutoff: float,
) -> tuple[FloatArray, FloatArray, FloatArray, BoolArray]:
    """Row ``i``: base placement ``base[i]`` plus candidate ``added[i]``, which differs from
    the base from sample ``start[i]`` on (the candidate's first heard sample).

    ``base_info`` (nb, s, 3), ``base_prior`` (nb, s, 6): the bases' information and cached
    priors; ``prefix_*`` (nb, s + 1): over the samples before j, the max of
    ``e = w sigma``, the sum of ``e * length`` and the sum of ``e``. ``table`` (k, s, 3):
    each candidate's information (``rp.info``; ``added`` = k: none).

    Returns per row (worst e, sum of e * length, sum of e, pruned): a row whose e passes
    ``cutoff`` (``inf``: never) anywhere stops there and is marked pruned (its sums are then
    partial and meaningless).
    """
    b = base.size
    s = step_m.size
    k = table.shape[0]
    worst = np.empty(b)
    total = np.empty(b)
    plain = np.empty(b)
    pruned = np.zeros(b, dtype=np.bool_)
    for i in range(b):
        g, a, j0 = base[i], added[i], start[i]
        w_max = prefix_worst[g, j0]
        acc = prefix_sum[g, j0]
        acc_plain = prefix_plain[g, j0]
        if w_max > cutoff:
            worst[i], total[i], plain[i], pruned[i] = w_max, acc, acc_plain, True
            continue
        if j0 < s:
            p = (
                base_prior[g, j0, 0],
                base_prior[g, j0, 1],
                base_prior[g, j0, 2],
                base_prior[g, j0, 3],
                base_prior[g, j0, 4],
                base_prior[g, j0, 5],
            )
            for j in range(j0, s):
                if j > j0:
                    p = _predict(p, step_m[j], heading[j], process[j])
                ix, ixy, iyy = base_info[g, j, 0], base_info[g, j, 1], base_info[g, j, 2]
                if a < k:
                    ix += table[a, j, 0]
                    ixy += table[a, j, 1]
                    iyy += table[a, j, 2]
                if ix != 0.0 or ixy != 0.0 or iyy != 0.0:
                    p = _update(p, ix, ixy, iyy)
                e = math.sqrt(max(p[0] + p[3], 0.0)) * weight[j]
                if e > w_max:
                    w_max = e
                acc += e * length_m[j]
                acc_plain += e
                if w_max > cutoff:
                    pruned[i] = True
                    break
        worst[i], total[i], plain[i] = w_max, acc, acc_plain
    return worst, total, plain, pruned
