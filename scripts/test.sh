#!/usr/bin/env bash
# The project's test command (README "Tests"; .ci/run runs exactly this).
#
# On a machine with a Rust toolchain and Python >= 3.10 with pip: creates .venv if missing, installs
# maturin and the test dependencies, builds and installs srl-gym in release mode, then runs the Rust
# checks (fmt, clippy, tests) and the Python checks (ruff, pytest). Set PYTHON to pick the interpreter
# that creates the venv, VENV to use another venv directory.
set -euo pipefail
cd "$(dirname "$0")/.."

PYTHON="${PYTHON:-python3}"
VENV="${VENV:-.venv}"

step() { printf '\n==> %s\n' "$*"; }

if [ ! -x "$VENV/bin/python" ]; then
    step "creating $VENV with $PYTHON"
    "$PYTHON" -m venv "$VENV"
fi
VIRTUAL_ENV="$(cd "$VENV" && pwd)"
export VIRTUAL_ENV
export PATH="$VIRTUAL_ENV/bin:$PATH"
PY="$VIRTUAL_ENV/bin/python"

step "installing build and test dependencies"
# Only PyPI is used (stable-baselines3 pulls in PyTorch from there).
# Keep in sync with [project.optional-dependencies] test in pyproject.toml.
"$PY" -m pip install -q "maturin>=1.16,<2" "numpy" "gymnasium>=1.4" "stable-baselines3>=2.9" \
    "mujoco" "pytest" "ruff" "matplotlib" "imageio" "imageio-ffmpeg" "minari[hdf5]>=0.5"

step "building and installing srl-gym (release)"
"$VIRTUAL_ENV/bin/maturin" develop --release

step "cargo fmt --check"
cargo fmt --all --check

step "cargo clippy"
cargo clippy --workspace --all-targets -- -D warnings

step "cargo test"
cargo test --release --workspace

step "ruff"
"$VIRTUAL_ENV/bin/ruff" check py tests benchmarks

step "pytest"
"$PY" -m pytest -q tests

step "all checks passed"
