#!/bin/bash
# The orbits of the rendering benchmarks (CT head, ct-skin, 768², 36 frames, PNG files written) for two or more
# variants taking turns over ROUNDS rounds, so that the machine's drift falls on all alike:
# P = 2 with one thread a rank (each bound to a core, Open MPI's default), and one rank of two
# threads (--bind-to none). A variant is NAME=BINARY, optionally followed by options for
# `render` in the same word ("views=build/bin/sortlast --split views"). Writes
# OUT/rR_pP_NAME.json and prints the frames per second, their ratio to 1 / median t_render (the goal:
# >= 0.95 at P = 2) and rank 0's output split (bench/orbit_summary.py; OUT is summed up by it too).
#   bench/orbit_ab_bench.sh OUT ROUNDS NAME_A=BINARY_A NAME_B=BINARY_B ...   (volumes from $SORTLAST_DATA, else data/)
# Copy binaries being compared aside first (cp build/bin/sortlast /tmp/sortlast-new), so that a
# rebuild cannot change them mid-run.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
out=$1
rounds=$2
shift 2
mpirun=(mpirun --oversubscribe)
[ "$(id -u)" = 0 ] && mpirun+=(--allow-run-as-root)
mkdir -p "$out"
frames=$(mktemp -d)
trap 'rm -rf "$frames"' EXIT
echo "load average at the start: $(cut -d' ' -f1-3 /proc/loadavg)"
for round in $(seq 1 "$rounds"); do
  for cfg in "2 1 core" "1 2 none"; do
    read -r ranks threads bind <<<"$cfg"
    for build in "$@"; do
      name=${build%%=*}
      read -r -a command <<<"${build#*=}"  # the binary, then its extra options
      "${mpirun[@]}" --bind-to "$bind" -n "$ranks" "${command[0]}" render --data-dir "${SORTLAST_DATA:-$root/data}" \
        --volume ct-head --transfer ct-skin --frames 36 --size 768 --threads "$threads" "${command[@]:1}" \
        --out "$frames/f.png" --stats "$out/r${round}_p${ranks}_${name}.json" --quiet
      python3 "$root/bench/orbit_summary.py" "$out/r${round}_p${ranks}_${name}.json" \
        "round $round P=$ranks threads=$threads $name:"
    done
  done
done
echo "load average at the end: $(cut -d' ' -f1-3 /proc/loadavg)"
python3 "$root/bench/orbit_summary.py" "$out"/r*_p*.json
