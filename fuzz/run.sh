#!/usr/bin/env bash
# Runs every fuzz target of BUILD for SECONDS each: bash fuzz/run.sh BUILD SECONDS.
# Seeds come from tests/bad_inputs and samples; the growing corpora stay in BUILD/corpus/, and
# crashing inputs go to BUILD/crashes/ (keep them as regression cases in tests/bad_inputs/).
set -euo pipefail
build=${1:?usage: fuzz/run.sh BUILD SECONDS}
seconds=${2:-60}
root=$(cd "$(dirname "$0")/.." && pwd)
corpus=$root/tests/bad_inputs

seed() {  # seed TARGET FILE...: copies the seed files into BUILD/corpus/TARGET
  local dir=$build/corpus/$1
  shift
  mkdir -p "$dir"
  for f in "$@"; do [ -f "$f" ] && cp "$f" "$dir/seed_$(basename "$f")"; done
  return 0
}
seed fuzz_pcd "$corpus"/*.pcd
seed fuzz_depth "$corpus"/*.png "$corpus"/intrinsics_*.yaml "$root"/samples/duck_depth_views/intrinsics.json \
  "$root"/samples/duck_depth_views/depth_00.png
seed fuzz_config "$corpus"/*.yaml "$root"/samples/*.yaml

mkdir -p "$build/crashes"
status=0
for target in fuzz_pcd fuzz_depth fuzz_config; do
  echo "fuzz: $target for $seconds s" >&2
  # A depth seed PNG is ~100 kB; PCD and YAML inputs stay small.
  max_len=16384
  [ "$target" = fuzz_depth ] && max_len=262144
  if ! "$build/bin/$target" "$build/corpus/$target" -max_total_time="$seconds" \
      -max_len="$max_len" -timeout=20 -rss_limit_mb=4096 -print_final_stats=1 \
      -artifact_prefix="$build/crashes/$target-" >"$build/$target.log" 2>&1; then
    echo "fuzz: $target failed; see $build/$target.log and $build/crashes/" >&2
    tail -40 "$build/$target.log" >&2
    status=1
  fi
  grep -E "^stat::number_of_executed_units|^#[0-9]+.*DONE" "$build/$target.log" >&2 || true
done
exit $status
