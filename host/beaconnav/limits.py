"""The input policy's numbers: hard bounds on values and budgets on sizes, checked up front.

Every size a command allocates from its input (map pixels, route samples, particles, simulated
duration) is checked against a budget *before* the allocation, so a typo or a hostile file
ends in one line naming the limit and the flag that raises it, never in MemoryError or swap.
Budgets have command-line flags (``--max-cells`` ...); hard bounds (what the hardware or the
file format can mean at all) do not. The numbers are listed in docs/input-output-policy.md.

The CLI sets the budget of a run with :func:`using`; library code reads :func:`current`.
"""

from __future__ import annotations

import argparse
import contextlib
import math
from collections.abc import Callable, Iterator
from contextvars import ContextVar
from dataclasses import dataclass, fields, replace
from typing import Any

from beaconnav.errors import BeaconnavError

#: Largest magnitude of any number in an input file (YAML, JSON lines): beyond 2^53 a float
#: no longer holds every integer, and a 400-digit integer must not reach float() at all.
MAX_ABS_NUMBER = 2.0**53
#: Largest magnitude of a coordinate in metres (deployment, path, candidates, floor plan).
MAX_ABS_COORDINATE_M = 1.0e6
#: YAML inputs are small hand-edited files; a bigger one is a mistake (or an attack).
MAX_YAML_BYTES = 16 * 1024 * 1024
#: Deepest nesting of YAML collections (a floor plan needs 4).
MAX_YAML_DEPTH = 64
#: Beam orientations per mounting point (``--orientations``): 0.1 degree steps at most.
MAX_ORIENTATIONS = 3600
#: ODOMETRY frames per second (``simulate --odometry-hz``): the board's clock ticks in us.
MAX_ODOMETRY_HZ = 1000.0
#: Fastest serial line (--baud): beyond what any USB serial adapter runs.
MAX_BAUD = 10_000_000
#: Largest CAN identifier (--can-base-id): 29 bits, an extended frame's.
MAX_CAN_ID = 2**29 - 1
#: Largest seed (numpy accepts more, but a seed is a label: 32 bits are plenty).
MAX_SEED = 2**32 - 1


@dataclass(frozen=True)
class Budget:
    """Sizes a run may allocate; each field has a ``--max-...`` flag of the same name."""

    #: Grid cells of one map (pixels of a ROS map image, cells of a plain floor plan).
    max_cells: int = 4_000_000
    #: Samples along one route (route length / sample spacing).
    max_samples: int = 200_000
    #: Particles of the localiser.
    max_particles: int = 1_000_000
    #: Simulated (or scored) time span of one run, seconds.
    max_duration_s: float = 24 * 3600.0
    #: Working memory of a placement problem (coverage matrices, compiled objective, route
    #: recursion), MB, estimated from its size before any of it is allocated.
    max_memory_mb: int = 2048


FLAGS: dict[str, str] = {
    "max_cells": "--max-cells",
    "max_samples": "--max-samples",
    "max_particles": "--max-particles",
    "max_duration_s": "--max-duration-s",
    "max_memory_mb": "--max-memory-mb",
}

_CURRENT: ContextVar[Budget | None] = ContextVar("beaconnav_budget", default=None)
_DEFAULT = Budget()


def current() -> Budget:
    """The budget of the run in progress (the defaults outside :func:`using`)."""
    return _CURRENT.get() or _DEFAULT


@contextlib.contextmanager
def using(budget: Budget) -> Iterator[Budget]:
    token = _CURRENT.set(budget)
    try:
        yield budget
    finally:
        _CURRENT.reset(token)


def budget_from_args(args: Any) -> Budget:
    """A Budget from parsed arguments carrying ``max_*`` attributes (missing: defaults)."""
    defaults = Budget()
    values = {f.name: getattr(args, f.name, None) for f in fields(Budget)}
    return replace(defaults, **{k: v for k, v in values.items() if v is not None})


def check_size(amount: float, what: str, limit_name: str, where: str = "") -> None:
    """Refuse ``amount`` (of ``what``) beyond the current budget's ``limit_name``.

    The message names the amount, the limit and the flag that raises it.
    """
    limit = getattr(current(), limit_name)
    if not math.isfinite(amount) or amount > limit:
        amount_text = f"{amount:.3g}" if isinstance(amount, float) else f"{amount}"
        prefix = f"{where}: " if where else ""
        raise BeaconnavError(
            f"{prefix}{what} would be {amount_text}, over the limit of {limit:g} "
            f"(raise it with {FLAGS[limit_name]} if this is really meant)"
        )


def is_bounded_number(value: object, bound: float = MAX_ABS_NUMBER) -> bool:
    """True for an int or float (not bool) that is finite with magnitude <= ``bound``.

    Safe for any int: a huge integer is compared as an integer, never converted to float.
    """
    if isinstance(value, bool) or not isinstance(value, int | float):
        return False
    if isinstance(value, int):
        return -bound <= value <= bound
    return math.isfinite(value) and abs(value) <= bound


def _json_int(text: str) -> int | float:
    # json would build a 4000-digit int (or raise ValueError past Python's digit limit);
    # anything beyond 2^53 is out of bounds anyway, so it becomes inf and is refused.
    if len(text.lstrip("-")) > 16:
        return math.copysign(math.inf, -1.0 if text.startswith("-") else 1.0)
    return int(text)


def loads_json(text: str) -> Any:
    """``json.loads`` that never raises anything but ``ValueError`` and never builds huge ints.

    NaN / Infinity literals parse (as Python's json does) and are refused by the callers'
    finite checks.
    """
    import json

    try:
        return json.loads(text, parse_int=_json_int)
    except RecursionError:
        raise ValueError("nested too deeply") from None


# ---------------------------------------------------------------------------- command-line numbers
# The bounded ``type=`` parsers for argparse. They live here, below every package that
# registers options (placement, ingest), so that each number on any command line is parsed by
# the same code; ``beaconnav.cli.argtypes`` builds the rest on them.
#: Longest whole number a command line may carry (int() of thousands of digits is slow).
MAX_DIGITS = 30


def parse_integer(text: str) -> int:
    """Any whole number of at most MAX_DIGITS digits (argparse's one-line error otherwise)."""
    if len(text.strip().lstrip("+-")) > MAX_DIGITS:
        raise argparse.ArgumentTypeError(f"{text[:20]}... is too long for a whole number")
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None


def parse_finite(text: str) -> float:
    """Any finite number (NaN and the infinities refused)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def int_in(low: int, high: int) -> Callable[[str], int]:
    """A whole number in ``low..high`` (a documented hard bound, docs/input-output-policy.md)."""

    def parse(text: str) -> int:
        if len(text.strip().lstrip("+-")) > MAX_DIGITS:
            raise argparse.ArgumentTypeError(f"{text[:20]}... is outside {low}..{high}")
        value = parse_integer(text)
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{text} is outside {low}..{high}")
        return value

    parse.__name__ = "whole number"
    return parse


def float_in(low: float, high: float, *, low_open: bool = False) -> Callable[[str], float]:
    """A finite number in ``low..high`` (``low`` itself excluded with ``low_open``)."""

    def parse(text: str) -> float:
        value = parse_finite(text)
        too_low = value <= low if low_open else value < low
        if too_low or value > high:
            bracket = "(" if low_open else "["
            raise argparse.ArgumentTypeError(f"{text} is outside {bracket}{low:g}, {high:g}]")
        return value

    parse.__name__ = "number"
    return parse
