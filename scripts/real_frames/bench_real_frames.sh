#!/usr/bin/env bash
# The real-frame bench (issue 25): fcgrasp's default and picked runs on real single views,
# measured against truths built from them (scripts/real_frames/truth_*.py, kept in bench/truths/):
#   - the PCL Kinect frame (a tissue box and a laptop on a carpet): the box as a cuboid fitted to
#     its seen faces, the laptop as its seen points;
#   - the LineMOD-Occluded Kinect frame: the LineMOD duck registered into it (1.58 mm RMSE);
#   - the four mOSD table scenes: their per-point object labels.
# Each top-10 contact is moved onto the truth and given the truth's normal, then the exact
# force-closure test is run (eval_real_frames.py). Prints one markdown table (BENCHMARKS.md).
#
#   scripts/real_frames/bench_real_frames.sh [--data ../shared/data] [--build build] [--out DIR]
set -euo pipefail
data=../shared/data
build=build
out=out/real_frames
while [ $# -gt 0 ]; do
    case "$1" in
        --data) data=$2; shift 2 ;;
        --build) build=$2; shift 2 ;;
        --out) out=$2; shift 2 ;;
        *) echo "bench_real_frames: unknown option $1 (--data DIR, --build DIR, --out DIR)" >&2
           exit 2 ;;
    esac
done
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
fc="$build/bin/fcgrasp"
py=/usr/bin/python3
[ -x "$fc" ] || { echo "bench_real_frames: $fc not found; run make build" >&2; exit 2; }
[ -d "$data/linemod" ] || { echo "bench_real_frames: $data has no linemod/ (give --data)" >&2; exit 2; }
mkdir -p "$out"
kin="$data/pcl_kinect_depth_frames/frame_20121214T142255.814212"
lmo="$data/linemod/lmo_kinect_frame"
eval_py="$py $here/eval_real_frames.py --data $data"

# name | fcgrasp run arguments
cases=(
    "kinect_default|$kin.pcd"
    "kinect_box_pick|${kin}_depth.tiff --intrinsics $kin.xml --pick-pixel 428,246"
    "lmo_default|$lmo/depth.png --intrinsics $lmo/camera.json"
    "lmo_duck_pick|$lmo/depth.png --intrinsics $lmo/camera.json --pick-pixel 365,322"
)
for t in test0 test31 test35 test40; do
    cases+=("mosd_$t|$data/pcl_mosd_table_scenes/$t.pcd")
done

for c in "${cases[@]}"; do
    name=${c%%|*}
    args=${c#*|}
    start=$(date +%s.%N)
    # shellcheck disable=SC2086
    "$fc" run $args -o "$out/$name" -q
    $py -c "import sys; print(float(sys.argv[1]) - float(sys.argv[2]))" "$(date +%s.%N)" "$start" > "$out/$name.seconds"
    case "$name" in
        kinect_*) $eval_py --grasps "$out/$name/grasps.json" --truth "$root/bench/truths/kinect_box.json" \
                      --surface "$root/bench/truths/kinect_laptop.json" --json "$out/$name.eval.json" >/dev/null ;;
        lmo_*) $eval_py --grasps "$out/$name/grasps.json" --truth "$root/bench/truths/lmo_duck_pose.json" \
                   --json "$out/$name.eval.json" >/dev/null ;;
        mosd_*) $eval_py --mosd "$data/pcl_mosd_table_scenes/${name#mosd_}.pcd" \
                    --objects "$out/$name/objects.png" --grasps "$out/$name/grasps.json" \
                    --json "$out/$name.eval.json" >/dev/null ;;
    esac
done

$py - "$out" "${cases[@]}" <<'PY'
import json, sys
out, cases = sys.argv[1], [c.split("|")[0] for c in sys.argv[2:]]
print("| run | seconds | objects | grasps | top 10 hold on the truth | contacts off the truth, median / max | every grasp on a real surface | most inferred |")
print("|---|---:|---:|---:|---|---|---|---:|")
seg = []
for name in cases:
    doc = json.load(open(f"{out}/{name}/grasps.json"))
    ev = json.load(open(f"{out}/{name}.eval.json"))
    secs = float(open(f"{out}/{name}.seconds").read())
    objs = doc.get("objects", [])
    shares = [o["points_inferred"] / max(1, o["points_inferred"] + o["points_seen"])
              for o in objs if "points_seen" in o]
    most = f"{100 * max(shares):.0f}%" if shares else "-"
    if "grasps" in ev:
        s = ev["grasps"]["summary"]
        obj = s.get("object")
        hold = f"{s['holds']} / {s['evaluated']} (object {obj}, {s['num_grasps']} grasps)"
        dist = (f"{1e3 * s['contact_dist_median']:.1f} / {1e3 * s['contact_dist_max']:.1f} mm"
                if s["contact_dist_median"] is not None else "-")
        rest = (f"{s.get('all_rests_on_surface', s['rests_on_surface'])} / "
                f"{s.get('all_num_grasps', s['num_grasps'])}")
    else:
        s = ev["segmentation"]["summary"]
        seg.append(s)
        hold = f"IoU >= 0.8: {s['matched']} / {s['labelled_objects']} objects; with grasps {s['objects_with_grasps']}"
        dist, rest = "-", "-"
    print(f"| {name} | {secs:.1f} | {len(objs)} | {len(doc['grasps'])} | {hold} | {dist} | {rest} | {most} |")
if seg:
    print()
    print(f"mOSD: {sum(s['matched'] for s in seg)} of {sum(s['labelled_objects'] for s in seg)} labelled "
          f"objects found as one object each (IoU >= 0.8); "
          f"{sum(s['objects_with_grasps'] for s in seg)} of them with grasps")
PY
