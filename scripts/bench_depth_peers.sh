#!/usr/bin/env bash
# Times fcgrasp's depth-frame steps (samples/kinect_depth.yaml up to orient_normals) against the
# same steps written plainly with PCL (bench/peer_pcl_depth) and, if importable, Open3D
# (bench/peer_open3d_depth.py), in one session on the same frame; prints a Markdown table.
#
#   scripts/bench_depth_peers.sh BUILD_DIR [RUNS]      (RUNS >= 2, default 5)
#
# Cold: RUNS fresh processes of each, interleaved (fcgrasp: `fcgrasp run --no-grasp`, the source's
# and stages' `seconds` from stages.json; peers: `--runs 1`). Warm: one process of each running
# the steps RUNS times (fcgrasp: `fcgrasp bench pipeline`), median of runs 2..RUNS. All figures
# are in-process step times, image read and back-projection included; "process" adds start-up
# (loading libraries, Python's imports) and is timed by /usr/bin/time with the peak RSS.
# PYTHON picks the interpreter for the Open3D peer (default: the first of python3, /usr/bin/python3
# that imports open3d).
set -euo pipefail
if [[ $# -lt 1 || $# -gt 2 ]]; then
    echo "usage: $0 BUILD_DIR [RUNS]" >&2
    exit 2
fi
build=$(cd "$1" && pwd)
runs=${2:-5}
if ! [[ $runs =~ ^[0-9]+$ ]] || ((runs < 2)); then
    echo "bench_depth_peers: RUNS = $runs must be an integer >= 2 (run 1 of a process is cold)" >&2
    exit 2
fi
cd "$(dirname "$0")/.."

config=samples/kinect_depth.yaml
frame=tests/data/kinect_depth/frame_20121214T142255.814212_depth.tiff
intrinsics=(--fx 525 --fy 525 --cx 320 --cy 240 --depth-scale 0.001 --min 0.3 --max 1.5)
fcgrasp=$build/bin/fcgrasp
pcl_peer=$build/bin/peer_pcl_depth
for exe in "$fcgrasp" "$pcl_peer"; do
    if [[ ! -x $exe ]]; then
        echo "bench_depth_peers: $exe not found; build it (cmake --build $build --target" \
            "fcgrasp peer_pcl_depth)" >&2
        exit 2
    fi
done
python=${PYTHON:-}
if [[ -z $python ]]; then
    for p in python3 /usr/bin/python3; do
        if "$p" -c "import open3d" 2>/dev/null; then
            python=$p
            break
        fi
    done
fi

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
if [[ -n $python ]]; then
    # Open3D reads no TIFF: a lossless 16-bit PNG copy of the same frame.
    "$pcl_peer" "$frame" --write-png "$tmp/frame.png"
fi

load_before=$(cut -d' ' -f1-3 /proc/loadavg)
for ((i = 1; i <= runs; ++i)); do
    echo "bench_depth_peers: cold run $i/$runs" >&2
    /usr/bin/time -f "%e %M" -o "$tmp/fcgrasp_cold_$i.time" \
        "$fcgrasp" run "$config" --no-grasp --until orient_normals -q -o "$tmp/fcgrasp_cold_$i"
    /usr/bin/time -f "%e %M" -o "$tmp/pcl_cold_$i.time" \
        "$pcl_peer" "$frame" "${intrinsics[@]}" --runs 1 >"$tmp/pcl_cold_$i.json"
    if [[ -n $python ]]; then
        /usr/bin/time -f "%e %M" -o "$tmp/open3d_cold_$i.time" \
            "$python" bench/peer_open3d_depth.py "$tmp/frame.png" "${intrinsics[@]}" --runs 1 \
            >"$tmp/open3d_cold_$i.json"
    fi
done
echo "bench_depth_peers: warm runs" >&2
# bench pipeline prints one "bench pipeline run K: X ms" line per run on stderr (the source and the
# stages, in-process) and a table of medians over all runs on stdout.
"$fcgrasp" bench pipeline "$config" --runs "$runs" --until orient_normals \
    >"$tmp/fcgrasp_warm.md" 2>"$tmp/fcgrasp_warm.log"
"$pcl_peer" "$frame" "${intrinsics[@]}" --runs "$runs" >"$tmp/pcl_warm.json"
if [[ -n $python ]]; then
    "$python" bench/peer_open3d_depth.py "$tmp/frame.png" "${intrinsics[@]}" --runs "$runs" \
        >"$tmp/open3d_warm.json"
fi
load_after=$(cut -d' ' -f1-3 /proc/loadavg)

cpu=$(grep -m1 '^model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//')
open3d_version=
if [[ -n $python ]]; then
    open3d_version=$("$python" -c "import open3d; print(open3d.__version__)" 2>/dev/null)
fi
python3 - "$tmp" "$runs" "$load_before" "$load_after" "$(nproc)" "$cpu" "$open3d_version" \
    "$(git rev-parse --short HEAD)" <<'PY'
import json, os, re, statistics, sys

tmp, runs, load_before, load_after, nproc, cpu, o3d_version, commit = sys.argv[1:]
runs = int(runs)
# The fcgrasp stages that make up the peers' steps, in order; the source is read + back_project.
FC_STAGES = ["depth_range", "remove_plane", "voxel_downsample", "segment_objects",
             "estimate_normals", "orient_normals"]
STEPS = [("read + back-projection", ["read", "back_project"], ["source"]),
         ("z range (PassThrough)", ["passthrough"], ["depth_range"]),
         ("plane removed (RANSAC)", ["plane"], ["remove_plane"]),
         ("voxel grid 4 mm", ["voxel"], ["voxel_downsample"]),
         # fcgrasp segments the objects on the floor (and picks the box); the peers keep their
         # largest Euclidean cluster.
         ("objects (fcgrasp) / largest cluster 2 cm (peers)", ["cluster"], ["segment_objects"]),
         ("normals k = 20, to the camera", ["normals"], ["estimate_normals", "orient_normals"])]


def med(xs):
    return statistics.median(xs) if xs else float("nan")


def ms(s):
    if s != s:
        return "-"
    return f"{1e3 * s:.1f}" if s >= 0.01 else f"{1e3 * s:.2f}"


def time_file(path):
    wall, rss_kb = open(path).read().split()[-2:]
    return float(wall), int(rss_kb)


def fcgrasp_cold(i):
    doc = json.load(open(os.path.join(tmp, f"fcgrasp_cold_{i}", "stages.json")))
    steps = {"source": (doc["source"]["seconds"], doc["source"]["points"])}
    for s in doc["stages"]:
        steps[s["name"]] = (s["seconds"], s["points_out"])
        if s["name"] == "orient_normals":
            break
    missing = [n for n in FC_STAGES if n not in steps]
    if missing:
        sys.exit(f"bench_depth_peers: stages.json of cold run {i} lacks {missing}")
    return steps


def peer_lines(path):
    return [json.loads(line) for line in open(path) if line.strip()]


rows = {}  # name -> dict(cold, warm, process, rss, steps: step -> [cold seconds], points)
fc_runs = [fcgrasp_cold(i) for i in range(1, runs + 1)]
warm_log = open(os.path.join(tmp, "fcgrasp_warm.log")).read()
warm = [float(x) / 1e3 for x in re.findall(r"^bench pipeline run \d+: ([0-9.]+) ms$", warm_log,
                                            re.M)]
if len(warm) != runs:
    sys.exit(f"bench_depth_peers: expected {runs} 'bench pipeline run' lines, found {len(warm)}")
fc_times = [time_file(os.path.join(tmp, f"fcgrasp_cold_{i}.time")) for i in range(1, runs + 1)]
rows["fcgrasp"] = {
    "cold": med([sum(s for s, _ in r.values()) for r in fc_runs]),
    "warm": med(warm[1:]),
    "process": med([t for t, _ in fc_times]),
    "rss": max(m for _, m in fc_times),
    "steps": [med([sum(r[n][0] for n in fc) for r in fc_runs]) for _, _, fc in STEPS],
    "points": [fc_runs[0][fc[-1]][1] for _, _, fc in STEPS],
}
for peer in ["pcl", "open3d"]:
    if not os.path.exists(os.path.join(tmp, f"{peer}_warm.json")):
        continue
    cold = [peer_lines(os.path.join(tmp, f"{peer}_cold_{i}.json"))[0] for i in range(1, runs + 1)]
    warm = peer_lines(os.path.join(tmp, f"{peer}_warm.json"))
    times = [time_file(os.path.join(tmp, f"{peer}_cold_{i}.time")) for i in range(1, runs + 1)]
    rows[peer] = {
        "cold": med([c["total_seconds"] for c in cold]),
        "warm": med([w["total_seconds"] for w in warm[1:]]),
        "process": med([t for t, _ in times]),
        "rss": max(m for _, m in times),
        "steps": [med([sum(c["seconds"][k] for k in keys) for c in cold]) for _, keys, _ in STEPS],
        "points": [cold[0]["points"][keys[-1]] for _, keys, _ in STEPS],
    }

label = {"fcgrasp": f"fcgrasp ({commit})", "pcl": "PCL 1.13 (peer_pcl_depth)",
         "open3d": f"Open3D {o3d_version} (peer_open3d_depth.py)"}
print(f"Machine: {cpu}, nproc {nproc}. Load average (1, 5, 15 min) before: {load_before}; "
      f"after: {load_after}. {runs} runs each; medians.\n")
print("| program | cold (ms) | warm (ms) | cold process, wall (ms) | peak RSS, cold (MB) | "
      "cold / PCL | warm / PCL |")
print("|---|---|---|---|---|---|---|")
pcl = rows["pcl"]
for name, r in rows.items():
    print(f"| {label[name]} | {ms(r['cold'])} | {ms(r['warm'])} | {1e3 * r['process']:.0f} | "
          f"{r['rss'] / 1024:.0f} | {r['cold'] / pcl['cold']:.2f} | {r['warm'] / pcl['warm']:.2f} |")
print("\nCold runs per step, medians in ms (points after the step; fcgrasp's source keeps all "
      "pixels, the invalid ones included, until depth_range):\n")
print("| step | " + " | ".join(label[n] for n in rows) + " |")
print("|---|" + "---|" * len(rows))
for j, (step, _, _) in enumerate(STEPS):
    print(f"| {step} | " + " | ".join(f"{ms(r['steps'][j])} ({r['points'][j]})"
                                      for r in rows.values()) + " |")
PY
