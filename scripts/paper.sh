#!/usr/bin/env bash
# The paper's experiment: the gain schedule (figs. 2, 3), the three controller variants on the
# paper scenario (figs. 4–6), further fault cases and the no-fault baseline, and REPORT.md.
#   scripts/paper.sh [--out DIR]        (default runs/paper)
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/simbus-target}"
out=runs/paper
while [ $# -gt 0 ]; do
    case "$1" in
        --out) out="$2"; shift 2 ;;
        *) echo "usage: scripts/paper.sh [--out DIR]" >&2; exit 2 ;;
    esac
done
cargo build -q --release -p plant-proc -p controller-proc -p simbus-report
bin="$CARGO_TARGET_DIR/release"
mkdir -p "$out"

"$bin/controller-proc" design --scenario scenarios/paper-elevator-loss.toml --out "$out/schedule.json"
"$bin/simbus-report" design "$out/schedule.json" --scenario scenarios/paper-elevator-loss.toml --out "$out"

fly() { # scenario variant dir — a diverging run is a result here, not an error
    "$bin/plant-proc" run "scenarios/$1.toml" --in-process --controller "$2" --out "$3" >/dev/null || true
    printf '  %-22s %-14s %s\n' "$1" "$2" "$(grep -o '"diverged": [a-z]*' "$3/summary.json")"
}
args=()
for v in nominal adaptive adaptive-only; do
    fly paper-elevator-loss "$v" "$out/runs/paper-elevator-loss-$v"
    args+=(--run "$v=$out/runs/paper-elevator-loss-$v")
    fly paper-no-fault "$v" "$out/runs/paper-no-fault-$v"
    args+=(--no-fault "$v=$out/runs/paper-no-fault-$v")
done
fly paper-elevator-loss-exact adaptive "$out/runs/paper-elevator-loss-exact-adaptive"
args+=(--case "paper law to the letter (adaptive)=$out/runs/paper-elevator-loss-exact-adaptive")
for case in elevator-loss-severe lateral-loss right-tail-loss; do
    for v in nominal adaptive; do
        fly "$case" "$v" "$out/runs/$case-$v"
        args+=(--case "$case ($v)=$out/runs/$case-$v")
    done
done
"$bin/simbus-report" paper "${args[@]}" --out "$out"
