#!/usr/bin/env bash
# The project's test command (README "Tests"; .ci/run runs exactly this).
#
# On a machine with a Rust toolchain and Python >= 3.10 with pip: creates .venv if missing, installs
# maturin and the test dependencies, runs the static checks first (cargo fmt, ruff format and ruff check
# over every Python folder, clippy, rustdoc with warnings as errors), then builds and installs srl-gym in
# release mode, checks the native module's type stubs against it (mypy stubtest) and runs the tests
# (cargo test, pytest). Set PYTHON to pick the interpreter that creates the venv, VENV to use another
# venv directory.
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
# pin (Pinocchio) is the second dynamics oracle of tests/test_gen3_mujoco.py; mypy provides stubtest.
"$PY" -m pip install -q "maturin>=1.16,<2" "numpy" "gymnasium>=1.4" "stable-baselines3>=2.9" \
    "mujoco" "pytest" "ruff" "matplotlib" "imageio" "imageio-ffmpeg" "mypy>=1.11" "pin>=3" "minari[hdf5]>=0.5"

PY_DIRS=(py tests benchmarks baselines scripts)

step "cargo fmt --check"
cargo fmt --all --check

step "ruff format --check"
"$VIRTUAL_ENV/bin/ruff" format --check "${PY_DIRS[@]}"

step "ruff check"
"$VIRTUAL_ENV/bin/ruff" check "${PY_DIRS[@]}"

step "cargo clippy"
cargo clippy --workspace --all-targets -- -D warnings

step "cargo doc (warnings, broken links included, are errors)"
RUSTDOCFLAGS="-D warnings" cargo doc --no-deps --workspace

step "building and installing srl-gym (release)"
"$VIRTUAL_ENV/bin/maturin" develop --release

step "stubtest: py/srl_gym/_core.pyi against the built srl_gym._core"
MYPY_CACHE_DIR=target/mypy-cache "$PY" -m mypy.stubtest srl_gym._core

step "cargo test"
cargo test --release --workspace

step "pytest"
"$PY" -m pytest -q tests

step "all checks passed"
