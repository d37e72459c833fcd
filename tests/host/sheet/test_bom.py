"""The deployment's bill of materials: beacon parts x N, robot parts once, shared tools once."""

from __future__ import annotations

from pathlib import Path

import pytest

from beaconnav.errors import InputFileError
from beaconnav.sheet.bom import default_bom_path, deployment_bom

HEADER = "board,part,quantity,example_supplier,example_supplier_part_number,note\n"


def test_that_quantities_scale_with_the_beacon_count(tmp_path: Path) -> None:
    bom = tmp_path / "bom.csv"
    bom.write_text(
        HEADER
        + "beacon,Pro Mini,1,SparkFun,DEV-1,\n"
        + "beacon,resistor,2,generic,,\n"
        + "beacon,FTDI adapter (shared tool),1,SparkFun,DEV-2,\n"
        + "robot,Mega,1,Seeed,,\n",
        encoding="utf-8",
    )
    lines = deployment_bom(bom, 5)
    assert [(line.part, line.quantity) for line in lines] == [
        ("Pro Mini", 5),
        ("resistor", 10),
        ("FTDI adapter", 1),
        ("Mega", 1),
    ]


def test_that_the_repository_bom_is_found_and_read() -> None:
    lines = deployment_bom(default_bom_path(), 3)
    pro_mini = [line for line in lines if "Pro Mini" in line.part]
    assert len(pro_mini) == 1 and pro_mini[0].quantity == 3


def test_that_a_bad_quantity_names_the_file_and_line(tmp_path: Path) -> None:
    bom = tmp_path / "bom.csv"
    bom.write_text(HEADER + "beacon,Pro Mini,one,SparkFun,,\n", encoding="utf-8")
    with pytest.raises(InputFileError, match=r"bom.csv:2: quantity 'one'"):
        deployment_bom(bom, 2)
