#!/usr/bin/env bash
# Throughput of `fcgrasp batch` (issue 13): items per minute at --jobs 1 and --jobs 2 over a
# manifest of small items (400-point tori with the paper's search, as samples/torus.yaml but
# 400 points, one seed per item), the median of RUNS fresh runs each (no item skipped).
# Usage: scripts/bench_batch.sh [BINARY] [ITEMS] [RUNS]
set -euo pipefail
binary=${1:-build/bin/fcgrasp}
items=${2:-24}
runs=${3:-3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for k in $(seq 1 "$items"); do
  cat > "$work/torus_$k.yaml" <<YAML
source: { type: torus, major_radius: 0.1, minor_radius: 0.05, count: 400, seed: $k }
grasp: { half_angle_deg: 10, depth: 4, subdivision: 10, samples_per_cell: 8, output_grasps: 100 }
YAML
done
echo "torus_*.yaml" > "$work/manifest.txt"
echo "$(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), load average $(cut -d' ' -f1 /proc/loadavg) at the start"
for jobs in 1 2; do
  rates=()
  for r in $(seq 1 "$runs"); do
    rm -rf "$work/out"
    start=$(date +%s.%N)
    "$binary" batch "$work/manifest.txt" -o "$work/out" --jobs "$jobs" -q
    end=$(date +%s.%N)
    rates+=("$(echo "$items * 60 / ($end - $start)" | bc -l)")
  done
  median=$(printf '%s\n' "${rates[@]}" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}')
  printf -- "--jobs %d: %s items/min (median of %d runs: %s)\n" "$jobs" \
    "$(printf '%.1f' "$median")" "$runs" "$(printf '%.1f ' "${rates[@]}")"
done
