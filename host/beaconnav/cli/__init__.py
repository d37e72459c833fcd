# PYTHON_ARGCOMPLETE_OK
"""The ``beaconnav`` command line.

Commands are registered lazily, as python-can registers its interfaces: ``COMMANDS`` maps each
name to the module that implements it and the one-line help that ``beaconnav --help`` lists.
Only the chosen command's module is imported, so ``beaconnav --help`` and ``beaconnav decode``
do not pay for scipy, matplotlib or highspy, which other commands need.

A command module ``beaconnav/cli/cmd_<name>.py`` exposes ``register(subparsers) -> None``: it
calls ``subparsers.add_parser(name, description=...)`` (the one-line help comes from
``COMMANDS``, never from the module) and sets ``func`` via ``parser.set_defaults(func=run)``,
where ``run(args) -> int`` returns the exit status. A new command is one line here.
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, NamedTuple, NoReturn

from beaconnav import __version__
from beaconnav.cli.signals import exit_status, signal_name, signals_as_exceptions
from beaconnav.errors import BeaconnavError, Terminated


class OneLineErrorParser(argparse.ArgumentParser):
    """Usage errors as one line naming the option (``--help`` shows the usage)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


class Command(NamedTuple):
    module: str
    help: str
    #: What ``beaconnav NAME --help`` ends with: one runnable example (from the repository root).
    example: str


OFFICE = "examples/office/office.yaml"
ROUTE = "examples/office/office-route.yaml"

COMMANDS: dict[str, Command] = {
    "calibrate": Command(
        "beaconnav.cli.cmd_calibrate",
        "robot's range offset and scale from taped distances",
        "beaconnav calibrate --port /dev/ttyACM0 --beacon 3 --distances-mm 500,1500,3000",
    ),
    "configure": Command(
        "beaconnav.cli.cmd_configure",
        "send one request to a board, report its ACK",
        "beaconnav configure --port /dev/ttyUSB0 BEACON_CONFIG beacon_id=3 latency_trim_us=-12",
    ),
    "decode": Command(
        "beaconnav.cli.cmd_decode",
        "decode raw host-link bytes to JSON lines",
        "beaconnav decode run.bin > frames.jsonl",
    ),
    "evaluate": Command(
        "beaconnav.cli.cmd_evaluate",
        "score a deployment on a path: coverage or N simulated runs",
        f"beaconnav evaluate --map {OFFICE} --path {ROUTE} \\\n"
        "      --deployment deployment.yaml --png classes.png --json-out scores.json\n"
        f"  beaconnav evaluate --map {OFFICE} --path {ROUTE} \\\n"
        "      --deployment deployment.yaml --monte-carlo 100 --seed 1 --json-out mc.json",
    ),
    "localize": Command(
        "beaconnav.cli.cmd_localize",
        "particle-filter localisation from ranges (+ odometry)",
        f"beaconnav localize --deployment deployment.yaml --map {OFFICE} \\\n"
        "      --port /dev/ttyACM0 --out poses.jsonl --record run.bin",
    ),
    "maps": Command(
        "beaconnav.cli.cmd_maps",
        "random maps, map pictures and conversion",
        f"beaconnav maps show --map {OFFICE} --path {ROUTE} --png office.png",
    ),
    "place": Command(
        "beaconnav.cli.cmd_place",
        "place N beacons for a route (error along it, or paper)",
        f"beaconnav place --map {OFFICE} --path {ROUTE} \\\n"
        "      --beacons 8 --max-blind-m 3 --seed 1 --out deployment.yaml\n"
        "  beaconnav place --site examples/site/site.yaml --algorithm exact --out placed/",
    ),
    "record": Command(
        "beaconnav.cli.cmd_record",
        "record a serial port or CAN bus to a crash-safe file",
        "beaconnav record --port /dev/ttyACM0 --out run.bin --duration-s 60",
    ),
    "routes": Command(
        "beaconnav.cli.cmd_routes",
        "route heat maps and min-max sensor placement (route paper)",
        "beaconnav routes heatmap --scenario examples/ward/ward-scenario.yaml \\\n"
        "      --png heat.png --out heat.npz\n"
        "  beaconnav routes place --scenario examples/ward/ward-scenario.yaml \\\n"
        "      --heatmap heat.npz --sensors 12 --budget 14 --out deployment.yaml --png placed.png",
    ),
    "score": Command(
        "beaconnav.cli.cmd_score",
        "compare poses with the truth: RMSE, per-waypoint, PCRB",
        "beaconnav score --truth truth.jsonl --poses poses.jsonl --deployment deployment.yaml \\\n"
        f"      --map {OFFICE} --png score.png --json-out score.json",
    ),
    "sheet": Command(
        "beaconnav.cli.cmd_sheet",
        "installer's sheet: plan, tapes, flash commands (HTML/PDF)",
        f"beaconnav sheet --deployment deployment.yaml --map {OFFICE} \\\n"
        f"      --path {ROUTE} --out sheet/   # sheet.html, sheet.pdf, beacons.csv",
    ),
    "smooth": Command(
        "beaconnav.cli.cmd_smooth",
        "smooth a recorded run with GTSAM; survey beacons, calibrate",
        "beaconnav smooth --deployment deployment.yaml --replay run.bin \\\n"
        "      --out smoothed.jsonl --survey --survey-out survey.json",
    ),
    "simulate": Command(
        "beaconnav.cli.cmd_simulate",
        "simulate a robot run: host-link bytes plus the true path",
        f"beaconnav simulate --map {OFFICE} --path {ROUTE} \\\n"
        "      --deployment deployment.yaml --seed 1 --out run.bin --truth truth.jsonl",
    ),
}


class _HelpFormatter(argparse.HelpFormatter):
    """argparse's wrapping for descriptions; the example epilog keeps its lines as written."""

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        if text.startswith("example:"):
            return "".join(indent + line for line in text.splitlines(keepends=True))
        return super()._fill_text(text, width, indent)


if TYPE_CHECKING:
    _SubParsers = argparse._SubParsersAction[argparse.ArgumentParser]
else:  # not subscriptable at run time
    _SubParsers = argparse._SubParsersAction


class _CommandParsers(_SubParsers):
    """The subparsers action: every command's one-line help comes from COMMANDS."""

    def add_parser(self, name: str, **kwargs: Any) -> argparse.ArgumentParser:
        if name not in COMMANDS:
            raise ValueError(f"command {name!r} is not in beaconnav.cli.COMMANDS")
        for key in ("help", "epilog"):
            if key in kwargs:
                raise ValueError(f"command {name!r}: its {key} belongs in COMMANDS")
        kwargs.setdefault("formatter_class", _HelpFormatter)
        parser: argparse.ArgumentParser = super().add_parser(
            name,
            help=COMMANDS[name].help,
            epilog=f"example:\n  {COMMANDS[name].example}",
            **kwargs,
        )
        return parser


def chosen_command(argv: Sequence[str]) -> str | None:
    """The command word of argv: the top-level parser has only flags, so the first non-flag."""
    return next((word for word in argv if not word.startswith("-")), None)


class _TopHelpFormatter(argparse.HelpFormatter):
    """The top help's command list, one line per command. argparse measures the command names
    at the list's indent but prints them two columns further in, so a name of nine or more
    characters (calibrate, configure) would push its help onto a line of its own."""

    def add_argument(self, action: argparse.Action) -> None:
        super().add_argument(action)
        if isinstance(action, argparse._SubParsersAction) and action.help != argparse.SUPPRESS:
            for choice in action._get_subactions():
                width = len(self._format_action_invocation(choice)) + self._current_indent + 4
                self._action_max_length = max(self._action_max_length, width)


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The top parser. Only `command`'s module is imported and registers its arguments; every
    other command is listed by name and help alone (enough for `beaconnav --help`)."""
    parser = OneLineErrorParser(
        prog="beaconnav",
        formatter_class=_TopHelpFormatter,
        description="Ultrasonic range-beacon navigation: plan beacons, print the installer's "
        "sheet, record, simulate, localise and score.",
    )
    parser.add_argument("--version", action="version", version=f"beaconnav {__version__}")
    subparsers = parser.add_subparsers(
        dest="command", metavar="COMMAND", action=_CommandParsers, required=True
    )
    for name, entry in COMMANDS.items():
        if name == command:
            importlib.import_module(entry.module).register(subparsers)
        else:
            subparsers.add_parser(name)
    return parser


def _reopen_closed_standard_streams() -> set[str]:
    """Started with stdin/stdout/stderr closed (``<&-``): point them at /dev/null.

    Returns the names of the streams that were closed, so a command that needs one (decode
    reads stdin, writes stdout) can refuse with a clear line instead of an AttributeError.
    """

    closed = set()
    for name, mode in (("stdin", "r"), ("stdout", "w"), ("stderr", "w")):
        if getattr(sys, name) is None:
            setattr(sys, name, open(os.devnull, mode))  # noqa: SIM115 - lives as long as we do
            closed.add(name)
    return closed


#: The standard streams this process started without (see _reopen_closed_standard_streams).
CLOSED_STREAMS: set[str] = set()


def _complete(arguments: list[str]) -> None:
    """Shell completion (argcomplete): only when the shell asks, so a normal start never pays
    for it. The line being completed names the command, so only that command's module loads.
    Enable with ``eval "$(register-python-argcomplete beaconnav)"``."""
    if "_ARGCOMPLETE" not in os.environ:
        return
    import argcomplete

    words = os.environ.get("COMP_LINE", "").split()[1:]
    argcomplete.autocomplete(build_parser(chosen_command(words)))


def main(argv: Sequence[str] | None = None) -> int:
    CLOSED_STREAMS.update(_reopen_closed_standard_streams())
    arguments = list(sys.argv[1:] if argv is None else argv)
    _complete(arguments)
    parser = build_parser(chosen_command(arguments))
    args = parser.parse_args(arguments)
    try:
        with signals_as_exceptions():
            status: int = args.func(args)
    except BeaconnavError as error:
        # One line whatever the message holds (a quoted value may carry a newline).
        text = " ".join(str(error).split("\n"))
        print(f"beaconnav {args.command}: error: {text}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"beaconnav {args.command}: interrupted (SIGINT)", file=sys.stderr)
        return exit_status(signal.SIGINT)
    except Terminated as stop:
        print(f"beaconnav {args.command}: {signal_name(stop.signum)}: stopped", file=sys.stderr)
        return exit_status(stop.signum)
    except BrokenPipeError:
        # `beaconnav decode log.bin | head` closes stdout early; that is not an error.
        return 0
    except MemoryError:
        print(
            f"beaconnav {args.command}: error: out of memory (an input beyond what this "
            "machine holds; see docs/input-output-policy.md for the size budgets)",
            file=sys.stderr,
        )
        return 1
    except OSError as error:
        # Anything the commands did not turn into a BeaconnavError themselves (a port that
        # vanished, a file that could not be read or written): one line, no traceback.
        where = f"{error.filename}: " if error.filename is not None else ""
        print(
            f"beaconnav {args.command}: error: {where}{error.strerror or error}",
            file=sys.stderr,
        )
        return 1
    return status


if __name__ == "__main__":
    sys.exit(main())
