#!/usr/bin/env bash
# The project's main job (README "Demo"): builds srl-gym in release mode into .venv and runs the demo
# (the expert solving the tube-installation task on seed 0), writing its outputs under runs/demo.
set -euo pipefail
cd "$(dirname "$0")/.."

PYTHON="${PYTHON:-python3}"
VENV="${VENV:-.venv}"

if [ ! -x "$VENV/bin/python" ]; then
    "$PYTHON" -m venv "$VENV"
fi
VIRTUAL_ENV="$(cd "$VENV" && pwd)"
export VIRTUAL_ENV
export PATH="$VIRTUAL_ENV/bin:$PATH"

"$VIRTUAL_ENV/bin/python" -m pip install -q "maturin>=1.16,<2" "gymnasium>=1.4" numpy matplotlib imageio imageio-ffmpeg
"$VIRTUAL_ENV/bin/maturin" develop --release
srl-gym demo --seed 0 --out runs/demo "$@"
