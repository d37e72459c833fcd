"""The sheet's command lines are ones the installed tools accept."""

from __future__ import annotations

import shlex

from beaconnav.cli import build_parser
from beaconnav.sheet.render import configure_command


def test_that_the_configure_alternative_is_a_command_line_configure_accepts() -> None:
    argv = shlex.split(configure_command(7))
    assert argv[0] == "beaconnav"
    args = build_parser("configure").parse_args(argv[1:])
    assert args.command == "configure"
    assert "beacon_id=7" in args.fields
