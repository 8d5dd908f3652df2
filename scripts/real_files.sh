#!/usr/bin/env bash
# Runs `fcgrasp run FILE` with no config on every real scan, mesh and depth image in
# ../shared/data (depth images get their intrinsics file, nothing else), and prints one line per
# file: exit code, grasps written, whether the input was a single view, how many written grasps
# rest an observed contact on a normal that faces the camera (impossible for a surface the camera
# saw; the camera is at the origin of every single-view file here; inferred contacts of a
# completed view lie on its unseen side), and the reason or error.
# Usage: scripts/real_files.sh BUILD_DIR [DATA_DIR] [OUT_DIR]
set -uo pipefail
build=${1:?usage: real_files.sh BUILD_DIR [DATA_DIR] [OUT_DIR]}
data=${2:-$(dirname "$0")/../../shared/data}
out=${3:-$(mktemp -d)}
bin="$build/bin/fcgrasp"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
printf '{"fx": 525, "fy": 525, "cx": 319.5, "cy": 239.5}\n' > "$tmp/primesense.json"

files=()
while IFS= read -r f; do files+=("$f"); done < <(
    cd "$data" && find . -type f \( -name '*.pcd' -o -name '*.ply' -o -name '*.obj' \
        -o -name '*_depth.tiff' -o -name '*depth.png' \) | sort)

intrinsics_for() {
    case "$1" in
        *pcl_kinect_depth_frames/*_depth.tiff) echo "$data/${1%_depth.tiff}.xml" ;;
        *open3d_rgbd_frames/*) echo "$data/open3d_rgbd_frames/camera_primesense.json" ;;
        *lmo_kinect_frame/depth.png) echo "$data/linemod/lmo_kinect_frame/camera.json" ;;
        *) echo "" ;;
    esac
}

printf '| file | exit | grasps | kind | facing camera | reason or error |\n|---|---|---|---|---|---|\n'
ok=0
total=0
for f in "${files[@]}"; do
    f=${f#./}
    total=$((total + 1))
    name=$(echo "$f" | tr '/' '_')
    args=()
    k=$(intrinsics_for "$f")
    [ -n "$k" ] && args+=(--intrinsics "$k")
    rm -rf "${out:?}/$name"
    "$bin" run "$data/$f" -o "$out/$name" -q "${args[@]}" 2> "$tmp/err"
    code=$?
    [ "$code" = 0 ] && ok=$((ok + 1))
    python3 - "$out/$name" "$code" "$f" "$tmp/err" <<'PY'
import json, os, sys
out, code, name, err = sys.argv[1:5]
grasps, kind, facing, why = "-", "-", "-", ""
g = os.path.join(out, "grasps.json")
if code == "0" and os.path.exists(g):
    doc = json.load(open(g))
    grasps = str(len(doc["grasps"]))
    why = doc.get("reason", "")
    cfg = open(os.path.join(out, "config.resolved.yaml")).read()
    kind = "single view" if "single view" in cfg else ("mesh" if "type: mesh" in cfg else "other")
    n = 0
    for gr in (doc["grasps"] if kind == "single view" else []):
        seen = gr.get("observed", [True] * 4)  # inferred contacts lie on the unseen side
        if any(s and sum(p[i] * m[i] for i in range(3)) < 0
               for p, m, s in zip(gr["positions"], gr["normals"], seen)):
            n += 1
    facing = str(n) if kind == "single view" else "-"
else:
    lines = [l for l in open(err).read().splitlines() if l.strip()]
    why = lines[-1] if lines else ""
print(f"| {name} | {code} | {grasps} | {kind} | {facing} | {why[:150]} |")
PY
done
echo
echo "$ok of $total exit 0"
