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
# libtsid has no wheel on this index: pip builds it from its sdist (C++, about 20 min on 2 cores),
# without its tests.
CMEEL_RUN_TESTS=OFF CMEEL_CMAKE_ARGS="-DBUILD_TESTING=OFF" CMAKE_ARGS="-DBUILD_TESTING=OFF" \
  "$venv/bin/pip" install --quiet --disable-pip-version-check "pin==4.0.0" "tsid==1.10.0" "example-robot-data==6.0.0" numpy
"$venv/bin/pip" install --quiet --disable-pip-version-check --no-deps --force-reinstall .
OMP_NUM_THREADS=1 "$venv/bin/python" benches/tsid/compare.py "$@"
