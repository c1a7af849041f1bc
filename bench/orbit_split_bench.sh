#!/bin/bash
# Issue 18's orbits (CT head, ct-skin, 768², 36 frames, PNG files written) with the k-d tree
# cut for the frames' rays (--split views) and across the longest axis (--split longest),
# taking turns over ROUNDS rounds so that the machine's drift falls on both alike: P = 2 with
# one thread a rank (each bound to a core, Open MPI's default), and one rank of two threads
# (--bind-to none). Writes OUT/rR_pP_SPLIT.json and prints the frames per second.
#   bench/orbit_split_bench.sh [OUT=bench/results/orbit_split] [ROUNDS=4] [BUILD=build]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
out=${1:-$root/bench/results/orbit_split}
rounds=${2:-4}
build=${3:-$root/build}
mpirun=(mpirun --oversubscribe)
[ "$(id -u)" = 0 ] && mpirun+=(--allow-run-as-root)
mkdir -p "$out"
frames=$(mktemp -d)
trap 'rm -rf "$frames"' EXIT
echo "load average at the start: $(cut -d' ' -f1-3 /proc/loadavg)"
for round in $(seq 1 "$rounds"); do
  for cfg in "2 1 core" "1 2 none"; do
    read -r ranks threads bind <<<"$cfg"
    for split in views longest; do
      "${mpirun[@]}" --bind-to "$bind" -n "$ranks" "$build/bin/sortlast" render --data-dir "$root/data" \
        --volume ct-head --transfer ct-skin --frames 36 --size 768 --threads "$threads" --split "$split" \
        --out "$frames/f.png" --stats "$out/r${round}_p${ranks}_${split}.json" --quiet
      python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(sys.argv[2], d['frame_summary']['frames_per_second'], d['kd_first_axis'])" \
        "$out/r${round}_p${ranks}_${split}.json" "round $round P=$ranks threads=$threads --split $split: frames/s"
    done
  done
done
echo "load average at the end: $(cut -d' ' -f1-3 /proc/loadavg)"
