#!/usr/bin/env bash
# Creates .venv beside the repository and installs wakeml (editable) with its dev tools.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-$(command -v python3.11 || command -v python3)}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
.venv/bin/python -m pip install --quiet --upgrade pip
.venv/bin/python -m pip install --quiet -e ".[dev]"
.venv/bin/python -c "import wakeml, torch; print(f'wakeml {wakeml.__version__} ready (torch {torch.__version__})')"
