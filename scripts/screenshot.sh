#!/usr/bin/env bash
# Opens a run's Rerun recording in the real viewer under Xvfb and saves a screenshot.
#   scripts/screenshot.sh RUN_DIR [PNG]        # default PNG: RUN_DIR/viewer.png
# Needs `rerun` (pip install rerun-sdk==0.36.3), `xvfb-run` (Debian: xvfb) and software Vulkan
# (Debian: libvulkan1 mesa-vulkan-drivers); scripts/test.sh installs them when missing.
# The viewer's log goes to RUN_DIR/viewer.log. Exit 0 when a PNG was written.
set -euo pipefail
[ $# -ge 1 ] || { echo "usage: scripts/screenshot.sh RUN_DIR [PNG]" >&2; exit 2; }
dir="$1"; png="${2:-$dir/viewer.png}"
command -v rerun >/dev/null || { echo "scripts/screenshot.sh: no rerun viewer on PATH (pip install rerun-sdk==0.36.3)" >&2; exit 2; }
command -v xvfb-run >/dev/null || { echo "scripts/screenshot.sh: no xvfb-run (apt-get install xvfb libvulkan1 mesa-vulkan-drivers)" >&2; exit 2; }
shopt -s nullglob
files=("$dir"/recording*.rrd)
[ ${#files[@]} -gt 0 ] || { echo "scripts/screenshot.sh: no recording*.rrd in $dir" >&2; exit 2; }
rm -f "$png"
runtime=$(mktemp -d)
trap 'rm -rf "$runtime"' EXIT
# The screen is larger than the window so that the pointer, which starts at the screen centre,
# hovers over no plot (a tooltip would be in the shot).
# `--port auto`: a viewer of its own even when another (a user's, a parallel test's) holds the
# default port — without it the recording would be handed to that one and no shot taken.
# The viewer takes the shot once the recording is loaded, then quits. Rerun 0.36.3 under X11
# panics while shutting down after the shot ("Failed to take store hub from the Viewer", exit
# 102); the PNG is complete by then, so the status that counts is whether it was written.
set +e
XDG_RUNTIME_DIR="$runtime" RERUN_ANALYTICS=0 timeout 300 \
    xvfb-run -a -s "-screen 0 7200x4600x24" \
    rerun --port auto --screenshot-to "$png" --window-size 1600x1000 "${files[@]}" > "$dir/viewer.log" 2>&1
status=$?
set -e
if [ ! -s "$png" ]; then
    echo "scripts/screenshot.sh: the viewer wrote no screenshot (exit $status); see $dir/viewer.log" >&2
    exit 1
fi
echo "viewer exit status $status; screenshot $png ($(stat -c %s "$png") bytes)" >> "$dir/viewer.log"
echo "$png"
