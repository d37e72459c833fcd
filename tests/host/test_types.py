"""Array annotations have one home: ``beaconnav._types`` defines every numpy array alias."""

from __future__ import annotations

import re
from pathlib import Path

PACKAGE = Path(__file__).parents[2] / "host" / "beaconnav"
ALIAS_OR_INLINE = re.compile(r"NDArray\[")


def test_that_no_module_but_types_spells_out_an_ndarray_annotation() -> None:
    offenders = [
        f"{path.relative_to(PACKAGE)}:{number}"
        for path in sorted(PACKAGE.rglob("*.py"))
        if path.name != "_types.py"
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1)
        if ALIAS_OR_INLINE.search(line)
    ]
    assert offenders == [], f"use beaconnav._types aliases instead: {offenders}"
