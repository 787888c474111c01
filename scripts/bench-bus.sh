#!/usr/bin/env bash
# The bus's cost: the paper scenario (16,001 ticks) in one process, through plant + controller,
# and through the full trio, with and without pinning plant and controller to one core; and the
# floor, a raw iceoryx2 event ping-pong between two processes. Prints one table.
#   scripts/bench-bus.sh [ROUNDS]      (median of ROUNDS runs each, default 5)
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/simbus-target}"
rounds="${1:-5}"
cargo build -q --release -p plant-proc -p controller-proc -p monitor-proc
cargo build -q --release -p simbus-shared --features bus --example pingpong
bin="$CARGO_TARGET_DIR/release"
sc=scenarios/paper-elevator-loss.toml
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

wall() { python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['wall_time_s'])" "$1/summary.json"; }
median() { sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }

inproc() { "$bin/plant-proc" run "$sc" --in-process --controller adaptive --out "$tmp/in" >/dev/null; wall "$tmp/in"; }
trio() { # $1: monitor yes/no, $2: pin yes/no
    local id="bench$RANDOM" pin0="" pin1=""
    [ "$2" = yes ] && { pin0="taskset -c 0"; pin1="taskset -c 1"; }
    local mon=""
    if [ "$1" = yes ]; then $pin1 "$bin/monitor-proc" --run-id "$id" --out "$tmp/$id" 2>/dev/null & mon=$!; fi
    $pin0 "$bin/controller-proc" run --run-id "$id" --scenario "$sc" --controller adaptive 2>/dev/null &
    local ctl=$!
    $pin0 "$bin/plant-proc" run "$sc" --run-id "$id" --out "$tmp/$id" $([ "$1" = yes ] || echo --no-monitor) >/dev/null 2>&1
    wait $ctl; [ -n "$mon" ] && wait $mon
    wall "$tmp/$id"
}
pingpong() { # $1: pin yes/no
    local id="pp$RANDOM" pin=""
    [ "$1" = yes ] && pin="taskset -c 0"
    $pin "$bin/examples/pingpong" pong "$id" & local p=$!
    sleep 0.2
    $pin "$bin/examples/pingpong" ping "$id" 20000 | awk '{print $2}'
    wait $p
}

ticks=16001
row() { printf '%-52s %10.3f %12.0f %14s\n' "$1" "$2" "$(echo "$ticks / $2" | bc -l)" "$3"; }
in_s=$(for i in $(seq "$rounds"); do inproc; done | median)
printf '\n%-52s %10s %12s %14s\n' "paper scenario, 16,001 ticks (median of $rounds)" "wall s" "ticks/s" "µs/tick of bus"
printf '%-52s %10s %12s %14s\n' "----------------------------------------------------" "------" "-------" "--------------"
row "in one process" "$in_s" "-"
for mode in "no no:plant + controller" "no yes:plant + controller, one core" "yes no:trio (monitor recording)" "yes yes:trio, plant + controller on core 0, monitor core 1"; do
    args=${mode%%:*}; label=${mode#*:}
    s=$(for i in $(seq "$rounds"); do trio $args; done | median)
    row "$label" "$s" "$(printf '%.1f' "$(echo "($s - $in_s) * 1000000 / $ticks" | bc -l)")"
done
printf '%-52s %10s %12s %14s\n' "raw iceoryx2 event ping-pong, two processes" "" "" "$(pingpong no) µs"
printf '%-52s %10s %12s %14s\n' "raw ping-pong, both on one core" "" "" "$(pingpong yes) µs"
printf 'load average: %s\n' "$(cut -d' ' -f1-3 /proc/loadavg)"
