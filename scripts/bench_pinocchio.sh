#!/usr/bin/env bash
# rbd against Pinocchio's C++ on Talos (reduced, nv 38), side by side, on one machine: compiles
# benches/pinocchio/rbd_bench.cpp with g++ -O3 -DNDEBUG against the headers and libraries the `pin`
# wheel ships (installed by scripts/test.sh into target/pyenv), runs it, then runs rbd's criterion
# bench (benches/benches/rbd.rs) on the same URDF and state. Not run by CI (timings are not tests).
set -euo pipefail
cd "$(dirname "$0")/.."
venv=${PYENV:-target/pyenv}
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
# Pinocchio's wheel has its headers and libraries; Eigen and urdfdom headers come from cmeel-eigen and cmeel-urdfdom-headers.
"$venv/bin/pip" install --quiet --disable-pip-version-check "pin==4.1.0" "example-robot-data==6.0.0" cmeel-eigen cmeel-urdfdom-headers
prefix=$("$venv/bin/python" -c 'import cmeel, os; print(os.path.join(os.path.dirname(cmeel.__file__), "..", "cmeel.prefix"))')
prefix=$(cd "$prefix" && pwd)
urdf="$prefix/share/example-robot-data/robots/talos_data/robots/talos_reduced.urdf"
mkdir -p target/pinocchio-bench
g++ -O3 -DNDEBUG -std=c++17 benches/pinocchio/rbd_bench.cpp -o target/pinocchio-bench/rbd_bench \
  -I"$prefix/include" -I"$prefix/include/eigen3" -I"$prefix/include/urdfdom" -I"$prefix/include/urdfdom_headers" -L"$prefix/lib" -Wl,-rpath,"$prefix/lib" \
  -lpinocchio_default -lpinocchio_parsers -lurdfdom_model -lboost_filesystem -lboost_serialization \
  -lconsole_bridge -ltinyxml2 -DPINOCCHIO_WITH_URDFDOM -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -DBOOST_FUSION_INVOKE_MAX_ARITY=12 -DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3
target/pinocchio-bench/rbd_bench "$urdf" left_sole_link
STANCEKIT_TALOS_URDF="$urdf" cargo bench -p benches --bench rbd -- talos "$@"
