#!/usr/bin/env bash
# The project's tests, on a fresh machine: installs what the viewer tests need when it is
# missing (the Rerun viewer matching the SDK from PyPI; Xvfb and Mesa's software Vulkan from
# Debian), then runs every test of the workspace.
#   scripts/test.sh [cargo test arguments]
# An install that fails is reported and the tests run anyway: only the viewer tests need these,
# and they then fail saying what is missing.
set -uo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/simbus-target}"
sudo_=""; [ "$(id -u)" = 0 ] || sudo_="sudo"
apt_install() {
    $sudo_ apt-get install -y -q "$@" >/dev/null 2>&1 || { $sudo_ apt-get update -q >/dev/null 2>&1 && $sudo_ apt-get install -y -q "$@" >/dev/null 2>&1; }
}
if ! command -v rerun >/dev/null || [ "$(rerun --version 2>/dev/null | awk '{print $2}')" != "0.36.3" ]; then
    echo "scripts/test.sh: installing the Rerun viewer (pip install rerun-sdk==0.36.3)" >&2
    command -v python3 >/dev/null && python3 -m pip --version >/dev/null 2>&1 || apt_install python3 python3-pip
    python3 -m pip install -q rerun-sdk==0.36.3 2>/dev/null || python3 -m pip install -q --break-system-packages rerun-sdk==0.36.3 \
        || echo "scripts/test.sh: warning: could not install rerun-sdk==0.36.3; the viewer tests will fail" >&2
    hash -r
fi
if ! command -v xvfb-run >/dev/null || ! ldconfig -p | grep -q libvulkan.so.1; then
    echo "scripts/test.sh: installing xvfb libvulkan1 mesa-vulkan-drivers" >&2
    apt_install xvfb libvulkan1 mesa-vulkan-drivers || echo "scripts/test.sh: warning: could not install xvfb and software Vulkan; the viewer test will fail" >&2
fi
exec cargo test --workspace "$@"
