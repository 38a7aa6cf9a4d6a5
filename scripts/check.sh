#!/usr/bin/env bash
# The tree's own checks, run by .ci/run before the test command (and by hand before a commit):
# formatting, lints and docs of the Rust workspace, ruff over the Python, committed file sizes,
# and the layering of the crates (../STYLE.md section 1). Each failure names what to run.
set -euo pipefail
cd "$(dirname "$0")/.."

step() { echo "== $*" >&2; }

step "cargo fmt --check"
cargo fmt --all -- --check || { echo "formatting differs: run cargo fmt --all" >&2; exit 1; }

step "cargo clippy (workspace lints of Cargo.toml, warnings are errors)"
cargo clippy --quiet --workspace --all-targets -- -D warnings

step "cargo doc (warnings are errors)"
RUSTDOCFLAGS="-D warnings" cargo doc --quiet --workspace --no-deps

step "ruff (format and check; settings in pyproject.toml)"
python=${PYTHON:-python3}
lintenv=target/lintenv
if [ ! -x "$lintenv/bin/ruff" ]; then
  "$python" -m venv "$lintenv"
  "$lintenv/bin/pip" install --quiet --disable-pip-version-check "ruff==0.17.7"
fi
"$lintenv/bin/ruff" format --check python tests examples scripts benches
"$lintenv/bin/ruff" check python tests examples scripts benches

step "no committed file over 1 MB outside assets/"
big=$(git ls-files -z | grep -zv '^assets/' | xargs -0 -r stat -c '%s %n' -- 2>/dev/null | awk '$1 > 1048576 {print}')
if [ -n "$big" ]; then
  echo "files over 1 MB outside assets/ (commit sources only):" >&2
  echo "$big" >&2
  exit 1
fi

step "layers"
layer() { # crate, forbidden dependencies (regex), message
  if cargo tree -p "$1" -e normal --prefix none | grep -E "^($2) "; then
    echo "layer check failed: $3" >&2
    exit 1
  fi
}
layer stancekit-geom 'clarabel|serde|stancekit-polygon' "geom depends on more than nalgebra"
layer stancekit-morph 'clarabel|stancekit-polygon' "morph depends on polygon or a solver"
layer stancekit-wbc 'stancekit-polygon|clarabel' "wbc depends on polygon or clarabel (it receives morphs as values)"
layer stancekit-sim 'stancekit-wbc|stancekit-polygon|clarabel' "sim depends on the controller or the polygon crate"
layer stancekit-python 'stancekit-cli' "python depends on the cli (shells never depend on each other; plots live in crates/plot)"
