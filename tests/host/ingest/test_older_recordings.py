"""Recordings made under an earlier protocol fingerprint: read when their frames are laid out as
this host's, refused with one line naming the fingerprint (and who recorded it) when not.

``fixtures/older-0x3c23b403.bnrec`` was written by the beaconnav of commit 07f533b (fingerprint
0x3C23B403: before CALIBRATION and LOG_LEVEL), with that commit's own encoder and recorder
(``fixtures/make_older_recording.py`` says how). The layouts a board sends have not changed since,
so it must replay as if it were new. The unreadable cases are built here from this spec with one
field changed, through the generator that builds the registry (protocol/gen/history.py).
"""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml

from beaconnav.cli import main
from beaconnav.errors import BeaconnavError
from beaconnav.ingest import Recorder, ReplaySource, read_recording
from beaconnav.ingest.events import LogEvent, RangeEvent, StatusEvent, TimeoutEvent
from beaconnav.ingest.recorder import KIND_HOST_LINK, KIND_META
from beaconnav.protocol import FINGERPRINT, encode_frame
from beaconnav.protocol import history as host_history
from beaconnav.protocol.defs import PastFingerprint
from protocol.gen import history as gen_history
from protocol.gen.model import SPEC_PATH

FIXTURES = Path(__file__).parent / "fixtures"
OLDER = FIXTURES / "older-0x3c23b403.bnrec"
OLDER_FINGERPRINT = 0x3C23B403


def current_raw_spec() -> dict[str, object]:
    raw = yaml.safe_load(SPEC_PATH.read_text(encoding="utf-8"))
    assert isinstance(raw, dict)
    return raw


def with_range_mm_as_u16(raw: dict[str, object]) -> dict[str, object]:
    changed = copy.deepcopy(raw)
    fields = changed["host_link"]["messages"]["RANGE"]["fields"]  # type: ignore[index]
    next(f for f in fields if f["name"] == "range_mm")["type"] = "u16"
    return changed


def status_fields(fingerprint: int) -> dict[str, int]:
    return {
        "uptime_ms": 1000,
        "fw_version": 1,
        "reset_cause": 1,
        "flags": 2,
        "protocol_fingerprint": fingerprint,
        "rx_crc_errors": 0,
        "rx_cobs_errors": 0,
        "rx_length_errors": 0,
        "rx_unknown_type": 0,
        "radio_tx_failures": 0,
        "range_timeouts": 0,
    }


def recording_from(path: Path, fingerprint: int, version: str = "0.0.9") -> Path:
    """A recording by a beaconnav ``version`` of a board that sends ``fingerprint``."""
    meta = {"transport": "serial", "beaconnav": version, "protocol_fingerprint": fingerprint}
    clock = iter(range(1_000_000_000, 2_000_000_000, 1_000))
    with Recorder(path, meta=meta, host_clock_ns=lambda: next(clock)) as recorder:
        recorder.write_host_link(encode_frame("STATUS", status_fields(fingerprint)))
    return path


def test_that_the_fixture_really_is_an_older_recording() -> None:
    records, _ = read_recording(OLDER)
    meta = next(r.meta() for r in records if r.kind == KIND_META)
    assert meta["protocol_fingerprint"] == OLDER_FINGERPRINT != FINGERPRINT
    assert any(r.kind == KIND_HOST_LINK for r in records)


def test_that_a_recording_under_an_earlier_fingerprint_with_the_same_layouts_replays() -> None:
    source = ReplaySource(OLDER)

    events = list(source)

    statuses = [e for e in events if isinstance(e, StatusEvent)]
    assert [s.fields["protocol_fingerprint"] for s in statuses] == [OLDER_FINGERPRINT] * 2
    ranges = [e for e in events if isinstance(e, RangeEvent)]
    assert len(ranges) == 9 and {r.beacon_id for r in ranges} == {1, 2}
    assert ranges[0].range_m == pytest.approx(1.75, abs=1e-4)  # beacon 1, seq 0: 1500 + 250 mm
    assert [e.seq for e in events if isinstance(e, TimeoutEvent)] == [7]
    assert [e.text for e in events if isinstance(e, LogEvent)] == ["recorded under 0x3C23B403"]
    assert source.stats.errors["fingerprint_mismatch"] == 0


def test_that_decode_notes_an_earlier_fingerprint_and_decodes_its_frames(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    records, _ = read_recording(OLDER)
    capture = tmp_path / "older.bin"
    capture.write_bytes(b"".join(r.payload for r in records if r.kind == KIND_HOST_LINK))

    assert main(["decode", str(capture)]) == 0

    out, err = capsys.readouterr()
    assert len(out.splitlines()) == 14  # 2 STATUS, 9 RANGE, 1 RANGE_TIMEOUT, ODOMETRY, LOG
    assert "note: the board speaks protocol fingerprint 0x3c23b403" in err
    assert "commit 07f533b" in err and "decoded as usual" in err


def test_that_an_unknown_fingerprint_is_refused_naming_it_and_the_version_that_recorded_it(
    tmp_path: Path,
) -> None:
    path = recording_from(tmp_path / "foreign.bnrec", 0x12345678, version="0.0.9")

    with pytest.raises(BeaconnavError) as raised:
        list(ReplaySource(path))

    message = str(raised.value)
    assert "protocol fingerprint 0x12345678" in message
    assert "recorded by beaconnav 0.0.9" in message
    assert "\n" not in message


def test_that_localize_refuses_such_a_replay_with_one_line_and_exit_1(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from beaconnav.deployment import Beacon, CoverageModel, Deployment, save_deployment

    deployment = tmp_path / "deployment.yaml"
    beacons = [
        Beacon(id=1, x=0.0, y=0.0, theta_deg=45.0),
        Beacon(id=2, x=4.0, y=0.0, theta_deg=135.0),
    ]
    save_deployment(deployment, Deployment(beacons=beacons, model=CoverageModel()))
    path = recording_from(tmp_path / "foreign.bnrec", 0x12345678)
    out = tmp_path / "poses.jsonl"

    status = main(
        ["localize", "--deployment", str(deployment), "--replay", str(path), "--out", str(out)]
    )

    err = capsys.readouterr().err
    assert status == 1
    assert "protocol fingerprint 0x12345678" in err and "Traceback" not in err
    assert not out.exists()


def test_that_a_known_fingerprint_with_another_layout_is_refused_with_the_difference(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Fixture: the registry as the generator would write it had a release sent range_mm as u16.
    current = gen_history.recorded_layout(current_raw_spec())
    old = gen_history.recorded_layout(with_range_mm_as_u16(current_raw_spec()))
    reason = gen_history.unreadable_because(old, current)
    past = PastFingerprint(0x0BADF00D, 1, "abc1234", reason)
    monkeypatch.setitem(host_history.PAST_FINGERPRINTS, 0x0BADF00D, past)
    path = recording_from(tmp_path / "old-layout.bnrec", 0x0BADF00D, version="0.0.5")

    with pytest.raises(BeaconnavError) as raised:
        list(ReplaySource(path))

    message = str(raised.value)
    assert "protocol fingerprint 0x0badf00d" in message
    assert "commit abc1234" in message and "recorded by beaconnav 0.0.5" in message
    assert "its RANGE fields differ" in message


def test_that_every_past_fingerprint_is_in_the_generated_registry() -> None:
    entries = gen_history.load_history()
    values = [int(entry["fingerprint"], 16) for entry in entries]
    assert values[-1] == FINGERPRINT
    assert OLDER_FINGERPRINT in values
    assert set(values) == set(host_history.PAST_FINGERPRINTS)


class TestWhatTheGeneratorCallsReadable:
    def test_the_same_layout_is_readable(self) -> None:
        layout = gen_history.recorded_layout(current_raw_spec())
        assert gen_history.unreadable_because(layout, copy.deepcopy(layout)) is None

    def test_a_changed_field_type_is_not(self) -> None:
        old = gen_history.recorded_layout(with_range_mm_as_u16(current_raw_spec()))
        new = gen_history.recorded_layout(current_raw_spec())
        assert (
            gen_history.unreadable_because(old, new) == "its RANGE fields differ from this host's"
        )

    def test_a_message_or_enum_value_added_since_keeps_older_recordings_readable(self) -> None:
        new = gen_history.recorded_layout(current_raw_spec())
        old = copy.deepcopy(new)
        del old["messages"]["ODOMETRY"]
        del old["can"]["ODOMETRY"]
        old["values"]["TIMEOUT_REASON"].pop("JITTER_GATE")
        assert gen_history.unreadable_because(old, new) is None

    def test_a_renumbered_enum_value_is_not(self) -> None:
        new = gen_history.recorded_layout(current_raw_spec())
        old = copy.deepcopy(new)
        old["values"]["TIMEOUT_REASON"]["TOO_FAR"] = 9
        assert "TIMEOUT_REASON.TOO_FAR" in str(gen_history.unreadable_because(old, new))

    def test_a_request_added_since_does_not_count(self) -> None:
        raw = current_raw_spec()
        older = copy.deepcopy(raw)
        del older["host_link"]["messages"]["CALIBRATION"]  # type: ignore[index]
        assert gen_history.recorded_layout(older) == gen_history.recorded_layout(raw)
