"""Every file generated from the spec, as {repo-relative path: text}."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path
from typing import Any

import yaml

from protocol.gen.emit_python import emit_python, emit_python_constants
from protocol.gen.history import (
    emit_python_history,
    history_text,
    load_history,
    recorded_layout,
    with_current,
)
from protocol.gen.model import Spec

ROOT = Path(__file__).resolve().parents[2]
C_SUFFIXES = (".h", ".c", ".cpp")


def clang_format(relative: str, text: str) -> str:
    """Generated C++ is formatted like hand-written code, so one style check covers both."""
    exe = shutil.which("clang-format")
    if exe is None:
        raise SystemExit("protocol.gen: clang-format is needed (apt-get install clang-format)")
    result = subprocess.run(
        [exe, "--style=file", f"--assume-filename={ROOT / relative}"],
        input=text,
        capture_output=True,
        text=True,
        check=True,
        cwd=ROOT,
    )
    return result.stdout


def generated_files(spec: Spec, history: list[dict[str, Any]] | None = None) -> dict[str, str]:
    """``history``: the fingerprint registry to start from (default: protocol/history.json)."""
    layout = recorded_layout(yaml.safe_load(spec.source_text))
    entries = with_current(
        load_history() if history is None else history,
        spec.fingerprint,
        layout,
        spec.protocol_version,
    )
    files = {
        "host/beaconnav/protocol/_spec.py": emit_python(spec),
        "host/beaconnav/protocol/constants.py": emit_python_constants(spec),
        "host/beaconnav/protocol/_history.py": emit_python_history(entries, layout),
        "protocol/history.json": history_text(entries),
    }
    try:
        from protocol.gen.emit_c import emit_c
    except ImportError:  # pragma: no cover - during bring-up only
        pass
    else:
        files.update({k: clang_format(k, v) for k, v in emit_c(spec).items()})
    try:
        from protocol.gen.emit_docs import emit_docs
    except ImportError:  # pragma: no cover
        pass
    else:
        files["protocol/README.md"] = emit_docs(spec)
    return files
