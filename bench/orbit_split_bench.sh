#!/bin/bash
# The orbits of the rendering benchmarks with the k-d tree cut for the frames' rays (--split views) and across the
# longest axis (--split longest), taking turns over ROUNDS rounds (bench/orbit_ab_bench.sh).
# Writes OUT/rR_pP_SPLIT.json and prints the frames per second.
#   bench/orbit_split_bench.sh [OUT=bench/results/orbit_split] [ROUNDS=4] [BUILD=build]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build=${3:-$root/build}
exec "$root/bench/orbit_ab_bench.sh" "${1:-$root/bench/results/orbit_split}" "${2:-4}" \
  "views=$build/bin/sortlast --split views" "longest=$build/bin/sortlast --split longest"
