#!/usr/bin/env bash
# ffp against float cddlib's lift-and-project on the reference cases, one
# run (scripts/cdd_side_by_side.py): makes .venv-cdd with pycddlib from
# PyPI (2.1.8.post1 builds its bundled cddlib; later versions need the
# system's) and the release binary, then prints a Markdown table.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ ! -x .venv-cdd/bin/python ]; then
    python3 -m venv .venv-cdd
    .venv-cdd/bin/pip install -q "pycddlib==2.1.8.post1"
fi
cargo build --release -q -p ffp-cli
exec .venv-cdd/bin/python scripts/cdd_side_by_side.py "$@"
