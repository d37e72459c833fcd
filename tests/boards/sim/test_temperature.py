"""The robot image's temperature path in the firmware simulator: the scene's air temperature
sets both the speed of sound and the TMP36 voltage on A0, and the scene's AVCC the ADC
reference, which the firmware measures against the 1.1 V bandgap. At 0 C and 35 C, with AVCC at
4.7 V and 5.1 V (a USB-powered Mega), a beacon 3 m away is ranged within 10 mm.

simavr's bandgap reads exactly 1.100 V, the firmware's default stored constant: a board whose
bandgap is off (1.0..1.2 V per the datasheet) is not simulated here.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from beaconnav.protocol.radio import decode_radio
from tests.boards.sim.simrun import run_sim, static_scene

TOLERANCE_MM = 10.0


@pytest.mark.parametrize("temperature_c", [0.0, 35.0])
@pytest.mark.parametrize("avcc_v", [4.7, 5.1])
def test_that_a_3_m_range_holds_at_any_temperature_and_supply(
    sim_binary: Path, avr_out: Path, tmp_path: Path, temperature_c: float, avcc_v: float
) -> None:
    scene = static_scene(
        [{"id": 1, "x": 3.0, "y": 0.0, "theta_deg": 180.0}],
        temperature_c=temperature_c,
        robot={"avcc_v": avcc_v, "schedule": [1, 0, 0, 0, 0, 0, 0, 0]},
    )
    run = run_sim(sim_binary, avr_out, scene, tmp_path, 1.3)
    ranges = run.of_type("RANGE")
    assert len(ranges) >= 15
    assert all(abs(r["range_mm"] - 3000.0) <= TOLERANCE_MM for r in ranges), ranges
    # The firmware measured the temperature (TMP36 through the bandgap-measured AVCC).
    assert all(abs(r["temperature_cC"] - temperature_c * 100) <= 50 for r in ranges)


def test_that_each_beacon_measures_its_supply_against_the_scene_avcc(
    sim_binary: Path, avr_out: Path, tmp_path: Path
) -> None:
    """The beacon's analog side is set from the scene too (simavr would take 3.3 V for AVCC):
    RAW = 12 V puts 4.0 V on A0 through the 20k/10k divider, above 3.3 V, read against AVCC
    4.7 V and 5.1 V measured with the bandgap. The SYNC replies carry what each beacon
    measured."""
    beacons = [
        {"id": 1, "x": 1.0, "y": 0.0, "theta_deg": 180.0, "avcc_v": 4.7, "supply_v": 12.0},
        {"id": 2, "x": 0.0, "y": 1.0, "theta_deg": -90.0, "avcc_v": 5.1, "supply_v": 12.0},
        {"id": 3, "x": -1.0, "y": 0.0, "theta_deg": 0.0, "avcc_v": 5.0, "supply_v": 7.5},
    ]
    radio_log = tmp_path / "radio.txt"
    scene = static_scene(beacons, robot={"schedule": [1, 2, 3, 0, 0, 0, 0, 0]})
    run_sim(sim_binary, avr_out, scene, tmp_path, 1.0, "--radio-log", str(radio_log))
    supplies: dict[int, set[int]] = {}
    for fields in (line.split() for line in radio_log.read_text().splitlines()):
        if fields[0] == "tx" and fields[5].startswith("beacon"):
            sync = decode_radio(bytes.fromhex(fields[2]))
            assert sync.type == "SYNC"
            supplies.setdefault(sync.fields["beacon_id"], set()).add(sync.fields["supply_mv"])
    assert set(supplies) == {1, 2, 3}
    for beacon_id, supply_v in ((1, 12.0), (2, 12.0), (3, 7.5)):
        # 10-bit ADC of A0 and of the bandgap: about 1 % either way.
        assert all(
            abs(mv - 1000 * supply_v) <= 0.015 * 1000 * supply_v for mv in supplies[beacon_id]
        )
