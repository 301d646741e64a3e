#!/usr/bin/env bash
# The project's test command (README "The two commands"; .ci/run runs exactly this).
#
# On a machine with a Rust toolchain and Python >= 3.10 with pip: creates .venv if missing, installs
# maturin and the test dependencies, runs the static checks first (cargo fmt, ruff format and ruff check
# over every Python folder, clippy, rustdoc with warnings as errors), builds the srl-gym wheel once
# (release) and installs it, checks the native module's type stubs against it (mypy stubtest), then runs
# the tests (cargo test, pytest). The Python suite runs twice: in .venv on the newest Gymnasium, and in a
# second venv (LOW_VENV) on the lowest supported Gymnasium with ray[rllib] (which pins it), so that the
# RLlib test runs there. The second venv reuses the first one's packages behind its own (a .pth file)
# instead of installing PyTorch again. Set PYTHON to pick the interpreter that creates the venvs,
# VENV / LOW_VENV to use other venv directories.
set -euo pipefail
cd "$(dirname "$0")/.."

PYTHON="${PYTHON:-python3}"
VENV="${VENV:-.venv}"
LOW_VENV="${LOW_VENV:-target/venv-gymnasium-low}"
# The lowest supported Gymnasium (pyproject.toml), the version ray[rllib] pins.
LOW_GYMNASIUM="1.2.2"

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
# pin (Pinocchio) is the second dynamics oracle of tests/test_gen3_mujoco.py; mypy provides stubtest;
# cloudpickle, torchrl, skrl and minari are the clients tested by tests/test_client_*.py.
"$PY" -m pip install -q "maturin>=1.16,<2" "numpy" "gymnasium>=1.4" "stable-baselines3>=2.9" \
    "mujoco" "pytest" "ruff" "matplotlib" "imageio" "imageio-ffmpeg" "mypy>=1.11" "pin>=3" \
    "cloudpickle" "torchrl" "skrl" "minari[create,hdf5]>=0.5"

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

step "building the srl-gym wheel (release) and installing it"
rm -rf target/wheels-ci
"$VIRTUAL_ENV/bin/maturin" build --release --out target/wheels-ci
WHEEL="$(ls target/wheels-ci/srl_gym-*.whl)"
"$PY" -m pip install -q --force-reinstall --no-deps "$WHEEL"

step "stubtest: py/srl_gym/_core.pyi against the built srl_gym._core"
MYPY_CACHE_DIR=target/mypy-cache "$PY" -m mypy.stubtest srl_gym._core

step "second venv $LOW_VENV: gymnasium $LOW_GYMNASIUM and ray[rllib], the same wheel"
if [ ! -x "$LOW_VENV/bin/python" ]; then
    "$PY" -m venv "$LOW_VENV"
fi
LOW_PY="$LOW_VENV/bin/python"
site_dir() { "$1" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])'; }
# Behind its own packages, the second venv sees the first one's (PyTorch, SB3, MuJoCo: gigabytes).
printf 'import site; site.addsitedir(%s)\n' "'$(site_dir "$PY")'" >"$(site_dir "$LOW_PY")/zz_srl_gym_main_venv.pth"
"$LOW_PY" -m pip install -q "gymnasium==$LOW_GYMNASIUM" "ray[rllib]"
"$LOW_PY" -m pip install -q --force-reinstall --no-deps "$WHEEL"
"$LOW_PY" -c "import gymnasium, ray; assert gymnasium.__version__ == '$LOW_GYMNASIUM', gymnasium.__version__"

step "cargo test"
cargo test --release --workspace

step "pytest (newest gymnasium)"
"$PY" -m pytest -q tests

step "pytest (gymnasium $LOW_GYMNASIUM, ray[rllib])"
# The arm model and planner tests do not touch Gymnasium, and the baseline training smoke tests exercise
# our scripts on top of SB3 (whose Gymnasium use test_sb3.py and the client tests cover here): once is enough.
"$LOW_PY" -m pytest -q -p no:cacheprovider tests \
    --ignore=tests/test_gen3.py --ignore=tests/test_gen3_mujoco.py --ignore=tests/test_planning.py \
    --ignore=tests/test_baselines.py

step "all checks passed"
