#!/usr/bin/env bash
# The Python package's tests, in two steps that CTest runs as a fixture:
#   python_test.sh install PYTHON SOURCE_DIR WORK_DIR
#     pip installs the repository into a venv in WORK_DIR (made with --system-site-packages, so
#     Debian's numpy, mpi4py and pytest are seen). Exits 77 (skipped) when pip cannot reach the
#     package index for the build requirements.
#   python_test.sh run SOURCE_DIR WORK_DIR P TESTS MPIRUN...
#     runs pytest on P ranks over TESTS (paths relative to SOURCE_DIR) with that venv's Python.
# One install serves every run: each install costs minutes, a run seconds.
set -uo pipefail
mode=$1
shift
case "$mode" in
  install)
    python=$1 source=$2 work=$3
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
    ;;
  run)
    source=$1 work=$2 ranks=$3 tests=$4
    shift 4
    python="$work/venv/bin/python"
    [ -x "$python" ] || { echo "no venv in $work: the install step did not run"; exit 1; }
    # Run from outside the source tree, so that `import sortlast` is the installed package.
    cd "$work" && exec "$@" -n "$ranks" "$python" -m pytest -p no:cacheprovider --color=no -q "$source/$tests"
    ;;
  *)
    echo "usage: python_test.sh install PYTHON SOURCE_DIR WORK_DIR | run SOURCE_DIR WORK_DIR P TESTS MPIRUN..." >&2
    exit 2
    ;;
esac
