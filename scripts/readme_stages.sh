#!/usr/bin/env bash
# Rewrites README.md's stage reference from the registry (build/bin/fcgrasp stages).
set -euo pipefail
build=${1:-build}
listing=$("$build/bin/fcgrasp" stages)
python3 - "$listing" <<'PY'
import sys
listing = sys.argv[1]
text = open("README.md").read()
begin, end = "<!-- BEGIN stages -->", "<!-- END stages -->"
i, j = text.index(begin), text.index(end)
text = text[:i] + begin + "\n```\n" + listing + "\n```\n" + text[j:]
open("README.md", "w").write(text)
PY
