#!/usr/bin/env bash
# Time to the first grasp (issue 9, item 7): stats.first_grasp_s of `fcgrasp grasp` runs, each a
# cold process, counted from the planner's entry (after the input is loaded), at every row of the
# paper's tables (torus and duck, 400 to 2000 points, the paper's parameters = the defaults).
# Two paths: the canonical search (what a run without a time budget takes up to 1500 points;
# stopped here after 1000 grasps, which does not change when the first one is found) and the
# streaming search (what a run takes above 1500 points or with a time budget; here 0.5 s).
# Prints the median of RUNS runs (and their range) per row and path, and the load average.
# Usage: scripts/bench_first_grasp.sh [BINARY] [RUNS]
set -euo pipefail
binary=${1:-build/bin/fcgrasp}
runs=${2:-5}
here=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "$(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), load average $(cut -d' ' -f1-3 /proc/loadavg) at the start"
echo "| shape | points | canonical: first grasp (ms), median (range) | streaming: first grasp (ms), median (range) |"
echo "|---|---|---|---|"
first_ms() {  # first_grasp_s of one run, in ms
  "$binary" grasp "$1" -o "$work/out.json" -q --no-refine --output-grasps 10 "${@:2}"
  python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['stats']['first_grasp_s'] * 1e3)" \
    "$work/out.json"
}
summary() {  # median (min to max) of the numbers on stdin
  sort -g | awk '{a[NR]=$1} END {printf "%.2f (%.2f to %.2f)", a[int((NR+1)/2)], a[1], a[NR]}'
}
for shape in torus duck; do
  for n in 400 800 1200 1600 2000; do
    if [ "$shape" = torus ]; then
      "$binary" sample torus -o "$work/in.pcd" --count "$n" --seed 1 > /dev/null 2>&1
    else
      "$binary" sample "$here/samples/duck.ply" --units mm -o "$work/in.pcd" --count "$n" \
        --seed 1 > /dev/null 2>&1
    fi
    canonical=$(for r in $(seq 1 "$runs"); do first_ms "$work/in.pcd" --max-grasps 1000; done | summary)
    streaming=$(for r in $(seq 1 "$runs"); do first_ms "$work/in.pcd" --time-budget-s 0.5; done | summary)
    echo "| $shape | $n | $canonical | $streaming |"
  done
done
echo "load average $(cut -d' ' -f1-3 /proc/loadavg) at the end"
