#!/usr/bin/env bash
# stancekit's controller step against TSID's, on Talos, in one Python process
# (benches/tsid/compare.py). TSID 1.10.0 from PyPI needs pin 4.0.0 beside it (ABI) and
# OMP_NUM_THREADS=1; the wheel is built from this tree (release) into target/tsidenv. Not run by CI
# (timings are not tests).
set -euo pipefail
cd "$(dirname "$0")/.."
venv=${TSIDENV:-target/tsidenv}
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
# libtsid has no wheel on this index: pip builds it from its sdist (C++, 10-20 min on 2 cores),
# without its tests, and against pin 4.0.0 (the constraint reaches pip's isolated build
# environment too: built against a newer libpinocchio or Boost, libtsid aborts in RobotWrapper).
constraints=$(mktemp)
printf 'pin==4.0.0\nlibpinocchio==4.0.0\ncmeel-boost==1.90.0\n' > "$constraints"
PIP_CONSTRAINT="$constraints" CMEEL_RUN_TESTS=OFF CMEEL_CMAKE_ARGS="-DBUILD_TESTING=OFF" CMAKE_ARGS="-DBUILD_TESTING=OFF" \
  "$venv/bin/pip" install --quiet --disable-pip-version-check "pin==4.0.0" "tsid==1.10.0" "example-robot-data==6.0.0" numpy
"$venv/bin/pip" install --quiet --disable-pip-version-check --no-deps --force-reinstall .
OMP_NUM_THREADS=1 "$venv/bin/python" benches/tsid/compare.py "$@"
