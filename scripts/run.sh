#!/usr/bin/env bash
# Fly a scenario through the three processes — plant, controller, monitor — over iceoryx2.
#   scripts/run.sh SCENARIO [--controller nominal|adaptive|adaptive-only] [--out DIR] [--in-process]
#                  [--viewer save|spawn|connect[=URL]|none] [--monitor record|live] [--pace FACTOR]
# --viewer: where the monitor streams to Rerun besides <out>/recording.rrd (always written unless
# --viewer none): spawn starts a viewer (`pip install rerun-sdk==0.36.3`), connect streams to a
# running one. Repeatable.
# --monitor live: the plant never waits for the monitor (what it misses is counted); default record.
# --pace FACTOR paces simulation time against the wall clock (1 = real time) so a person can watch.
# Plant and controller are pinned to core 0 and the monitor to core 1 (--no-pin to leave it to the OS).
# Builds in release if needed (or uses $SIMBUS_BIN), makes a run id and an output folder (default runs/<scenario>-<time>),
# starts the trio, restarts the controller warm (and the monitor) if it crashes, stops all three on Ctrl-C, prints
# the summary, and exits non-zero when the run did not complete.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/simbus-target}"

usage() { echo "usage: scripts/run.sh SCENARIO [--controller VARIANT] [--out DIR] [--in-process] [--viewer SINK]... [--monitor record|live] [--pace FACTOR] [--max-restarts N] [--no-pin]" >&2; exit 2; }
[ $# -ge 1 ] || usage
scenario="$1"; shift
controller=""; out=""; in_process=0; max_restarts=3; pace=""; pin=1; viewers=(); save=1; monitor_mode=
while [ $# -gt 0 ]; do
    case "$1" in
        --controller) controller="$2"; shift 2 ;;
        --out) out="$2"; shift 2 ;;
        --in-process) in_process=1; shift ;;
        --max-restarts) max_restarts="$2"; shift 2 ;;
        --pace) pace="$2"; shift 2 ;;
        --viewer) case "$2" in none) save=0 ;; save) ;; *) viewers+=(--viewer "$2") ;; esac; shift 2 ;;
        --monitor) case "$2" in record|live) monitor_mode="$2" ;; *) usage ;; esac; shift 2 ;;
        --no-pin) pin=0; shift ;;
        *) usage ;;
    esac
done
[ -f "$scenario" ] || { echo "scripts/run.sh: no scenario file $scenario" >&2; exit 2; }
name=$(basename "$scenario" .toml)
stamp=$(date +%Y%m%d-%H%M%S)
out="${out:-runs/$name-$stamp}"
mkdir -p "$out"

# SIMBUS_BIN: a folder with the three binaries already built (the tests' and campaigns' way);
# otherwise they are built in release here.
if [ -n "${SIMBUS_BIN:-}" ]; then
    bin="$SIMBUS_BIN"
else
    cargo build -q --release -p plant-proc -p controller-proc -p monitor-proc
    bin="$CARGO_TARGET_DIR/release"
fi

if [ "$in_process" = 1 ]; then
    set +e
    "$bin/plant-proc" run "$scenario" --in-process ${controller:+--controller "$controller"} --out "$out" > "$out/summary.stdout"
    status=$?
    cat "$out/summary.json"
    exit $status
fi

run_id="r$(printf '%s' "$name-$stamp-$$" | cksum | cut -d' ' -f1)"
# Plant and controller alternate, so they share core 0 (an event round trip costs ~14 µs on one
# core against ~24 µs across, scripts/bench-bus.sh); the monitor takes core 1.
core0=(); core1=()
if [ "$pin" = 1 ] && command -v taskset >/dev/null && [ "$(nproc)" -ge 2 ]; then
    core0=(taskset -c 0); core1=(taskset -c 1)
fi
echo "run $run_id → $out" >&2
# The run's bus resources — iceoryx2's folder and the shared-memory files under the run's prefix
# (shared/src/bus.rs, run_config) — belong to no process once the trio has exited; left behind,
# they would pile up run after run (a campaign flies hundreds).
remove_bus_resources() {
    case "$run_id" in r[0-9]*) rm -rf "/tmp/simbus/$run_id"; rm -f /dev/shm/sb"$run_id"_* ;; esac
}
cleanup() {
    # Only children not yet waited for: a pid of one already reaped may belong to anyone now.
    for p in $(jobs -p); do kill "$p" 2>/dev/null || true; done
    wait 2>/dev/null || true
    remove_bus_resources
}
# Every way out — the end of the run, a failed start, an error under `set -e`, Ctrl-C — stops
# what is still running and removes the run's bus resources.
trap cleanup EXIT
trap 'echo "scripts/run.sh: interrupted; stopping the trio" >&2; exit 130' INT TERM

if [ "$save" = 1 ]; then viewers+=(--viewer save); fi
[ ${#viewers[@]} -gt 0 ] || viewers=(--viewer none)
start_monitor() {
    "${core1[@]}" "$bin/monitor-proc" --run-id "$run_id" --out "$out" --scenario "$scenario" "${viewers[@]}" ${monitor_mode:+--mode "$monitor_mode"} "$@" 2>> "$out/monitor.log" &
    monitor=$!
}
start_monitor
# A monitor that cannot start (a sink it cannot open: no viewer to spawn, none to connect to)
# ends the launch at once with its reason, before plant and controller start.
for _ in $(seq 200); do
    [ -s "$out/trajectory.csv" ] && break
    if ! kill -0 "$monitor" 2>/dev/null; then
        wait "$monitor" || true
        echo "scripts/run.sh: the monitor did not start:" >&2
        tail -n 3 "$out/monitor.log" >&2
        exit 2
    fi
    sleep 0.05
done
# The gain schedule is designed once, and every controller process of the run (a restarted one
# too) loads it rather than designing it again: a restart is answered sooner.
"$bin/controller-proc" design --scenario "$scenario" --out "$out/schedule.json" > /dev/null
# start_controller [EXTRA ARGS...]: --restarted (and --cold) for a controller after a crash.
start_controller() {
    "${core0[@]}" "$bin/controller-proc" run --run-id "$run_id" --scenario "$scenario" --schedule "$out/schedule.json" ${controller:+--controller "$controller"} "$@" 2>> "$out/controller.log" &
    controller_pid=$!
}
start_controller
"${core0[@]}" "$bin/plant-proc" run "$scenario" --run-id "$run_id" --out "$out" ${pace:+--pace "$pace"} ${monitor_mode:+--monitor "$monitor_mode"} > "$out/summary.stdout" 2>> "$out/plant.log" &
plant=$!

# Supervise: restart a controller (warm) or a monitor (it rejoins) that died while the plant runs.
# A scenario's process faults are acted out by the processes themselves: before a scheduled crash
# a process writes one "scheduled crash:" line to its log, which says how to restart it (warm,
# cold or not; after how many wall-clock seconds). Scheduled crashes do not count as restarts.
restarts=0; monitor_restarts=0; monitor_done=0; controller_done=0
# Scheduled crashes already in the logs (a reused --out folder) are not this run's.
controller_crashes=$(grep -c 'scheduled crash:' "$out/controller.log" 2>/dev/null || true); controller_crashes=${controller_crashes:-0}
monitor_crashes=$(grep -c 'scheduled crash:' "$out/monitor.log" 2>/dev/null || true); monitor_crashes=${monitor_crashes:-0}
controller_restart_at=""; controller_restart_args=(); monitor_restart_at=""; monitor_restart_args=()
# Wall-clock deadlines in microseconds (bash's EPOCHREALTIME).
now() { echo "${EPOCHREALTIME/[.,]/}"; }
# (awk converts only the delay: mawk's printf %d stops at 2³¹ − 1.)
later() { echo $(( $(now) + $(awk -v a="$1" 'BEGIN { printf "%.0f", a * 1e6 }') )); }
due() { [ -n "$1" ] && [ "$(now)" -ge "$1" ]; }
# The last "scheduled crash:" line of a log, if there are more of them than `seen`.
scheduled() { local n; n=$(grep -c 'scheduled crash:' "$1" 2>/dev/null || true); [ "${n:-0}" -gt "$2" ] && grep 'scheduled crash:' "$1" | tail -n 1; }
field() { sed -n "s/.*$1=\([^ ]*\).*/\1/p" <<< "$2"; }
while kill -0 "$plant" 2>/dev/null; do
    if [ "$monitor_done" = 0 ] && [ -z "$monitor_restart_at" ] && ! kill -0 "$monitor" 2>/dev/null; then
        mstatus=0; wait "$monitor" || mstatus=$?
        if line=$(scheduled "$out/monitor.log" "$monitor_crashes"); then
            monitor_crashes=$((monitor_crashes + 1))
            after=$(field restart_after_s "$line"); tick=$(sed -n 's/.* tick \([0-9]*\) .*/\1/p' <<< "$line")
            if [ "$after" = none ]; then
                echo "scripts/run.sh: monitor crashed as scheduled (tick $tick); not restarting" >&2; monitor_done=1
            else
                echo "scripts/run.sh: monitor crashed as scheduled (tick $tick); restart in $after s" >&2
                monitor_restart_at=$(later "$after"); monitor_restart_args=(--faults-done-through "$tick")
            fi
        # 0: finished; 2: refused its input (restarting would not help).
        elif [ "$mstatus" = 0 ] || [ "$mstatus" = 2 ] || [ "$monitor_restarts" -ge "$max_restarts" ]; then
            monitor_done=1
        else
            monitor_restarts=$((monitor_restarts + 1))
            echo "scripts/run.sh: monitor crashed; restart $monitor_restarts (it rejoins and logs the gap)" >&2
            monitor_restart_at=$(now); monitor_restart_args=(--faults-done-through "${tick:-0}")
        fi
    fi
    if due "$monitor_restart_at"; then
        monitor_restart_at=""; start_monitor "${monitor_restart_args[@]}"
    fi
    if [ "$controller_done" = 0 ] && [ -z "$controller_restart_at" ] && ! kill -0 "$controller_pid" 2>/dev/null; then
        if wait "$controller_pid"; then break; fi
        if line=$(scheduled "$out/controller.log" "$controller_crashes"); then
            controller_crashes=$((controller_crashes + 1))
            how=$(field restart "$line"); after=$(field restart_after_s "$line")
            if [ "$how" = none ]; then
                echo "scripts/run.sh: controller crashed as scheduled; not restarting (the plant's bus policy decides)" >&2
                controller_done=1
            else
                echo "scripts/run.sh: controller crashed as scheduled; $how restart in $after s" >&2
                controller_restart_at=$(later "$after"); controller_restart_args=(--restarted)
                [ "$how" = cold ] && controller_restart_args+=(--cold)
            fi
        elif [ "$restarts" -ge "$max_restarts" ]; then
            echo "scripts/run.sh: controller crashed $restarts times; not restarting" >&2
            controller_done=1
        else
            restarts=$((restarts + 1))
            echo "scripts/run.sh: controller crashed; warm restart $restarts" >&2
            controller_restart_at=$(now); controller_restart_args=(--restarted)
        fi
    fi
    if due "$controller_restart_at"; then
        controller_restart_at=""; start_controller "${controller_restart_args[@]}"
    fi
    sleep 0.02
done
set +e
wait "$plant"; status=$?
wait "$monitor" 2>/dev/null
wait "$controller_pid" 2>/dev/null
set -e
cat "$out/summary.json" 2>/dev/null || cat "$out/summary.stdout"
exit $status
