#!/usr/bin/env bash
# The paper's method on NASA's F-16: its gain schedule (figs. 2, 3), the three controller
# variants on its climbing acceleration with the elevator channel at 80 % from 30 s (the paper's
# fault size) and at 20 % from 10 s (where the campaign finds the nominal controller lost), the
# campaign over the loss's size and time, and docs/f16.md with its figures in docs/f16/.
#   scripts/f16.sh [--out DIR]        (runs into DIR, default runs/f16; the report into docs/)
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/simbus-target}"
out=runs/f16
while [ $# -gt 0 ]; do
    case "$1" in
        --out) out="$2"; shift 2 ;;
        *) echo "usage: scripts/f16.sh [--out DIR]" >&2; exit 2 ;;
    esac
done
cargo build -q --release -p simbus
bin="$CARGO_TARGET_DIR/release"
mkdir -p "$out/runs" "$out/scenarios" docs/f16
base=scenarios/f16-climb-elevator-loss.toml

"$bin/simbus" design --scenario "$base" --out "$out/schedule.json"
"$bin/simbus" report design "$out/schedule.json" --scenario "$base" --out docs/f16

fly() { # scenario-file variant dir — a lost run is a result here, not an error (exit 1)
    local status=0 said
    said=$("$bin/simbus" run "$1" --in-process --controller "$2" --schedule "$out/schedule.json" --out "$3" --force 2>&1 >/dev/null) || status=$?
    [ "$status" -le 1 ] || { echo "scripts/f16.sh: $1 ($2) failed (exit $status): $said" >&2; exit "$status"; }
    printf '  %-40s %-14s %s\n' "$(basename "$1" .toml)" "$2" "${said##*simbus: }"
}
# The heavier loss: the base scenario with its fault's size and time changed (its model paths
# made absolute, since the copy lives elsewhere).
heavy="$out/scenarios/f16-climb-elevator-loss-heavy.toml"
sed -e 's/^name = "f16-climb-elevator-loss"/name = "f16-climb-elevator-loss-heavy"/' \
    -e 's/^start_s = 30.0/start_s = 10.0/' -e 's/^lambda = \[1.0, 0.8, 1.0\]/lambda = [1.0, 0.2, 1.0]/' \
    -e "s|\"\.\./models/|\"$PWD/models/|" "$base" > "$heavy"
args=()
for v in nominal adaptive adaptive-only; do
    fly "$base" "$v" "$out/runs/lambda-0.8-$v"
    args+=(--run "lambda-0.8/$v=$out/runs/lambda-0.8-$v")
    fly "$heavy" "$v" "$out/runs/lambda-0.2-$v"
    args+=(--run "lambda-0.2/$v=$out/runs/lambda-0.2-$v")
done
status=0
"$bin/simbus" campaign campaigns/f16-elevator-sweep.toml --mode in-process --out "$out/campaign" >/dev/null || status=$?
[ "$status" -le 1 ] || { echo "scripts/f16.sh: the campaign failed (exit $status)" >&2; exit "$status"; }
"$bin/simbus" report f16 "${args[@]}" --schedule "$out/schedule.json" --campaign "$out/campaign" --out docs
