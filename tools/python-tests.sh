#!/usr/bin/env bash
# The Python package's checks: creates a virtual environment (DETUMBLE_PY_VENV, default
# target/python-venv; created if missing), installs maturin, numpy, pytest, pandas and
# Pinocchio (pin==4.1.0) and dask[distributed] (the sweep tests' LocalCluster) from PyPI, builds and installs the package with
# `pip install ./crates/detumble-py` (maturin, release), builds the CLI (release, for the
# CLI-vs-Python comparison), then runs the pytest suite and both examples.
# Usage: bash tools/python-tests.sh [pytest args...]
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=${DETUMBLE_PY_VENV:-target/python-venv}
if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV"
fi
PY="$VENV/bin/python"
"$PY" -m pip install --quiet --upgrade pip
"$PY" -m pip install --quiet "maturin>=1.16,<2" numpy pytest pandas "pin==4.1.0" "dask[distributed]"
echo "-- pip install ./crates/detumble-py (maturin, release build)"
"$PY" -m pip install --quiet --force-reinstall --no-deps ./crates/detumble-py
echo "-- cargo build --release -p detumble-cli"
cargo build --release --quiet -p detumble-cli
echo "-- pytest crates/detumble-py/tests"
DETUMBLE_CLI="$PWD/target/release/detumble" "$PY" -m pytest -q crates/detumble-py/tests "$@"
echo "-- examples/python"
"$PY" examples/python/quickstart.py
"$PY" examples/python/custom_controller.py
