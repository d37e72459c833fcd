#!/usr/bin/env bash
# Install what `make test` needs on a fresh Debian machine: apt packages (only when missing)
# and the Python venv at .venv with the host package editable plus dev tools.
set -euo pipefail
cd "$(dirname "$0")/.."

# The Debian packages come from the one tool table, tools/tools.txt (column 2). awk, not Python:
# on a fresh machine python3 itself may be one of the missing packages.
mapfile -t APT_PACKAGES < <(awk '!/^[[:space:]]*(#|$)/ && !seen[$2]++ { print $2 }' tools/tools.txt)
if ((${#APT_PACKAGES[@]} == 0)); then
  echo "install-deps: error: tools/tools.txt lists no packages" >&2
  exit 1
fi
missing=()
for pkg in "${APT_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
if ((${#missing[@]})); then
  echo "install-deps: apt-get install ${missing[*]}"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  echo "install-deps: creating .venv"
  "$PY" -m venv .venv
fi
stamp=.venv/.deps-stamp
want=$(cat pyproject.toml requirements-lock.txt | sha256sum | cut -d' ' -f1)
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
  echo "install-deps: pip install -e .[dev] (pinned by requirements-lock.txt)"
  .venv/bin/python -m pip install -q --upgrade pip
  .venv/bin/python -m pip install -q -c requirements-lock.txt -e ".[dev]"
  echo "$want" > "$stamp"
fi
# Up to date now, also when only tools/tools.txt changed: make compares the stamp's time.
touch "$stamp"
