"""The machine a benchmark ran on, in the one phrase every results file uses.

Results here come from a shared 2-core machine, so each file says what it ran on and the load
it saw: ``f"Machine: {machine()}; ..."``, followed by the load in the words that fit the bench
(at the start, per row, at the end). Written with :func:`bench.notes.write_results`.
"""

from __future__ import annotations

import os
import platform

import numpy as np


def machine(numpy: bool = False) -> str:
    """``x86_64, 2 cores, Python 3.11.7`` (and ``, numpy 2.2.6`` with ``numpy``)."""
    text = f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
    return f"{text}, numpy {np.__version__}" if numpy else text
