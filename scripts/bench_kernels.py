#!/usr/bin/env python3
"""Runs build/bin/bench_kernels and rewrites the `kernels` section of BENCHMARKS.md."""
import datetime
import json
import os
import platform
import subprocess
import sys

build = sys.argv[1] if len(sys.argv) > 1 else "build"
out = sys.argv[2] if len(sys.argv) > 2 else "BENCHMARKS.md"
cmd = [os.path.join(build, "bin", "bench_kernels"), "--benchmark_format=json",
       "--benchmark_repetitions=5", "--benchmark_report_aggregates_only=true",
       "--benchmark_min_time=0.2"]
data = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)

cpu = "unknown CPU"
with open("/proc/cpuinfo") as f:
    for line in f:
        if line.startswith("model name"):
            cpu = line.split(":", 1)[1].strip()
            break
lines = [f"Measured {datetime.date.today()} on {cpu}, {os.cpu_count()} hardware threads "
         f"(load average {os.getloadavg()[0]:.1f} at the start), Release build.",
         "Command: `python3 scripts/bench_kernels.py` (Google Benchmark, 5 repetitions, the "
         "median CPU time of each; the machine is shared, so compare rows of one run).", "",
         "| kernel | median CPU time | label |", "|---|---|---|"]
aggregated = {b["run_name"] for b in data["benchmarks"] if b.get("aggregate_name")}
for b in data["benchmarks"]:
    if b.get("aggregate_name") == "median":
        t, note = b["cpu_time"], ""
    elif b.get("run_type") == "iteration" and b["run_name"] not in aggregated:
        # A benchmark that runs once (Repetitions(1)), in parallel: its wall time.
        t, note = b["real_time"], " (one run, wall time)"
    else:
        continue
    name = b["run_name"]
    unit = b["time_unit"]
    lines.append(f"| `{name}` | {t:.4g} {unit}{note} | {b.get('label', '')} |")
body = "\n".join(lines) + "\n"

begin, end = "<!-- BEGIN kernels -->", "<!-- END kernels -->"
text = open(out).read() if os.path.exists(out) else ""
section = f"{begin}\n{body}{end}"
if begin in text and end in text:
    text = text[:text.index(begin)] + section + text[text.index(end) + len(end):]
else:
    text += ("" if text.endswith("\n") or not text else "\n") + section + "\n"
with open(out + ".tmp", "w") as f:
    f.write(text)
os.replace(out + ".tmp", out)
print(f"bench_kernels: wrote the kernels section of {out}", file=sys.stderr)
