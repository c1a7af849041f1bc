# Shared by the scripts in this folder: installing Debian packages only when missing, building,
# and the mpirun command line for this machine. Source it; do not run it.

SORTLAST_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
SORTLAST_BUILD="${SORTLAST_BUILD:-$SORTLAST_ROOT/build}"

# What building and testing need, all from Debian.
SORTLAST_BUILD_PACKAGES=(cmake ninja-build g++ pkg-config libopenmpi-dev openmpi-bin libpng-dev zlib1g-dev libhwy-dev
  libcli11-dev nlohmann-json3-dev libfmt-dev libgtest-dev libgmock-dev libbenchmark-dev python3-numpy
  python3-dev python3-venv python3-pip python3-mpi4py python3-pytest)

# What scripts/fuzz needs on top: clang with libFuzzer and the sanitizer runtimes, and
# llvm-symbolizer for readable stack traces.
SORTLAST_FUZZ_PACKAGES=(clang-14 libclang-rt-14-dev llvm-14)

# Installs the named Debian packages that are not installed yet (as root, or through sudo).
need_packages() {
  local missing=()
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  local sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  echo "installing: ${missing[*]}"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

# Configures (once) and builds the tree in $SORTLAST_BUILD; extra arguments go to CMake.
build_sortlast() {
  cmake -S "$SORTLAST_ROOT" -B "$SORTLAST_BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
  cmake --build "$SORTLAST_BUILD"
}

# mpirun as this machine needs it: oversubscribed (more ranks than cores), as root when root.
mpirun_cmd() {
  local cmd=(mpirun --oversubscribe)
  [ "$(id -u)" -eq 0 ] && cmd+=(--allow-run-as-root)
  echo "${cmd[@]}"
}
