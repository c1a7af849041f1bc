# Shared by the scripts in this folder: installing Debian packages only when missing, building,
# and the mpirun command line for this machine. Source it; do not run it.

SORTLAST_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
SORTLAST_BUILD="${SORTLAST_BUILD:-$SORTLAST_ROOT/build}"

# What building the sortlast command needs (scripts/demo), all from Debian: Google Highway for the
# SIMD ray caster, Boost.Beast and libjpeg-turbo for the viewer, FreeType and DejaVu Sans for the
# legend's text, pugixml and liblz4 for .vti files.
SORTLAST_RUN_PACKAGES=(cmake ninja-build g++ pkg-config libopenmpi-dev openmpi-bin libpng-dev zlib1g-dev
  libhwy-dev libcli11-dev nlohmann-json3-dev libfmt-dev libboost-dev libturbojpeg0-dev
  libfreetype-dev fonts-dejavu-core libpugixml-dev liblz4-dev)
# HDF5 volumes, read collectively through MPI-IO: Debian's HDF5 built for Open MPI.
SORTLAST_RUN_PACKAGES+=(libhdf5-openmpi-dev)
# What building and running every test needs on top (scripts/test): GoogleTest, Google Benchmark,
# Python with NumPy, mpi4py and pytest for the command-line and Python tests, ccache for the
# objects the release, asan and embed builds share, and Chromium with its driver and Selenium for
# the viewer's test in a real browser; and ParaView, whose IceT headers (paraview-dev) sortlast's
# IceT libraries are built against (src/icet/) and whose pvbatch tests them (tests/icet/: under
# Xvfb, with Mesa's software OpenGL, the screenshots read with Pillow).
SORTLAST_BUILD_PACKAGES=("${SORTLAST_RUN_PACKAGES[@]}" libgtest-dev libgmock-dev libbenchmark-dev
  python3-numpy python3-dev python3-venv python3-pip python3-mpi4py python3-pytest ccache
  chromium chromium-driver python3-selenium
  paraview python3-paraview paraview-dev xvfb libgl1-mesa-dri python3-pil)
# h5py (its serial build satisfies `import h5py`) writes the HDF5 files of the HDF5 tests.
SORTLAST_BUILD_PACKAGES+=(python3-h5py-serial)

# What scripts/fuzz needs on top: clang with libFuzzer and the sanitizer runtimes, clang's OpenMP
# runtime (find_package(OpenMP) under clang finds libomp, not GCC's libgomp), and llvm-symbolizer
# for readable stack traces.
SORTLAST_FUZZ_PACKAGES=(clang-14 libclang-rt-14-dev libomp-14-dev llvm-14)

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

# Configures the release tree in $SORTLAST_BUILD with the given CMake arguments, compiling through
# ccache when it is installed.
configure_sortlast() {
  local launcher=()
  command -v ccache >/dev/null && launcher=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  cmake -S "$SORTLAST_ROOT" -B "$SORTLAST_BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release "${launcher[@]}" "$@" >/dev/null
}

# Configures the release tree (configure_sortlast) and builds it:
#   build_sortlast [--target T] [-DVAR=VALUE ...]
# --target builds only T (and what it needs); without it, everything.
build_sortlast() {
  local targets=() defines=()
  while [ $# -gt 0 ]; do
    case "$1" in
      --target) targets+=(--target "$2"); shift 2 ;;
      *) defines+=("$1"); shift ;;
    esac
  done
  configure_sortlast "${defines[@]}"
  cmake --build "$SORTLAST_BUILD" "${targets[@]}"
}

# mpirun as this machine needs it: oversubscribed (more ranks than cores), as root when root.
mpirun_cmd() {
  local cmd=(mpirun --oversubscribe)
  [ "$(id -u)" -eq 0 ] && cmd+=(--allow-run-as-root)
  echo "${cmd[@]}"
}
