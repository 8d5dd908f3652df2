#!/usr/bin/env bash
# The demo: the paper's second object, the duck, through the whole pipeline (mesh sampled by
# area, grasp search, exact verification, hand filters, ranking, pictures), then re-verified.
set -euo pipefail
build=${1:-build}
out=out/demo
"$build/bin/fcgrasp" run samples/duck.yaml -o "$out"
"$build/bin/fcgrasp" verify "$out/grasps.json"
# The same duck for the Allegro hand: its 20 best grasps the hand can make, with its joints.
"$build/bin/fcgrasp" run samples/duck.yaml -o out/demo_hand --hand allegro_right \
    --set grasp.output_grasps=20
"$build/bin/fcgrasp" verify out/demo_hand/grasps.json
echo "demo: picture     $out/report.png"
echo "demo: grasps      $out/grasps.json (fcgrasp.grasps/1, ranked by epsilon)"
echo "demo: 3D view     $out/report.html (any browser, offline), $out/grasps.ply (MeshLab)"
echo "demo: the hand    out/demo_hand/report.html, out/demo_hand/grasps.json (joints, palm pose)"
