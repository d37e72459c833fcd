"""A stopping signal waits for a step that must stay whole, and no longer than that."""

from __future__ import annotations

import os
import signal

import pytest

from beaconnav import interrupts
from beaconnav.cli.signals import signals_as_exceptions
from beaconnav.errors import Terminated


def _signal_self(signum: int) -> None:
    # The handler runs before the next bytecode of the main thread.
    os.kill(os.getpid(), signum)


def test_that_a_sigterm_inside_a_step_is_raised_when_the_step_ends() -> None:
    reached_end_of_step = False
    with signals_as_exceptions(), pytest.raises(Terminated) as stopped, interrupts.deferred():
        _signal_self(signal.SIGTERM)
        reached_end_of_step = True
    assert reached_end_of_step
    assert stopped.value.signum == signal.SIGTERM


def test_that_a_ctrl_c_inside_a_step_is_raised_when_the_step_ends() -> None:
    reached_end_of_step = False
    with signals_as_exceptions(), pytest.raises(KeyboardInterrupt), interrupts.deferred():
        _signal_self(signal.SIGINT)
        reached_end_of_step = True
    assert reached_end_of_step


def test_that_a_signal_during_an_allowed_wait_stops_at_once() -> None:
    after_the_wait = False
    with (
        signals_as_exceptions(),
        pytest.raises(Terminated),
        interrupts.deferred(),
        interrupts.allowed(),
    ):
        _signal_self(signal.SIGTERM)
        after_the_wait = True
    assert not after_the_wait
    assert not interrupts.deferring()


def test_that_a_signal_noted_before_an_allowed_wait_stops_before_the_wait() -> None:
    waited = False
    with signals_as_exceptions(), pytest.raises(Terminated), interrupts.deferred():
        _signal_self(signal.SIGTERM)
        with interrupts.allowed():
            waited = True
    assert not waited


def test_that_nested_steps_raise_only_at_the_outermost_end() -> None:
    trail: list[str] = []
    with signals_as_exceptions(), pytest.raises(Terminated), interrupts.deferred():
        with interrupts.deferred():
            _signal_self(signal.SIGTERM)
        trail.append("inner step ended")
    assert trail == ["inner step ended"]


def test_that_an_error_inside_a_step_is_not_replaced_by_the_signal() -> None:
    with signals_as_exceptions(), pytest.raises(ValueError), interrupts.deferred():
        _signal_self(signal.SIGTERM)
        raise ValueError("the real failure")
    interrupts.reset()
