#!/usr/bin/env bash
# `sortlast render` on bad input, under mpirun: every case must end (no hang) with a non-zero
# exit and exactly one "sortlast: error:" line naming the problem; a good case must write a PNG.
# Usage: render_cli_test.sh RANKS MPIRUN... -- SORTLAST
set -uo pipefail

ranks=$1
shift
mpirun=()
while [[ $1 != -- ]]; do mpirun+=("$1"); shift; done
shift
sortlast=$1

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp" || exit 1  # nothing lands in the caller's folder
failures=0 passes=0

header() {  # type, extra lines
  printf 'NRRD0004\ntype: %s\ndimension: 3\nsizes: 8 8 8\nencoding: raw\nendian: little\n%s\n' "$1" "${2:-}"
}
header short > "$tmp/truncated.nrrd"
head -c 1000 /dev/zero >> "$tmp/truncated.nrrd"
header uchar > "$tmp/mismatch.nrrd"
head -c 1024 /dev/zero >> "$tmp/mismatch.nrrd"
header complex > "$tmp/type.nrrd"
head -c 512 /dev/zero >> "$tmp/type.nrrd"
echo '{"opacity": [[0, 2]]}' > "$tmp/bad.json"
# gzip data cut short: rank 0 finds it while the other ranks wait for their slabs.
{ printf 'NRRD0004\ntype: short\ndimension: 3\nsizes: 8 8 8\nencoding: gzip\nendian: little\n\n';
  head -c 1024 /dev/urandom | gzip -c | head -c 500; } > "$tmp/cut-gzip.nrrd"
# 8x8x8 float32: zeros and ones, one NaN and one +infinity (little-endian bit patterns).
{ head -c 1000 /dev/zero; printf '\x00\x00\xc0\x7f'; head -c 500 /dev/zero; printf '\x00\x00\x80\x7f';
  for _ in $(seq 135); do printf '\x00\x00\x80\x3f'; done; } > "$tmp/nonfinite.raw"

# expect_error NAME TEXT ARGS...: a non-zero exit and one error line containing TEXT.
expect_error() {
  local name=$1 text=$2
  shift 2
  timeout 120 "${mpirun[@]}" -n "$ranks" "$sortlast" render --quiet --size 16 "$@" \
    > "$tmp/out" 2> "$tmp/err"
  local rc=$?
  local lines
  lines=$(grep -c "sortlast: error:" "$tmp/err")
  if [[ $rc -eq 124 ]]; then
    echo "FAIL $name: timed out (hang)"; failures=$((failures + 1))
  elif [[ $rc -eq 0 ]]; then
    echo "FAIL $name: exit 0"; failures=$((failures + 1))
  elif [[ $lines -ne 1 ]] || ! grep "sortlast: error:" "$tmp/err" | grep -qF -- "$text"; then
    echo "FAIL $name: expected one error line with \"$text\", got:"; cat "$tmp/err"; failures=$((failures + 1))
  else
    echo "ok   $name: $(grep "sortlast: error:" "$tmp/err")"; passes=$((passes + 1))
  fi
}

expect_error missing-file "no such file" --volume "$tmp/none.nrrd"
expect_error truncated "truncated" --volume "$tmp/truncated.nrrd"
expect_error cut-gzip "truncated compressed data" --volume "$tmp/cut-gzip.nrrd"
expect_error dims-mismatch "do not match" --volume "$tmp/mismatch.nrrd"
expect_error unknown-type "complex" --volume "$tmp/type.nrrd"
expect_error unknown-preset "unknown preset" --volume cube:16 --transfer no-such-preset
expect_error bad-transfer "outside [0, 1]" --volume cube:16 --transfer "$tmp/bad.json"
expect_error named-missing "scripts/get-data" --volume ct-head --data-dir "$tmp/empty"
expect_error raw-type "unknown voxel type" --volume "$tmp/mismatch.nrrd" --raw-dims 8 --raw-type complex64
expect_error bad-method "method" --volume cube:16 --method nonsense
expect_error strict "1 NaN and 1 infinite voxels" --volume "$tmp/nonfinite.raw" --raw-dims 8 --raw-type float32 --strict
expect_error out-folder "does not exist" --volume cube:16 --out "$tmp/no/such/folder.png"
expect_error frames-zero "--frames must be in 1..1000000, not 0" --volume cube:16 --frames 0
expect_error orbit-nan "--orbit must be a finite number" --volume cube:16 --frames 3 --orbit nan
expect_error out-pattern "exactly one integer conversion" --volume cube:16 --frames 3 --out "$tmp/f_%d_%d.png"
# (--threads 0 is the rank's share of its node, as in every front end: not an error.)
expect_error threads-negative "--threads must be in 0..1024 (0: the rank's share of its node), not -3" --volume cube:16 --threads -3
expect_error threads-absurd "--threads must be in 0..1024 (0: the rank's share of its node), not 100000" --volume cube:16 --threads 100000

if timeout 120 "${mpirun[@]}" -n "$ranks" "$sortlast" render --quiet --volume cube:24 --transfer cube --size 32 --threads 2 \
     --out "$tmp/good.png" --stats "$tmp/good.json" 2> "$tmp/err" && [[ -s $tmp/good.png ]] &&
   grep -q '"t_render"' "$tmp/good.json" && grep -q '"nonblank_fraction"' "$tmp/good.json" &&
   grep -q '"threads": 2' "$tmp/good.json" && grep -q '"brick_bytes_per_voxel"' "$tmp/good.json" &&
   python3 - "$tmp/good.json" <<'PY'; then
# t_read (the brick's voxels) is a part of t_partition (the whole phase), on every rank.
import json, sys
s = json.load(open(sys.argv[1]))
assert 0 < s["t_read"] <= s["t_partition"], (s["t_read"], s["t_partition"])
for r in s["per_rank"]:
    assert 0 < r["t_read"] <= r["t_partition"], r
# The default ray caster, its lanes counted per rank, and the balance of the render between ranks.
assert s["renderer"] == "simd", s["renderer"]
assert all(sub["lanes"] >= sub["samples"] for sub in s["subimages"]), s["subimages"]
slowest = max(sub["t_render"] for sub in s["subimages"])
mean = sum(sub["t_render"] for sub in s["subimages"]) / len(s["subimages"])
assert abs(s["render_slowest_over_mean"] - slowest / mean) < 1e-9, s["render_slowest_over_mean"]
PY
  echo "ok   good-render"; passes=$((passes + 1))
else
  echo "FAIL good-render:"; cat "$tmp/err"; failures=$((failures + 1))
fi

# Without --strict the non-finite voxels are counted, reported and rendered transparent.
if timeout 120 "${mpirun[@]}" -n "$ranks" "$sortlast" render --volume "$tmp/nonfinite.raw" --raw-dims 8 \
     --raw-type float32 --size 16 --transfer cube --out "$tmp/nf.png" --stats "$tmp/nf.json" > "$tmp/out" 2> "$tmp/err" &&
   grep -qF "1 NaN and 1 infinite voxels (rendered transparent)" "$tmp/out" &&
   grep -q '"nan_voxels": 1' "$tmp/nf.json" && grep -q '"infinite_voxels": 1' "$tmp/nf.json" &&
   [[ $(grep -c '"peak_rss_bytes"' "$tmp/nf.json") -ge "$ranks" ]] && grep -q '"brick_voxels"' "$tmp/nf.json" &&
   grep -q "memory: peak RSS" "$tmp/out"; then
  echo "ok   non-finite-counted"; passes=$((passes + 1))
else
  echo "FAIL non-finite-counted:"; cat "$tmp/out" "$tmp/err"; failures=$((failures + 1))
fi

# A uint8 file is kept as uint8: one byte a voxel, said on the progress line and in the statistics;
# the render line counts one thread in the singular.
head -c 4096 /dev/urandom > "$tmp/u8.raw"
if timeout 120 "${mpirun[@]}" -n "$ranks" "$sortlast" render --volume "$tmp/u8.raw" --raw-dims 16 --raw-type uint8 \
     --size 16 --transfer cube --threads 1 --out "$tmp/u8.png" --stats "$tmp/u8.json" > "$tmp/out" 2> "$tmp/err" &&
   grep -qF "kept as uint8 (1 B a voxel)" "$tmp/out" && grep -qF "(slowest rank, 1 thread each)" "$tmp/out" &&
   grep -q '"stored_voxel_type": "uint8"' "$tmp/u8.json" && grep -q '"stored_bytes_per_voxel": 1' "$tmp/u8.json"; then
  echo "ok   compact-voxels"; passes=$((passes + 1))
else
  echo "FAIL compact-voxels:"; cat "$tmp/out" "$tmp/err"; failures=$((failures + 1))
fi

echo "$passes passed, $failures failed"
[[ $failures -eq 0 ]]
