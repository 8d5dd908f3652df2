#!/usr/bin/env bash
# The demo: the paper's second object, the duck, through the whole pipeline (mesh sampled by
# area, grasp search, exact verification, hand filters, ranking, pictures), then re-verified.
set -euo pipefail
build=${1:-build}
out=out/demo
"$build/bin/fcgrasp" run samples/duck.yaml -o "$out"
"$build/bin/fcgrasp" verify "$out/grasps.json"
echo "demo: picture     $out/report.png"
echo "demo: grasps      $out/grasps.json (fcgrasp.grasps/1, ranked by epsilon)"
echo "demo: 3D view     $out/grasps.ply (MeshLab, CloudCompare)"
