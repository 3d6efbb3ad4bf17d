#!/usr/bin/env bash
# Build and install the Python package into a fresh virtual environment
# (from PyPI only: maturin, numpy, pytest, matplotlib) and run its tests and
# example. Usage: python/test.sh [venv folder]; default a temporary one.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
venv="${1:-$(mktemp -d)/venv}"
python3 -m venv "$venv"
"$venv/bin/pip" install --quiet --upgrade pip
"$venv/bin/pip" install --quiet "$here[test,plot]"
cd "$(mktemp -d)"
"$venv/bin/python" -m pytest -q "$here/tests"
"$venv/bin/python" "$here/examples/nominal_polytope.py" example.png >/dev/null
echo "python: tests and example ok ($venv)"
