"""Write bench/results/fuzz.md from the libFuzzer/atheris logs of `make fuzz`."""

from __future__ import annotations

import datetime
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def done_line(log: Path, clean: str) -> str:
    matches = re.findall(r"^Done (\d+) runs in (\d+) second", log.read_text(errors="replace"), re.M)
    if not matches:
        return "did not finish"
    runs, seconds = matches[-1]
    return f"{int(runs):,} inputs in {seconds} s, no crash, {clean}"


def main() -> int:
    build = ROOT / "build" / "fuzz"
    rows = [
        (
            "C++ stream decoder (libFuzzer, ASan + UBSan)",
            done_line(build / "c.log", "no sanitizer report"),
        ),
        ("Python stream decoder (atheris)", done_line(build / "py.log", "no exception")),
        (
            "Python input loaders: deployment, maps + images, paths, candidates, JSON lines "
            "(atheris)",
            done_line(build / "loaders.log", "no exception but one-line BeaconnavErrors"),
        ),
    ]
    text = [
        f"# Fuzzing (`make fuzz`, {datetime.date.today().isoformat()})",
        "",
        "Both decoder harnesses mix raw bytes with frames built around mutated payloads whose",
        "CRCs are computed, so the fuzzers get past the CRC; the loader harness mixes raw bytes",
        "with valid documents that get a fuzzed value and a spliced YAML token (tests/fuzz/).",
        "",
        "| decoder | result |",
        "| --- | --- |",
        *[f"| {name} | {result} |" for name, result in rows],
        "",
    ]
    out = ROOT / "bench" / "results" / "fuzz.md"
    out.write_text("\n".join(text), encoding="utf-8")
    print("\n".join(text))
    return 0 if all("no crash" in r for _, r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
