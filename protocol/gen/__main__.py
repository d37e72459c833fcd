"""`python -m protocol.gen [--check] [--write-vectors]` from the repository root.

Writes every file derived from protocol/spec.yaml. With --check, writes nothing and exits 1
listing the files that differ from what the spec generates (CI runs this).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from protocol.gen.model import SpecError, load_spec
from protocol.gen.outputs import generated_files

ROOT = Path(__file__).resolve().parents[2]


def main() -> int:
    parser = argparse.ArgumentParser(prog="python -m protocol.gen")
    parser.add_argument("--check", action="store_true", help="fail if generated files drift")
    parser.add_argument(
        "--write-vectors",
        action="store_true",
        help="rewrite protocol/vectors from protocol/vector_cases.yaml (a wire change!)",
    )
    parser.add_argument(
        "--history-from-git",
        action="store_true",
        help="rebuild protocol/history.json from every committed spec (protocol/gen/history.py)",
    )
    args = parser.parse_args()
    try:
        spec = load_spec()
    except SpecError as error:
        print(f"protocol/spec.yaml: {error}", file=sys.stderr)
        return 1
    history = None
    if args.history_from_git:
        from protocol.gen.history import history_from_git

        history = history_from_git()
    files = generated_files(spec, history)
    if args.write_vectors:
        from protocol.gen.vectors import vector_files

        files.update(vector_files())
    stale = []
    for relative, text in files.items():
        target = ROOT / relative
        current = target.read_text(encoding="utf-8") if target.exists() else None
        if current != text:
            stale.append(relative)
            if not args.check:
                target.parent.mkdir(parents=True, exist_ok=True)
                target.write_text(text, encoding="utf-8")
    if args.check:
        if stale:
            print("generated files are out of date with protocol/spec.yaml:", file=sys.stderr)
            for relative in stale:
                print(f"  {relative}", file=sys.stderr)
            print("run `make generate` and commit the result", file=sys.stderr)
            return 1
        print(
            f"generated files up to date ({len(files)} files, fingerprint 0x{spec.fingerprint:08X})"
        )
        return 0
    for relative in stale:
        print(f"wrote {relative}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
