"""firmware/avr.mk refuses an RF24 source archive whose hash is not the pinned one."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

from tests.boards.scripts import REPO_ROOT

AVR_MK = REPO_ROOT / "firmware" / "avr.mk"


def test_that_a_tampered_pyrf24_sdist_is_refused_with_one_clear_line(tmp_path: Path) -> None:
    cache = tmp_path / "cache"
    cache.mkdir()
    (cache / "pyrf24-0.6.0.tar.gz").write_bytes(b"not the sdist")
    result = subprocess.run(
        [
            "make",
            "--no-print-directory",
            "-f",
            str(AVR_MK),
            f"PYRF24_CACHE={cache}",
            f"OUT={tmp_path / 'out'}",
            "rf24-source",
        ],
        cwd=REPO_ROOT,
        capture_output=True,
        text=True,
    )
    assert result.returncode != 0
    errors = [line for line in result.stderr.splitlines() if line.startswith("avr.mk: error:")]
    assert len(errors) == 1
    assert "pyrf24-0.6.0.tar.gz does not match sha256" in errors[0]
    assert not (tmp_path / "out" / "rf24-1.5.0" / "RF24.cpp").exists()


def test_that_the_pinned_hash_is_a_full_sha256() -> None:
    match = re.search(r"^PYRF24_SHA256 := ([0-9a-f]+)$", AVR_MK.read_text(), re.MULTILINE)
    assert match and len(match.group(1)) == 64
