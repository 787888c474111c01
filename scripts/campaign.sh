#!/usr/bin/env bash
# Run a fault-injection campaign: every case a full trio (plant, controller, monitor), N at once.
#   scripts/campaign.sh CAMPAIGN.toml [--jobs N] [--out DIR] [--record | --lean]
# --jobs: cases flown at once (default: the machine's cores). --out: the campaign folder
# (default runs/campaign-<file name>). --record: keep each case's Rerun recording (off: 17 MB a
# 160 s case); --lean: keep only each finished case's summary, scenario and logs (a case's
# trajectory.csv is 22 MB for 160 s; 180 cases keep 3.7 GB without --lean). Shows a progress
# bar with ETA. Resumable: finished cases are skipped on a rerun, and Ctrl-C stops the running
# cases and keeps every finished one. Leaves <out>/campaign.csv (one row
# a case), campaign.json, REPORT.md with its figures, and cases/<id>/ (scenario, run folder, log).
# Exits 0 when every case finished, 1 when some failed, 130 when interrupted.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/simbus-target}"

[ $# -ge 1 ] || { echo "usage: scripts/campaign.sh CAMPAIGN.toml [--jobs N] [--out DIR] [--record | --lean]" >&2; exit 2; }
campaign="$1"; shift
[ -f "$campaign" ] || { echo "scripts/campaign.sh: no campaign file $campaign" >&2; exit 2; }
out="runs/campaign-$(basename "$campaign" .toml)"
args=()
while [ $# -gt 0 ]; do
    case "$1" in
        --out) out="$2"; shift 2 ;;
        --jobs) args+=(--jobs "$2"); shift 2 ;;
        --record) args+=(--record); shift ;;
        --lean) args+=(--lean); shift ;;
        *) echo "scripts/campaign.sh: unknown option $1" >&2; exit 2 ;;
    esac
done
# SIMBUS_BIN: the binaries already built (the tests' way); otherwise release, built here.
if [ -n "${SIMBUS_BIN:-}" ]; then
    bin="$SIMBUS_BIN"
else
    cargo build -q --release -p plant-proc -p controller-proc -p monitor-proc -p simbus-campaign -p simbus-report
    bin="$CARGO_TARGET_DIR/release"
fi
status=0
"$bin/simbus-campaign" run "$campaign" --out "$out" --bin "$bin" --launcher scripts/run.sh ${args[@]+"${args[@]}"} || status=$?
# The report covers what finished, also after an interruption.
if [ -s "$out/campaign.csv" ]; then
    "$bin/simbus-report" campaign "$out" && echo "report: $out/REPORT.md" >&2
fi
exit $status
