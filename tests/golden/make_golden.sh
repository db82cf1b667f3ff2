#!/usr/bin/env bash
# Regenerates tests/golden/*.sha256 and *.manifest.jsonl (the expected outputs of
# tests/e2e/test_golden.cpp) with the given handsynth binary. Run it only when outputs change on purpose, and say so in the commit.
#   tests/golden/make_golden.sh ./build/handsynth
set -euo pipefail
bin=$(realpath "$1")
src=$(cd "$(dirname "$0")/../.." && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
head -n 31 "$src/data/poses.csv" > "$tmp/head.csv"
run() { # name, args
  local name=$1; shift
  local args=${*//@HEAD/$tmp/head.csv}
  args=${args//@DATA/$src/data}
  rm -rf "$tmp/out"
  # shellcheck disable=SC2086
  "$bin" $args --out "$tmp/out" --quiet
  # Every file's hash but the manifest's, which is kept whole: its numbers are compared to a
  # tolerance (tests/e2e/test_golden.cpp); and not dataset.json or run.json, which name the pose
  # file's path, nor the (empty) lock file.
  (cd "$tmp/out" && find . -type f ! -name manifest.jsonl ! -name dataset.json ! -name run.json \
      ! -name .handsynth.lock | sed 's|^\./||' | LC_ALL=C sort |
    xargs sha256sum) > "$src/tests/golden/$name.sha256"
  cp "$tmp/out/manifest.jsonl" "$src/tests/golden/$name.manifest.jsonl"
}
run ply_all generate --backend tbb --poses @DATA/gestures.csv --tess 4 --size 64x48 \
  --camera all --preview --controlnets --geometry-image --mesh ply
run npy_rle generate --backend tbb --poses @HEAD --tess 5 --mesh npy --camera palm,tips \
  --size 48x40 --exr-compression rle --float-normals --chunk 7
run obj_preview generate --backend tbb --poses @HEAD --tess 3 --mesh obj --maps none \
  --preview --size 40x40 --profile paper --chunk 4
