"""`make bench`: run every benchmark module in bench/ (each has ``main() -> None`` and writes
its own results file under bench/results/). A module with ``MAKE_BENCH_ARGS`` (a tuple of
command-line arguments) is run as ``main(list(MAKE_BENCH_ARGS))``: the options its committed
results were made with, chosen so the run finishes."""

from __future__ import annotations

import importlib
import pkgutil
import sys
from pathlib import Path
from types import ModuleType


def run(module: ModuleType) -> None:
    arguments = getattr(module, "MAKE_BENCH_ARGS", None)
    if arguments is None:
        module.main()
    else:
        module.main(list(arguments))


def main() -> int:
    here = Path(__file__).parent
    names = sorted(m.name for m in pkgutil.iter_modules([str(here)]) if m.name.startswith("bench_"))
    for name in names:
        run(importlib.import_module(f"bench.{name}"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
