#!/usr/bin/env python3
"""Check one linked AVR image: size against its budget, and no dynamic allocation linked in.

    check_image.py ELF --name beacon --flash-max 16384 --ram-max 1024 [--kind budget|chip]
                   [--require-vector N ...] [--stack-usage-dir DIR --frame-max BYTES]

Prints one line with flash (.text + .data) and static RAM (.data + .bss + .noinit), measured by
avr-size. Exits 1 if the image links malloc/free or operator new/delete (issue 3: no dynamic
allocation on either board), or if it exceeds the maxima: the beacon's budget (--kind budget)
or, for the robot, the chip itself (--kind chip), or if an interrupt handler the board's timing
depends on (--require-vector, the vector number) is missing: an ISR that LTO or a typo in a
vector name dropped would leave the default handler and silently break every timestamp.
With --stack-usage-dir (the *.su files gcc -fstack-usage wrote when each source was compiled),
it also fails any function whose stack frame exceeds --frame-max or whose frame is unbounded
(alloca, variable-length arrays), and prints the largest frames: static RAM is only part of the
RAM a board needs.
firmware/avr.mk runs it after every link; tests/boards/test_check_image.py runs it on small
images made to fail.
Only the standard library: it runs before any venv exists.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

# malloc family and the Itanium-ABI names of operator new/new[]/delete/delete[] on a 16-bit
# size_t target (j = unsigned int).
HEAP_SYMBOLS = frozenset(
    ["malloc", "calloc", "realloc", "free", "_Znwj", "_Znaj", "_ZdlPv", "_ZdaPv", "_ZdlPvj"]
)


class ImageError(Exception):
    """The image could not be measured; reported as one line."""


def run_tool(arguments: list[str]) -> str:
    try:
        result = subprocess.run(arguments, capture_output=True, text=True, check=False)
    except FileNotFoundError:
        raise ImageError(f"{arguments[0]} not found (Debian package binutils-avr)") from None
    if result.returncode != 0:
        message = result.stderr.strip().splitlines()
        raise ImageError(f"{' '.join(arguments)} failed: {message[0] if message else '?'}")
    return result.stdout


def section_sizes(elf: str, size_tool: str = "avr-size") -> dict[str, int]:
    sizes: dict[str, int] = {}
    for line in run_tool([size_tool, "-A", elf]).splitlines():
        parts = line.split()
        if len(parts) >= 2 and parts[0].startswith(".") and parts[1].isdigit():
            sizes[parts[0]] = int(parts[1])
    if ".text" not in sizes:
        raise ImageError(f"{elf}: no .text section (not an AVR ELF?)")
    return sizes


def defined_symbols(elf: str, nm_tool: str = "avr-nm") -> dict[str, str]:
    """Symbol name -> nm type letter (T = global text, W = weak, ...)."""
    symbols = {}
    for line in run_tool([nm_tool, "--defined-only", elf]).splitlines():
        parts = line.split()
        if len(parts) == 3:
            symbols[parts[2]] = parts[1]
    return symbols


def demangled_symbols(elf: str, nm_tool: str = "avr-nm") -> set[str]:
    """Demangled names of the image's defined symbols (what -fstack-usage prints)."""
    names = set()
    for line in run_tool([nm_tool, "--defined-only", "-C", elf]).splitlines():
        parts = line.split(maxsplit=2)
        if len(parts) == 3:
            names.add(parts[2])
    return names


def stack_frames(directory: str, linked: set[str]) -> list[tuple[str, int, str]]:
    """(function, bytes, qualifier) from the *.su files under directory, largest first.

    Our own code (files under ``own/``) counts whole, linked or not. Third-party code (the
    Arduino core, RF24) counts only for functions the image links under their own name
    (``linked``: demangled symbol names), so RF24's unused printDetails() does not.
    """
    paths = sorted(Path(directory).rglob("*.su"))
    if not paths:
        raise ImageError(
            f"{directory}: no *.su files (were its sources compiled with -fstack-usage?)"
        )
    frames = []
    for path in paths:
        own = "own" in path.relative_to(directory).parts
        for number, line in enumerate(path.read_text().splitlines(), start=1):
            parts = line.rsplit("\t", 2)
            if len(parts) != 3 or not parts[1].isdigit():
                raise ImageError(f"{path}:{number}: not a -fstack-usage line: {line!r}")
            location, size, qualifier = parts
            # "file:line:col:function": the function (C++ signatures contain "::" too).
            pieces = location.split(":", 3)
            function = pieces[3] if len(pieces) == 4 else location
            if own or function in linked:
                frames.append((function, int(size), qualifier))
    frames.sort(key=lambda frame: -frame[1])
    return frames


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("elf")
    parser.add_argument("--name", required=True, help="board name for the report")
    parser.add_argument("--flash-max", type=int, required=True, help="bytes")
    parser.add_argument("--ram-max", type=int, required=True, help="bytes of static RAM")
    parser.add_argument(
        "--kind", choices=["budget", "chip"], default="budget", help="what the maxima are"
    )
    parser.add_argument(
        "--require-vector",
        type=int,
        action="append",
        default=[],
        metavar="N",
        help="interrupt vector that must have its own handler (repeatable)",
    )
    parser.add_argument("--stack-usage-dir", help="directory of the link's -fstack-usage files")
    parser.add_argument("--frame-max", type=int, help="largest stack frame allowed, bytes")
    args = parser.parse_args(argv)
    if (args.stack_usage_dir is None) != (args.frame_max is None):
        parser.error("--stack-usage-dir and --frame-max go together")
    try:
        sizes = section_sizes(args.elf)
        symbols = defined_symbols(args.elf)
        frames = (
            stack_frames(args.stack_usage_dir, demangled_symbols(args.elf))
            if args.stack_usage_dir
            else []
        )
    except ImageError as error:
        print(f"check_image.py: error: {error}", file=sys.stderr)
        return 1
    flash = sizes.get(".text", 0) + sizes.get(".data", 0)
    ram = sizes.get(".data", 0) + sizes.get(".bss", 0) + sizes.get(".noinit", 0)
    kind = args.kind
    print(
        f"  {args.name}: flash {flash} / {args.flash_max} B "
        f"({100.0 * flash / args.flash_max:.1f}%), static RAM {ram} / {args.ram_max} B "
        f"({100.0 * ram / args.ram_max:.1f}%) [{kind}]"
    )
    if frames:
        largest = ", ".join(f"{name} {size} B" for name, size, _ in frames[:3])
        print(f"  {args.name}: largest stack frames: {largest}")
    heap = sorted(name for name in symbols if name in HEAP_SYMBOLS)
    # Unhandled vectors are weak aliases of __bad_interrupt (nm type W); a handler is type T.
    missing = [n for n in args.require_vector if symbols.get(f"__vector_{n}") != "T"]
    status = 0
    if missing:
        print(
            f"check_image.py: error: {args.name} has no handler for interrupt vector(s) "
            f"{' '.join(str(n) for n in missing)}",
            file=sys.stderr,
        )
        status = 1
    if heap:
        print(
            f"check_image.py: error: {args.name} links dynamic allocation: {' '.join(heap)}",
            file=sys.stderr,
        )
        status = 1
    # "dynamic,bounded" (arguments pushed for a call, with a known bound) is fine; plain
    # "dynamic" has no bound.
    dynamic = [name for name, _, qualifier in frames if qualifier == "dynamic"]
    if dynamic:
        print(
            f"check_image.py: error: {args.name} has dynamic stack frames: {'; '.join(dynamic)}",
            file=sys.stderr,
        )
        status = 1
    too_big = [(name, size) for name, size, _ in frames if size > (args.frame_max or 0)]
    if args.frame_max is not None and too_big:
        listed = "; ".join(f"{name} {size} B" for name, size in too_big)
        print(
            f"check_image.py: error: {args.name} stack frame(s) over {args.frame_max} B: {listed}",
            file=sys.stderr,
        )
        status = 1
    if flash > args.flash_max:
        print(
            f"check_image.py: error: {args.name} flash {flash} B exceeds its {kind} "
            f"of {args.flash_max} B",
            file=sys.stderr,
        )
        status = 1
    if ram > args.ram_max:
        print(
            f"check_image.py: error: {args.name} static RAM {ram} B exceeds its {kind} "
            f"of {args.ram_max} B",
            file=sys.stderr,
        )
        status = 1
    return status


if __name__ == "__main__":
    sys.exit(main())
