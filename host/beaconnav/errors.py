"""Errors that end a command with one clear line (the CLI prints them, exit status 1)."""

from __future__ import annotations


class BeaconnavError(Exception):
    """A user-facing failure: bad input file, unreachable port, infeasible request.

    The message is printed as-is after ``beaconnav <command>: error:``, so it should name
    the file (and line or field where known) and the problem in one sentence.
    """


class InputFileError(BeaconnavError):
    """A file that is missing, unreadable or malformed."""

    def __init__(self, path: object, problem: str, line: int | None = None) -> None:
        where = f"{path}" if line is None else f"{path}:{line}"
        super().__init__(f"{where}: {problem}")
        self.path = path
        self.problem = problem
        self.line = line


class Terminated(BaseException):
    """SIGTERM (or SIGHUP) arrived: unwind like Ctrl-C, so atomic writes clean up.

    A BaseException, as KeyboardInterrupt is, so ``except Exception`` never swallows it. The
    CLI exits with ``128 + signum`` (143 for SIGTERM).
    """

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum
