#!/usr/bin/env bash
# Run a fault-injection campaign: every case a full trio (plant, controller, monitor), or every
# case in one process (--mode in-process, for faults that need no process); N at once on this
# machine, or as a Slurm job array (--engine slurm; docs/cluster.md).
#   scripts/campaign.sh CAMPAIGN.toml [--jobs N] [--out DIR] [--record | --lean] [--mode trio|in-process]
#                       [--engine local|slurm] [--partition P] [--time T] [--account A] [--sbatch-arg=ARG]
#                       [--viewer web[=PORT]] [--pace F]
# Builds the launcher and the trio in release (or uses $SIMBUS_BIN), then runs `simbus campaign`
# with the same arguments: plans the folder, a progress bar with ETA; resumable (finished cases
# are skipped on a rerun; Ctrl-C keeps them); leaves campaign.csv, campaign.json, REPORT.md with
# its figures, and cases/<id>/. Exits 0 when every case finished, 1 when some failed or are
# missing, 130 when interrupted.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/simbus-target}"
if [ -n "${SIMBUS_BIN:-}" ]; then
    bin="$SIMBUS_BIN"
else
    cargo build -q --release -p simbus -p plant-proc -p controller-proc -p monitor-proc
    bin="$CARGO_TARGET_DIR/release"
fi
exec "$bin/simbus" campaign "$@"
