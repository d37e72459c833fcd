"""Running one beaconnav command the way a hostile user would, and checking the aftermath.

``run_capped`` forks the test process (beaconnav is imported already, so a case costs a fork,
not an interpreter start), caps the child's address space with ``RLIMIT_AS`` so a regression
that allocates gigabytes fails with MemoryError instead of swapping the machine, points its
stdout / stderr at files and calls ``beaconnav.cli.main`` in it. The parent waits a bounded
time and kills the child if it hangs. ``run_subprocess`` starts a real ``python -m beaconnav``
for the cases that need one (signals, ttys, closed streams).

``Snapshot`` remembers every file of a work directory, so a case can assert that nothing it
did not mean to write changed, and that no temporary file was left behind.
"""

from __future__ import annotations

import os
import resource
import signal
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

#: Extra address space a command may take beyond what the test process already maps.
MEMORY_HEADROOM_BYTES = 1536 * 1024 * 1024
#: A case that has not finished after this long is a hang (the real ones take well under 5 s).
CASE_TIMEOUT_S = 60.0


@dataclass(frozen=True)
class Outcome:
    status: int
    stdout: str
    stderr: str

    @property
    def stderr_lines(self) -> list[str]:
        return [line for line in self.stderr.splitlines() if line.strip()]


def _address_space_bytes() -> int:
    with open("/proc/self/status", encoding="ascii") as handle:
        for line in handle:
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    return 0


def run_capped(
    argv: Sequence[str],
    cwd: Path,
    *,
    stdin: bytes | None = None,
    headroom_bytes: int = MEMORY_HEADROOM_BYTES,
    timeout_s: float = CASE_TIMEOUT_S,
    file_size_limit: int | None = None,
) -> Outcome:
    """``beaconnav <argv>`` in a forked, memory-capped child with ``cwd`` as working dir.

    ``file_size_limit`` caps every file the child writes (RLIMIT_FSIZE, SIGXFSZ ignored):
    a write past it fails with EFBIG, as a full disk fails with ENOSPC.
    """
    out_path, err_path = cwd / ".case-stdout", cwd / ".case-stderr"
    in_path = cwd / ".case-stdin"
    if stdin is not None:
        in_path.write_bytes(stdin)
    limit = _address_space_bytes() + headroom_bytes
    sys.stdout.flush()
    sys.stderr.flush()
    pid = os.fork()
    if pid == 0:  # the child: never returns into pytest
        status = 98
        try:
            resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
            if file_size_limit is not None:
                signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
                resource.setrlimit(resource.RLIMIT_FSIZE, (file_size_limit, file_size_limit))
            os.chdir(cwd)
            stdin_fd = os.open(in_path if stdin is not None else os.devnull, os.O_RDONLY)
            os.dup2(stdin_fd, 0)
            # Under a file size limit stdout goes to /dev/null (a device has no size limit);
            # stderr (one line) stays within it.
            stdout_path = out_path if file_size_limit is None else Path(os.devnull)
            for fd, path in ((1, stdout_path), (2, err_path)):
                flags = os.O_WRONLY | os.O_CREAT | (0 if path == Path(os.devnull) else os.O_TRUNC)
                target = os.open(path, flags, 0o644)
                os.dup2(target, fd)
                os.close(target)
            sys.stdin = open(0, encoding="utf-8", closefd=False)  # noqa: SIM115
            sys.stdout = open(1, "w", encoding="utf-8", closefd=False)  # noqa: SIM115
            sys.stderr = open(2, "w", encoding="utf-8", closefd=False)  # noqa: SIM115
            signal.signal(signal.SIGINT, signal.default_int_handler)
            import logging

            # pytest's log capture handlers are inherited through fork: the command's
            # warnings must reach its stderr as they do outside pytest.
            logging.root.handlers.clear()
            from beaconnav.cli import main

            status = main(list(argv))
        except SystemExit as stop:  # argparse usage errors
            status = stop.code if isinstance(stop.code, int) else 2
        except BaseException:
            import traceback

            traceback.print_exc()
            status = 99
        finally:
            try:
                sys.stdout.flush()
                sys.stderr.flush()
            finally:
                os._exit(status)
    deadline = time.monotonic() + timeout_s
    while True:
        done, wait_status = os.waitpid(pid, os.WNOHANG)
        if done:
            break
        if time.monotonic() > deadline:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            raise AssertionError(f"beaconnav {' '.join(argv)} hung for {timeout_s:g} s")
        time.sleep(0.01)
    code = os.waitstatus_to_exitcode(wait_status)
    outcome = Outcome(
        code,
        out_path.read_text(encoding="utf-8", errors="replace") if out_path.exists() else "",
        err_path.read_text(encoding="utf-8", errors="replace"),
    )
    for path in (out_path, err_path, in_path):
        path.unlink(missing_ok=True)
    return outcome


def beaconnav_command(*argv: str) -> list[str]:
    """A real ``python -m beaconnav`` command line, with this interpreter."""
    return [sys.executable, "-m", "beaconnav", *argv]


def capped_preexec(headroom_bytes: int = 2 * MEMORY_HEADROOM_BYTES) -> object:
    """A ``preexec_fn`` capping a fresh interpreter's address space (it starts small)."""

    def cap() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (headroom_bytes, headroom_bytes))

    return cap


def run_subprocess(
    argv: Sequence[str], cwd: Path, *, timeout_s: float = CASE_TIMEOUT_S
) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        beaconnav_command(*argv),
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout_s,
        check=False,
        preexec_fn=capped_preexec(),  # type: ignore[arg-type]
    )


class Snapshot:
    """Every file under ``root`` with its bytes, to compare after a case ran."""

    def __init__(self, root: Path) -> None:
        self.root = root
        self.files = {
            path.relative_to(root): path.read_bytes()
            for path in sorted(root.rglob("*"))
            if path.is_file() and not path.is_symlink()
        }
        self.links = {path.relative_to(root) for path in root.rglob("*") if path.is_symlink()}

    def changed(self) -> list[str]:
        """Files that existed before and now differ or are gone."""
        problems = []
        for name, content in self.files.items():
            path = self.root / name
            if not path.exists():
                problems.append(f"{name} was deleted")
            elif path.read_bytes() != content:
                problems.append(f"{name} was changed")
        return problems

    def new_files(self) -> list[str]:
        return sorted(
            str(path.relative_to(self.root))
            for path in self.root.rglob("*")
            if (path.is_file() or path.is_symlink())
            and path.relative_to(self.root) not in self.files
            and path.relative_to(self.root) not in self.links
        )


def leftovers(root: Path) -> list[str]:
    """Temporary files an atomic write would leave if it failed to clean up."""
    return sorted(str(p.relative_to(root)) for p in root.rglob(".*.tmp"))
