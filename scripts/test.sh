#!/usr/bin/env bash
# Every test of the project, on a fresh machine: installs the independent Python references
# (Pinocchio and example-robot-data from PyPI) into target/pyenv, regenerates the Pinocchio
# reference values (the project's humanoid and Talos) into target/pinocchio, then runs every
# Rust test against them.
set -euo pipefail
cd "$(dirname "$0")/.."

python=${PYTHON:-python3}
venv=target/pyenv
if [ ! -x "$venv/bin/python" ]; then
  "$python" -m venv "$venv"
fi
"$venv/bin/pip" install --quiet --disable-pip-version-check "pin==4.1.0" "example-robot-data==6.0.0" numpy
"$venv/bin/python" tests/pinocchio/reference.py target/pinocchio --samples 25

STANCEKIT_PINOCCHIO_DIR="$PWD/target/pinocchio" cargo test --workspace
