#!/usr/bin/env bash
# The demo: sample the duck (the paper's second object), search, verify, rank.
set -euo pipefail
build=${1:-build}
out=out/demo
mkdir -p "$out"
"$build/bin/fcgrasp" sample samples/duck.ply --units mm --count 1200 --seed 1 -o "$out/duck_points.pcd"
"$build/bin/fcgrasp" grasp "$out/duck_points.pcd" -o "$out/grasps.json" --output-grasps 100
"$build/bin/fcgrasp" verify "$out/grasps.json"
echo "demo: points in $out/duck_points.pcd, ranked grasps in $out/grasps.json"
