"""Argparse ``type=`` callables shared by the commands: bad numbers become usage errors.

A negative seed (numpy rejects it with a traceback), a NaN or an infinite size must stop at
the command line with argparse's one-line message, never deep inside a computation.
"""

from __future__ import annotations

import argparse
import functools
import re
from collections.abc import Callable

from beaconnav.limits import FLAGS, MAX_SEED, Budget, budget_from_args, using

# The bounded parsers themselves live in beaconnav.limits (placement and ingest register
# options too, and sit below this package); re-exported here for the commands.
from beaconnav.limits import float_in as float_in
from beaconnav.limits import int_in as int_in
from beaconnav.limits import parse_finite as _finite
from beaconnav.limits import parse_integer as _integer


def whole_number(text: str) -> int:
    """Any whole number of at most 30 digits (the command checks its range)."""
    return _integer(text)


def non_negative_int(text: str) -> int:
    """A whole number >= 0 (seeds, counts that may be zero)."""
    value = _integer(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text} must be >= 0")
    return value


def finite_float(text: str) -> float:
    """Any finite number (coordinates, heights)."""
    return _finite(text)


def finite_positive_float(text: str) -> float:
    """A finite number > 0 (sizes, periods, speeds)."""
    value = _finite(text)
    if not value > 0.0:
        raise argparse.ArgumentTypeError(f"{text} must be > 0")
    return value


def finite_non_negative_float(text: str) -> float:
    """A finite number >= 0 (noise sigmas, heights above the floor)."""
    value = _finite(text)
    if not value >= 0.0:
        raise argparse.ArgumentTypeError(f"{text} must be >= 0")
    return value


def probability(text: str) -> float:
    """A number in 0..1."""
    value = _finite(text)
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"{text} is not a probability in 0..1")
    return value


#: argparse takes any argument that starts with "-" for an option unless it looks like a
#: negative number, and its test knows only single numbers: "-34.2,45.3,64" (a pose) would be
#: refused as an unknown option. This pattern also accepts comma-separated lists of numbers.
_NEGATIVE_VALUES = re.compile(
    r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?(,[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?)*$"
)


def allow_negative_values(parser: argparse.ArgumentParser) -> None:
    """Let ``--option -1.5,2,-3`` (values that start with a minus) parse as values."""
    parser._negative_number_matcher = _NEGATIVE_VALUES


#: Seeds: 0..2^32-1 (numpy takes more, but a seed is a label).
seed = int_in(0, MAX_SEED)


def add_budget_arguments(parser: argparse.ArgumentParser, *names: str) -> None:
    """``--max-cells`` and friends (``beaconnav.limits.Budget`` fields) for one command."""
    defaults = Budget()
    group = parser.add_argument_group("size budgets (refuse bigger inputs before allocating)")
    helps = {
        "max_cells": "grid cells of a map",
        "max_samples": "samples along a route (or bound time steps)",
        "max_particles": "particles of the localiser",
        "max_duration_s": "seconds of simulated or scored time",
        "max_memory_mb": "MB of working memory for a placement problem (estimated up front)",
    }
    for name in names:
        default = getattr(defaults, name)
        kind = finite_positive_float if isinstance(default, float) else _positive_whole
        group.add_argument(
            FLAGS[name],
            dest=name,
            type=kind,
            default=None,
            metavar="N",
            help=f"{helps[name]} (default {default:g})",
        )


def _positive_whole(text: str) -> int:
    value = _integer(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text} must be >= 1")
    return value


def with_budget(run: Callable[[argparse.Namespace], int]) -> Callable[[argparse.Namespace], int]:
    """Wrap a command's ``run(args)`` so the run uses the budget its ``--max-*`` flags set."""

    @functools.wraps(run)
    def wrapped(args: argparse.Namespace) -> int:
        with using(budget_from_args(args)):
            return run(args)

    return wrapped


def add_engine_arguments(
    group: argparse._ArgumentGroup | argparse.ArgumentParser, default_note: str
) -> None:
    """``--scheduler`` and ``--workers``: which Dask engine runs the command's tasks
    (:class:`beaconnav.engine.EngineChoice`); ``default_note`` says what happens without."""
    group.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on an existing Dask cluster (tcp://host:8786; default: $DASK_SCHEDULER_ADDRESS)",
    )
    group.add_argument(
        "--workers",
        type=int_in(1, 1024),
        help=f"local Dask worker processes (default: {default_note})",
    )
