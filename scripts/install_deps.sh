#!/usr/bin/env bash
# Installs fcgrasp's build and test dependencies from Debian 12 packages.
# Run as root (no sudo); a no-op when everything is already present. `--fuzz` adds what
# `make fuzz` needs.
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  libeigen3-dev libpcl-dev libopencv-dev libembree-dev libtbb-dev
  libyaml-cpp-dev libcli11-dev nlohmann-json3-dev libqhull-dev liburdfdom-dev
  libgtest-dev libgmock-dev libbenchmark-dev libssl-dev
  pybind11-dev python3-dev python3-numpy python3-pytest python3-matplotlib
  # test_batch_slurm starts a one-node Slurm by hand (no munge, no systemd service needed).
  slurm-wlm
  # The report.html tests drive this headless browser (puppeteer-core, from npm).
  chromium-headless-shell
)
# report.html's viewer is bundled with npm (three.js, esbuild) at build time: Node and npm from
# Debian unless the machine already has them (e.g. from NodeSource, whose nodejs carries npm and
# conflicts with Debian's npm package).
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  packages+=(nodejs npm)
fi
# `make fuzz` only (not CI): clang with libFuzzer.
if [ "${1:-}" = "--fuzz" ]; then
  packages+=(clang libfuzzer-14-dev)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

if [ "$(id -u)" -ne 0 ]; then
  echo "install_deps: missing packages: ${missing[*]}; run this script as root" >&2
  exit 2
fi

echo "install_deps: installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
