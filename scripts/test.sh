#!/usr/bin/env bash
# Every test of the project, on a fresh machine: installs the independent Python references
# (Pinocchio, example-robot-data, the official mcap reader, jsonschema; from PyPI) into
# target/pyenv, regenerates the Pinocchio reference values (the project's humanoid and Talos) into
# target/pinocchio, runs every Rust test against them, then validates the stance libraries of the
# shipped motions with the mcap reader (CRCs, indexes) and every message against its JSON Schema.
set -euo pipefail
cd "$(dirname "$0")/.."

python=${PYTHON:-python3}
venv=target/pyenv
if [ ! -x "$venv/bin/python" ]; then
  "$python" -m venv "$venv"
fi
"$venv/bin/pip" install --quiet --disable-pip-version-check \
  "pin==4.1.0" "example-robot-data==6.0.0" numpy "mcap>=1.2" "jsonschema>=4"
"$venv/bin/python" tests/pinocchio/reference.py target/pinocchio --samples 25

STANCEKIT_PINOCCHIO_DIR="$PWD/target/pinocchio" cargo test --workspace

mkdir -p target/libraries
for motion in assets/motions/*.toml; do
  cargo run --quiet -p stancekit-cli -- precompute "$motion" --quiet -o "target/libraries/$(basename "$motion" .toml).mcap"
done
"$venv/bin/python" tests/python/validate_library.py target/libraries/*.mcap
