"""The signal policy of every command: SIGINT -> 130, SIGTERM -> 143, SIGHUP -> 129.

Python turns SIGINT into KeyboardInterrupt; :func:`signals_as_exceptions` turns SIGTERM and
SIGHUP into :class:`~beaconnav.errors.Terminated`, so both unwind through ``with`` blocks:
``beaconnav.fileio.atomic_write`` removes its temporary file and no output is left half
written. A command that has something useful at that point writes it only when asked
(``--keep-partial``). A second signal while unwinding is ignored, so clean-up finishes.
A signal that arrives inside a step that must stay whole (``beaconnav.interrupts.deferred``:
a live source recording, decoding and counting a chunk) is raised when the step ends.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from types import FrameType

from beaconnav import interrupts
from beaconnav.errors import Terminated

#: The signals that end a command by unwinding (besides SIGINT, which Python handles).
UNWINDING = (signal.SIGTERM, signal.SIGHUP)

_unwinding = False


def _raise_terminated(signum: int, frame: FrameType | None) -> None:
    global _unwinding
    if interrupts.deferring():  # a step that must stay whole: raised when it ends
        interrupts.note(signum)
        return
    if _unwinding:
        return
    _unwinding = True
    raise Terminated(signum)


def _interrupt(signum: int, frame: FrameType | None) -> None:
    if interrupts.deferring():
        interrupts.note(signum)
        return
    signal.default_int_handler(signum, frame)


def exit_status(signum: int) -> int:
    """The shell's convention: 128 + the signal number."""
    return 128 + int(signum)


def signal_name(signum: int) -> str:
    return signal.Signals(signum).name


@contextlib.contextmanager
def signals_as_exceptions() -> Iterator[None]:
    """While inside, SIGTERM / SIGHUP raise Terminated (main thread only, else a no-op)."""
    global _unwinding
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _unwinding = False
    interrupts.reset()
    previous = {signum: signal.signal(signum, _raise_terminated) for signum in UNWINDING}
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        previous[signal.SIGINT] = signal.signal(signal.SIGINT, _interrupt)
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
