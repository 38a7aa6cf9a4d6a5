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
  "$venv/bin/pip" install --quiet --disable-pip-version-check --no-cache-dir "pin==4.0.0" "tsid==1.10.0" \
  "example-robot-data==6.0.0" numpy cmeel-eigen cmeel-urdfdom-headers
# The PyPI tsid bindings abort against a libtsid built here: build them from source beside it.
"$venv/bin/pip" install --quiet --disable-pip-version-check "cmeel[build]" cmake
PIP_CONSTRAINT="$constraints" CMEEL_RUN_TESTS=OFF "$venv/bin/pip" install --quiet --disable-pip-version-check \
  --no-cache-dir --no-build-isolation --no-deps --no-binary tsid --force-reinstall "tsid==1.10.0"
"$venv/bin/pip" install --quiet --disable-pip-version-check --no-deps --force-reinstall .
# TSID's C++ beside the controller's criterion bench on the same Talos problem.
prefix=$("$venv/bin/python" -c 'import cmeel, os; print(os.path.join(os.path.dirname(cmeel.__file__), "..", "cmeel.prefix"))')
prefix=$(cd "$prefix" && pwd)
urdf="$prefix/share/example-robot-data/robots/talos_data/robots/talos_reduced.urdf"
mkdir -p target/tsid-bench
g++ -O3 -DNDEBUG -std=c++17 benches/tsid/tsid_bench.cpp -o target/tsid-bench/tsid_bench \
  -I"$prefix/include" -I"$prefix/include/pinocchio/deprecated" -I"$prefix/include/eigen3" -I"$prefix/include/urdfdom" \
  -I"$prefix/include/urdfdom_headers" -L"$prefix/lib" -Wl,-rpath,"$prefix/lib" -ltsid -lpinocchio_default \
  -lpinocchio_parsers -leiquadprog -lboost_filesystem -lboost_serialization -DPINOCCHIO_WITH_URDFDOM \
  -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 \
  -DBOOST_FUSION_INVOKE_MAX_ARITY=12 -DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3
OMP_NUM_THREADS=1 target/tsid-bench/tsid_bench "$urdf"
STANCEKIT_TALOS_URDF="$urdf" cargo bench -p benches --bench wbc -- talos
# Both from Python, in one process.
OMP_NUM_THREADS=1 "$venv/bin/python" benches/tsid/compare.py "$@"
