"""Steps a stopping signal must not tear: the signal waits until the step is whole.

A live source records a chunk, decodes it and counts its frames in one step. If SIGTERM (or
Ctrl-C) arrives between the write to the recording and the count, the recording holds bytes the
summary never saw: the summary printed on the way out no longer describes the file. Inside
:func:`deferred` the command's signal handler (``beaconnav.cli.signals``) only notes the signal;
it is raised when the outermost step ends. Blocking waits inside a step go under
:func:`allowed`, so a signal that arrives while nothing is in flight still stops the command at
once (a deferred signal never waits for a timeout that may be infinite).

Signal handlers run in the main thread only, so only the main thread's steps defer anything.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

from beaconnav.errors import Terminated

_depth = 0
_pending: int | None = None


def deferring() -> bool:
    """True while the main thread is inside a step (the handler should only note the signal)."""
    return _depth > 0


def note(signum: int) -> None:
    """Remember a signal that arrived inside a step (the first one wins)."""
    global _pending
    if _pending is None:
        _pending = signum


def _raise_for(signum: int) -> None:
    if signum == signal.SIGINT:
        raise KeyboardInterrupt
    raise Terminated(signum)


def _raise_pending() -> None:
    global _pending
    if _pending is not None:
        signum, _pending = _pending, None
        _raise_for(signum)


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """A step that a stopping signal does not interrupt; the signal is raised after it."""
    global _depth
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _depth += 1
    try:
        yield
    except BaseException:
        _depth -= 1
        raise
    _depth -= 1
    if _depth == 0:
        _raise_pending()


@contextlib.contextmanager
def allowed() -> Iterator[None]:
    """A blocking wait inside a step: signals stop the command here as they would outside."""
    global _depth
    if threading.current_thread() is not threading.main_thread() or _depth == 0:
        yield
        return
    saved, _depth = _depth, 0
    try:
        _raise_pending()
        yield
    finally:
        _depth = saved


def reset() -> None:
    """Forget a noted signal (a new command starts)."""
    global _depth, _pending
    _depth = 0
    _pending = None
