"""Crash-safe output: every file a command writes appears whole or not at all.

Output goes to a temporary file beside the target, renamed over it only once it is complete.
The target's directory must already exist: a typo in ``--out`` must not create directories
somewhere unexpected (a command whose contract is to make an output directory makes that one
directory itself). Failures to create, write or rename raise
:class:`~beaconnav.errors.InputFileError` naming the target, so the CLI prints one line.
"""

from __future__ import annotations

import contextlib
import errno
import os
import signal
import tempfile
import threading
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import IO, Any, Literal, overload

from beaconnav.errors import BeaconnavError, InputFileError


@overload
def atomic_write(
    path: str | os.PathLike[str], mode: Literal["w"] = "w"
) -> contextlib.AbstractContextManager[IO[str]]: ...
@overload
def atomic_write(
    path: str | os.PathLike[str], mode: Literal["wb"]
) -> contextlib.AbstractContextManager[IO[bytes]]: ...


def atomic_write(path: str | os.PathLike[str], mode: str = "w") -> Any:
    """Open a temporary file beside ``path``; rename it over ``path`` only on success.

    A failure (exception, Ctrl-C) inside the ``with`` block removes the temporary file and
    leaves any previous ``path`` untouched. Mode ``"w"`` (UTF-8 text) or ``"wb"``. An OS error
    while creating, finishing or renaming the file becomes an ``InputFileError``; one raised
    inside the ``with`` block is the caller's and propagates unchanged.
    """
    if mode not in ("w", "wb"):
        raise ValueError("atomic_write supports modes 'w' and 'wb'")
    return _atomic_write(path, mode)


_DISK_FULL = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EFBIG})


def _cannot_write(path: object, error: OSError) -> InputFileError:
    return InputFileError(path, f"cannot write: {error.strerror or error}")


def _check_target(target: Path) -> None:
    parent = target.parent
    if not parent.is_dir():
        if parent.exists():
            raise InputFileError(target, f"{parent} is not a directory")
        raise InputFileError(target, f"directory {parent} does not exist")
    if target.is_dir():
        raise InputFileError(target, "cannot write: it is a directory")


def _open_temp(target: Path) -> tuple[int, str]:
    """A new temporary file beside ``target`` with the permissions a plain open() gives."""
    try:
        fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    except OSError as error:
        raise _cannot_write(target, error) from None
    # mkstemp creates 0600; give the result the permissions a plain open() would have.
    umask = os.umask(0)
    os.umask(umask)
    try:
        os.fchmod(fd, 0o666 & ~umask)
    except OSError as error:
        os.close(fd)
        _remove_quietly(tmp_name)
        raise _cannot_write(target, error) from None
    return fd, tmp_name


def _remove_quietly(name: str) -> None:
    with contextlib.suppress(OSError):
        os.unlink(name)


@contextlib.contextmanager
def _atomic_write(path: str | os.PathLike[str], mode: str) -> Iterator[IO[Any]]:
    target = Path(path)
    _check_target(target)
    tmp_name = ""
    finishing = False  # set once the caller's block is done: later OS errors are ours
    try:
        # A signal between creating the temporary file and owning its name would leak it:
        # held until tmp_name is set, then delivered inside this try (which removes it).
        with _signals_held():
            fd, tmp_name = _open_temp(target)
        with os.fdopen(fd, mode, encoding=None if "b" in mode else "utf-8") as handle:
            yield handle
            finishing = True
            handle.flush()
            os.fsync(handle.fileno())
        # Leaving the block closed the file (its last buffer is flushed there); now publish.
        os.replace(tmp_name, target)
    except OSError as error:
        if tmp_name:
            _remove_quietly(tmp_name)
        # A full disk (or quota, or file size limit) while the caller was writing is this
        # file's failure too: name it, as a failure while finishing does.
        if not finishing and not (error.filename is None and error.errno in _DISK_FULL):
            raise
        raise _cannot_write(target, error) from None
    except BaseException:
        if tmp_name:
            _remove_quietly(tmp_name)
        raise


@contextlib.contextmanager
def _signals_held() -> Iterator[None]:
    """Block SIGINT/SIGTERM/SIGHUP during the renames that publish several files together.

    Blocked, not lost: a signal is delivered as soon as the renames are done, so the run
    still ends as interrupted, with every output whole (none of them half renamed).
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held = {signal.SIGINT, signal.SIGTERM, signal.SIGHUP}
    old = signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def write_text_atomic(path: str | os.PathLike[str], text: str) -> None:
    write_files_atomic({path: text})


def write_bytes_atomic(path: str | os.PathLike[str], data: bytes) -> None:
    write_files_atomic({path: data})


def write_files_atomic(files: Mapping[str | os.PathLike[str], str | bytes]) -> None:
    """Write several files (text as UTF-8) so that a failure leaves none of them half done.

    Every temporary file is written and synced first; only then are they renamed over their
    targets, one after another. A failure before the renames (bad directory, full disk, Ctrl-C)
    removes all the temporary files and leaves every target untouched. The renames themselves
    are separate system calls: a rename failing after an earlier one succeeded (rare, as each
    target was checked to be a writable non-directory in an existing directory) cannot be
    undone, and is reported like any other failure.
    """
    targets = [(Path(path), content) for path, content in files.items()]
    for target, _ in targets:
        _check_target(target)
    written: list[tuple[str, Path]] = []
    try:
        for target, content in targets:
            with _signals_held():  # the name is recorded before a signal can unwind
                fd, tmp_name = _open_temp(target)
                written.append((tmp_name, target))
            data = content.encode("utf-8") if isinstance(content, str) else content
            try:
                with os.fdopen(fd, "wb") as handle:
                    handle.write(data)
                    handle.flush()
                    os.fsync(handle.fileno())
            except OSError as error:
                raise _cannot_write(target, error) from None
        with _signals_held():
            for index, (tmp_name, target) in enumerate(written):
                try:
                    os.replace(tmp_name, target)
                except OSError as error:
                    raise _cannot_write(target, error) from None
                written[index] = ("", target)
    except BaseException:
        for tmp_name, _ in written:
            if tmp_name:
                _remove_quietly(tmp_name)
        raise


# ---------------------------------------------------------------------------- output policy
#: What an output file is, for refusing to replace a file of another kind. Each kind lists
#: the sniffed kinds (:func:`sniff_kind`) an existing file may have to be replaced.
OUTPUT_KINDS: dict[str, tuple[str, frozenset[str]]] = {
    "poses": ("a poses file", frozenset({"poses"})),
    # A truth file without the simulator's header line looks like any file of poses.
    "truth": ("a truth file", frozenset({"truth", "pose lines"})),
    "smoothed": ("a smoothed poses file", frozenset({"pose lines"})),
    "host-link": ("raw host-link bytes", frozenset({"binary"})),
    "png": ("a PNG image", frozenset({"png"})),
    "pgm": ("a PGM map image", frozenset({"pgm"})),
    "json": ("a JSON file", frozenset({"json"})),
    "deployment": ("a deployment file", frozenset({"deployment"})),
    "map": ("a map file", frozenset({"map"})),
    "path": ("a path file", frozenset({"path"})),
    "candidates": ("a candidates file", frozenset({"candidates"})),
    "recording": ("a recording", frozenset({"recording"})),
    "mcap": ("an MCAP file", frozenset({"mcap"})),
    "heatmap": ("a heat map (.npz)", frozenset({"zip"})),
    "scene": ("a firmware-simulator scene", frozenset({"scene"})),
    "html": ("an HTML page", frozenset({"html"})),
    "pdf": ("a PDF document", frozenset({"pdf"})),
    "csv": ("a CSV table", frozenset({"text"})),
}

_SNIFF_NAMES = {
    "poses": "a poses file",
    "truth": "a truth file",
    "pose lines": "a file of t, x, y, theta_deg lines (a truth without its header, or smoothed)",
    "json lines": "a JSON-lines file",
    "json": "a JSON file",
    "binary": "a binary file",
    "png": "a PNG image",
    "pgm": "a PGM image",
    "recording": "a beaconnav recording",
    "deployment": "a deployment file",
    "map": "a map file",
    "path": "a path file",
    "candidates": "a candidates file",
    "text": "a text file",
    "mcap": "an MCAP file",
    "zip": "a zip (.npz) file",
    "scene": "a firmware-simulator scene",
    "html": "an HTML page",
    "pdf": "a PDF document",
}

_YAML_FORMATS = {
    "deployment": "deployment",
    "path": "path",
    "floorplan": "map",
    "candidates": "candidates",
    "scene": "scene",
}
_YAML_KEYS = (
    ("beacons", "deployment"),
    ("waypoints", "path"),
    ("image", "map"),
    ("walls", "map"),
    ("mounting_points", "candidates"),
)


def sniff_kind(path: str | os.PathLike[str]) -> str | None:
    """What an existing file looks like (a key of ``_SNIFF_NAMES``); None if empty/absent."""
    import json
    import re

    try:
        with open(path, "rb") as handle:
            head = handle.read(65536)
    except OSError:
        return None
    if not head:
        return None
    if head.startswith(b"\x89PNG\r\n\x1a\n"):
        return "png"
    if head.startswith(b"PK\x03\x04"):
        return "zip"
    if head[:2] in (b"P2", b"P5") and head[2:3].isspace():
        return "pgm"
    if head.startswith(b"BNREC01\n"):
        return "recording"
    if head.startswith(b"\x89MCAP"):
        return "mcap"
    if head.startswith(b"%PDF-"):
        return "pdf"
    try:
        # A multi-byte character may be cut at the end of the 64 KiB read.
        text = head.decode("utf-8") if len(head) < 65536 else head[:-4].decode("utf-8")
    except UnicodeDecodeError:
        return "binary"
    if "\x00" in text:
        return "binary"
    lines = [line.strip() for line in text.splitlines()[:-1] if line.strip()][:5]
    lines = lines or [text.strip()]
    if lines[0].startswith(("{", "[")):
        rows = []
        for line in lines:
            try:
                rows.append(json.loads(line))
            except ValueError:
                return "json" if not rows else "json lines"
        objects = [row for row in rows if isinstance(row, dict)]
        if any("ess" in row or "cov" in row for row in objects):
            return "poses"
        if any("waypoint" in row or "world" in row for row in objects):
            return "truth"  # the simulator's header line, or its waypoint lines
        if any("theta_deg" in row for row in objects):
            return "pose lines"  # smoothed poses, or a truth file without its header
        return "json lines" if len(rows) > 1 else "json"
    if re.match(r"\s*(<!doctype html|<html)", text, re.IGNORECASE):
        return "html"
    found = re.search(r"^format:\s*['\"]?beaconnav-(\w+)", text, re.MULTILINE)
    if found and found.group(1) in _YAML_FORMATS:
        return _YAML_FORMATS[found.group(1)]
    for key, kind in _YAML_KEYS:
        if re.search(rf"^{key}\s*:", text, re.MULTILINE):
            return kind
    return "text"


def _same_file(a: Path, b: Path) -> bool:
    if a.resolve() == b.resolve():
        return True
    try:
        return os.path.samefile(a, b)  # hard links, bind mounts
    except OSError:
        return False


PathArg = str | os.PathLike[str] | None


def check_run_files(
    inputs: Mapping[str, PathArg | Sequence[PathArg]],
    outputs: Mapping[str, tuple[PathArg, str]],
    *,
    creates: PathArg | None = None,
) -> None:
    """The output policy, checked before a command does any work.

    ``inputs``: label (the option, e.g. ``--deployment``) -> path(s) read; ``outputs``:
    label -> (path, kind of ``OUTPUT_KINDS``). Refuses (BeaconnavError, one line) when an
    output is the same file as an input or another output (resolved, symlinks and hard links
    included), or when an existing output file is of another kind than what would replace it
    (a route taken for a deployment, a poses file for a plot). Replacing a file of the same
    kind (the previous run's) is allowed; the write itself is atomic. An output whose
    directory does not exist is refused here, before the work, unless that directory is
    ``creates``, the one directory the command makes itself (and checks itself).
    """
    read: list[tuple[str, Path]] = []
    for label, value in inputs.items():
        items: Sequence[Any] = value if isinstance(value, list | tuple) else [value]
        read += [(label, Path(item)) for item in items if item is not None]
    written = [(label, Path(p), kind) for label, (p, kind) in outputs.items() if p is not None]
    for index, (label, target, kind) in enumerate(written):
        for other_label, source in read:
            if _same_file(target, source):
                raise BeaconnavError(
                    f"{label} {target} is the same file as the input {other_label} {source}; "
                    "refusing to overwrite an input (choose another output name)"
                )
        for other_label, other, _ in written[:index]:
            if _same_file(target, other):
                raise BeaconnavError(
                    f"{label} {target} and {other_label} {other} are the same file; "
                    "each output needs its own name"
                )
        _check_kind(label, target, kind)
    made = None if creates is None else Path(creates)
    for label, target, _ in written:
        # Checked before the work, not only when the file is written: a placement that
        # computed for minutes must not then fail on a typo in the output's directory.
        parent = target.parent
        if made is not None and _same_place(parent, made):
            continue
        if not parent.is_dir():
            problem = "is not a directory" if parent.exists() else "does not exist"
            raise BeaconnavError(f"{label} {target}: directory {parent} {problem}")


def _same_place(one: Path, other: Path) -> bool:
    return one.resolve(strict=False) == other.resolve(strict=False)


def _check_kind(label: str, target: Path, kind: str) -> None:
    if target.is_dir():
        raise BeaconnavError(f"{label} {target}: cannot write: it is a directory")
    description, replaceable = OUTPUT_KINDS[kind]
    found = sniff_kind(target)
    if found is not None and found not in replaceable:
        raise BeaconnavError(
            f"{label} {target} exists and is {_SNIFF_NAMES.get(found, found)}, not "
            f"{description}; refusing to replace it (remove it or choose another name)"
        )
