#!/usr/bin/env bash
# docs/report_html.png, the README's picture of report.html: `make demo`'s out/demo_hand/report.html in
# the headless browser of the viewer test, grasp 0 selected, 1200x800.
#   scripts/readme_screenshot.sh [BUILD_DIR] [PAGE]   (default build; run from the repository's root)
# Needs the viewer_bundle target built (BUILD_DIR/viewer/node_modules holds puppeteer-core) and
# chromium-headless-shell (or $FCGRASP_CHROMIUM).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
page=${2:-out/demo_hand/report.html}
if [[ ! -f $page ]]; then
    echo "readme_screenshot: no $page: run 'make demo' first" >&2
    exit 1
fi
export FCGRASP_NODE_MODULES=${FCGRASP_NODE_MODULES:-$(realpath "$build/viewer/node_modules")}
node tests/viewer/screenshot.mjs "$page" docs/report_html.png --grasp 0 --size 1200x800
