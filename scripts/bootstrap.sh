#!/usr/bin/env bash
# Create .venv (if needed) and install cse1 in it, editable, with the test and course extras.
# Called by the Makefile when pyproject.toml changed or .venv is new.
set -euo pipefail

VENV="${VENV:-.venv}"
PYTHON="${PYTHON:-python3}"

if ! command -v "$PYTHON" >/dev/null 2>&1; then
  echo "cse1: '$PYTHON' not found; install Python >= 3.11 (or run make PYTHON=/path/to/python3.11)" >&2
  exit 1
fi
if ! "$PYTHON" -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else 1)'; then
  echo "cse1: $("$PYTHON" --version 2>&1) is too old; cse1 needs Python >= 3.11 (make PYTHON=...)" >&2
  exit 1
fi
if [ ! -x "$VENV/bin/python" ]; then
  echo "cse1: creating $VENV with $("$PYTHON" --version 2>&1)"
  if ! "$PYTHON" -m venv "$VENV"; then
    echo "cse1: could not create a virtual environment; on Debian/Ubuntu: apt-get install python3-venv" >&2
    exit 1
  fi
fi
echo "cse1: installing cse1 and its dependencies into $VENV (first time takes a few minutes)"
"$VENV/bin/python" -m pip install --quiet --disable-pip-version-check --upgrade pip >/dev/null 2>&1 || true
"$VENV/bin/python" -m pip install --quiet --disable-pip-version-check -e '.[test,course]'
"$VENV/bin/python" -c 'import cse1, mujoco; print(f"cse1 {cse1.__version__} with MuJoCo {mujoco.__version__} ready")'
