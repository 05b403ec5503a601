#!/usr/bin/env bash
# Creates (idempotently) the Python environment with Pinocchio 4.1 used by the cross-check
# and benchmark scripts. DETUMBLE_VENV overrides where it goes. Prints the python path.
set -euo pipefail
VENV=${DETUMBLE_VENV:-$HOME/.cache/detumble-venv}
if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV" >&2
fi
"$VENV/bin/python" -c "import pinocchio, numpy" 2>/dev/null || "$VENV/bin/pip" install --quiet pin==4.1.0 numpy >&2
echo "$VENV/bin/python"
