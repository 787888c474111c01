#!/usr/bin/env bash
# The project's tests, on a fresh machine: installs what the viewer test needs when it is
# missing (the Rerun viewer matching the SDK from PyPI; Xvfb and Mesa's software Vulkan from
# Debian), then runs every test of the workspace.
#   scripts/test.sh [cargo test arguments]
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/simbus-target}"
if ! command -v rerun >/dev/null || [ "$(rerun --version 2>/dev/null | awk '{print $2}')" != "0.36.3" ]; then
    echo "scripts/test.sh: installing the Rerun viewer (pip install rerun-sdk==0.36.3)" >&2
    python3 -m pip install -q rerun-sdk==0.36.3
    hash -r
fi
if ! command -v xvfb-run >/dev/null || ! ldconfig -p | grep -q libvulkan.so.1; then
    echo "scripts/test.sh: installing xvfb libvulkan1 mesa-vulkan-drivers" >&2
    sudo_=""; [ "$(id -u)" = 0 ] || sudo_="sudo"
    $sudo_ apt-get install -y -q xvfb libvulkan1 mesa-vulkan-drivers >/dev/null || { $sudo_ apt-get update -q >/dev/null && $sudo_ apt-get install -y -q xvfb libvulkan1 mesa-vulkan-drivers >/dev/null; }
fi
exec cargo test --workspace "$@"
