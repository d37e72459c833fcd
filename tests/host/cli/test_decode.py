"""`beaconnav decode`: every valid frame out as JSON, errors summarised; exit 1 if none."""

from __future__ import annotations

import json
import random
import subprocess
import sys
from pathlib import Path

import pytest

from beaconnav.cli import main

VECTORS = Path(__file__).resolve().parents[3] / "protocol" / "vectors"


def all_vectors() -> list[dict[str, object]]:
    out: list[dict[str, object]] = []
    for path in sorted(VECTORS.glob("*.json")):
        out += json.loads(path.read_text(encoding="utf-8"))
    return out


def garbage_stream(seed: int) -> bytes:
    rng = random.Random(seed)
    stream = bytearray()
    for vector in all_vectors():
        stream += bytes(rng.randrange(256) for _ in range(rng.randrange(0, 50)))
        stream += bytes.fromhex(str(vector["wire_hex"]))
    stream += bytes(rng.randrange(256) for _ in range(17))
    return bytes(stream)


def expected_objects() -> list[dict[str, object]]:
    return [{"type": v["type"], **v["fields"]} for v in all_vectors()]  # type: ignore[dict-item]


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_that_decode_recovers_every_vector_from_garbage(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], seed: int
) -> None:
    capture = tmp_path / "capture.bin"
    capture.write_bytes(garbage_stream(seed))
    assert main(["decode", str(capture)]) == 0
    out, err = capsys.readouterr()
    assert [json.loads(line) for line in out.splitlines()] == expected_objects()
    assert err.splitlines()[-1].startswith(
        f"beaconnav decode: {len(expected_objects())} frames, errors: "
    )


def test_that_the_installed_command_reads_stdin() -> None:
    stream = garbage_stream(7)
    result = subprocess.run(
        [sys.executable, "-m", "beaconnav", "decode", "-"],
        input=stream,
        capture_output=True,
        check=False,
    )
    assert result.returncode == 0
    lines = result.stdout.decode().splitlines()
    assert [json.loads(line) for line in lines] == expected_objects()
    assert b"garbage_bytes" in result.stderr


def test_that_a_missing_file_is_one_clear_line_and_exit_1(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    missing = tmp_path / "nope.bin"
    assert main(["decode", str(missing)]) == 1
    err = capsys.readouterr().err
    assert err == f"beaconnav decode: error: {missing}: no such file\n"


def test_that_pure_garbage_exits_1_with_errors_counted(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    capture = tmp_path / "noise.bin"
    capture.write_bytes(bytes(random.Random(5).randrange(256) for _ in range(5000)))
    assert main(["decode", str(capture)]) == 1
    out, err = capsys.readouterr()
    assert out == ""
    assert len(err.splitlines()) == 1
    assert "no valid frame in 5000 bytes" in err and "garbage_bytes" in err


def test_that_a_board_with_another_fingerprint_is_warned_about_once(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from beaconnav.protocol import encode_frame

    status = next(v for v in all_vectors() if v["name"] == "status_healthy")
    fields = {**status["fields"], "protocol_fingerprint": 0x12345678}  # type: ignore[dict-item]
    capture = tmp_path / "old-board.bin"
    capture.write_bytes(encode_frame("STATUS", fields) * 2)
    assert main(["decode", str(capture)]) == 0
    out, err = capsys.readouterr()
    assert len(out.splitlines()) == 2
    assert err.count("fingerprint 0x12345678") == 1
