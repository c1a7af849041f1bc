#!/usr/bin/env bash
# The Python package's tests: pip installs the repository into a venv under the build tree (made
# with --system-site-packages, so Debian's numpy, mpi4py and pytest are seen), then runs pytest on
# P ranks. Exits 77 (skipped) when pip cannot reach the package index for the build requirements.
#   python_test.sh PYTHON SOURCE_DIR WORK_DIR P MPIRUN...
# SORTLAST_PYTESTS names the tests to run, relative to SOURCE_DIR (default: all of python/tests).
set -uo pipefail
python=$1 source=$2 work=$3 ranks=$4
shift 4
mkdir -p "$work" && work="$(cd "$work" && pwd)"
venv="$work/venv"
[ -x "$venv/bin/python" ] || "$python" -m venv --system-site-packages "$venv" || exit 1
log="$work/pip.log"
# build-dir keeps the CMake build between runs, so a second install recompiles only what changed.
settings=(--config-settings=build-dir="$work/wheel-build")
if command -v ccache >/dev/null; then
  settings+=(--config-settings=cmake.define.CMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi
if ! "$venv/bin/python" -m pip install --disable-pip-version-check --no-deps "${settings[@]}" "$source" >"$log" 2>&1; then
  if grep -qiE "No matching distribution|Could not find a version|NewConnectionError|Failed to establish|Temporary failure in name resolution|Network is unreachable" "$log"; then
    echo "SKIPPED: pip could not reach the package index for scikit-build-core and pybind11:"
    tail -3 "$log"
    exit 77
  fi
  cat "$log"
  exit 1
fi
echo "installed: $("$venv/bin/python" -c 'import sortlast, os; print(os.path.dirname(sortlast.__file__))')"
# Run from outside the source tree, so that `import sortlast` is the installed package.
cd "$work" && exec "$@" -n "$ranks" "$venv/bin/python" -m pytest -p no:cacheprovider --color=no -q "$source/${SORTLAST_PYTESTS:-python/tests}"
