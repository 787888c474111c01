#!/usr/bin/env bash
# Start-up cost and throughput on this machine:
#   - the paper sweep (campaigns/paper-elevator-sweep.toml, 180 cases; lost cases end early) as
#     trios at 2 jobs, lean (no trajectories), paired round by round with the same sweep in one
#     process (--mode in-process), and where a trio case's time goes (its steps, its fixed cost);
#   - the trio sweep keeping each case's trajectory.csv;
#   - CASES full 160 s paper cases as trios at 1 and 2 jobs (how a case scales with the jobs);
#   - the sweep on a one-node Slurm (scripts/slurm-node.sh; --engine slurm, an array limit of 2)
#     beside the local engine at 2 jobs, trios and in one process, and Slurm's cost per case;
#   - the paper run in one process with its trajectory.csv written, ticks/s (the simbus bench),
#     beside JSBSim's X-15 (scripts/bench/jsbsim_loop.py; needs `pip install jsbsim`).
#   scripts/bench-campaign.sh [CASES]      # default 12
#   scripts/bench-campaign.sh --sweep      # the paired sweep and the case breakdown only
#   scripts/bench-campaign.sh --loop       # the last table only
#   scripts/bench-campaign.sh --slurm      # the Slurm table only
#   scripts/bench-campaign.sh --plan       # planning a 96,000-case grid only (listed, then into a folder)
# Each campaign row is a fresh campaign folder (nothing resumed), no Rerun recordings.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/simbus-target}"
loop_only=0; slurm_only=0; sweep_only=0; plan_only=0
case "${1:-}" in
    --plan) plan_only=1; shift ;;
    --loop) loop_only=1; shift ;;
    --sweep) sweep_only=1; shift ;;
    --slurm) slurm_only=1; shift ;;
esac
cases="${1:-12}"
cargo build -q --release -p simbus -p plant-proc -p controller-proc -p monitor-proc
bin="$CARGO_TARGET_DIR/release"
work=$(mktemp -d /tmp/simbus-bench-campaign.XXXXXX)
# The Slurm table's munged runs as the munge user: it must be able to enter the folder.
chmod 755 "$work"
cluster=""
cleanup() {
    [ -z "$cluster" ] || scripts/slurm-node.sh stop "$cluster"
    rm -rf "$work"
}
trap cleanup EXIT

# Cases per minute of a campaign run (what campaign.json says: the cases' own wall time).
rate() { # campaign out-dir extra-args...
    local c="$1" out="$2"; shift 2
    "$bin/simbus" campaign "$c" --out "$out" "$@" > /dev/null 2> "$out.log"
    python3 -c "import json,sys; m=json.load(open(sys.argv[1])); r=m['last_run']; print('%.1f %d %.1f' % (r['cases_per_minute'], m['cases'], r['wall_s']))" "$out/campaign.json"
}
row() { printf '%-64s %7s %9s %12s %10s\n' "$@"; }
# The in-process loop beside JSBSim, paired: three rounds of (simbus's 5 runs, JSBSim's 5 runs)
# back to back, so a change in the machine's load shows in both sides of a round's ratio.
loop_table() {
    local rounds=3 jsb csv bare loop ratios=()
    if ! python3 -c 'import jsbsim' 2>/dev/null; then
        echo "note: python module jsbsim not found (pip install jsbsim): no JSBSim rows" >&2
    fi
    cargo bench -q -p simbus --bench closed_loop --no-run 2>/dev/null
    printf '%-46s %14s %14s %14s %9s\n' "one process, the paper run (16,001 ticks)" "JSBSim steps/s" "simbus + CSV" "simbus, no file" "CSV/JSBSim"
    for round in $(seq "$rounds"); do
        loop=$(cargo bench -q -p simbus --bench closed_loop 2>/dev/null)
        csv=$(echo "$loop" | awk '/^closed_loop_csv_steps_per_s/ {print $2}')
        bare=$(echo "$loop" | awk '/^closed_loop_steps_per_s/ {print $2}')
        jsb=$(python3 scripts/bench/jsbsim_loop.py --bare 2>/dev/null | awk '/^jsbsim_steps_per_s/ {print $2}' || true)
        local r="-"
        [ -n "$jsb" ] && r=$(printf '%.2fx' "$(echo "$csv / $jsb" | bc -l)") && ratios+=("${r%x}")
        printf '%-46s %14s %14s %14s %9s\n' "round $round" "${jsb:--}" "$csv" "$bare" "$r"
    done
    if [ "${#ratios[@]}" -gt 0 ]; then
        printf '%-46s %14s %14s %14s %9s\n' "median of the rounds' ratios (target >= 3x)" "" "" "" \
            "$(printf '%s\n' "${ratios[@]}" | sort -g | awk '{a[NR]=$1} END {printf "%.2fx", a[int((NR+1)/2)]}')"
    fi
    echo "(JSBSim 1.3.3's X-15 through its Python module, FCS, no autopilot, dt 1/120 s; simbus: plant +"
    echo " adaptive controller, dt 0.01 s, trajectory.csv formatted and written on the sink's thread)"
    printf 'cores: %s, load average: %s\n' "$(nproc)" "$(cut -d' ' -f1-3 /proc/loadavg)"
}
# The same sweep through the local engine and a one-node Slurm at the same concurrency (2 cases
# at once: the node's 2 CPUs, the array's limit). Slurm's cost per case is the extra core-time a
# case takes: (its wall − the local wall) × 2 / cases.
slurm_table() {
    cluster="$work/cluster"
    scripts/slurm-node.sh start "$cluster" > /dev/null
    export SLURM_CONF="$cluster/slurm.conf"
    local r n w lr lw
    row "paper sweep (180 cases), 2 at once" "cases" "wall s" "cases/min" "per case"
    row "----------------------------------------------------------------" "-----" "------" "---------" "--------"
    for mode in trio in-process; do
        read -r lr n lw < <(rate "$sweep" "$work/s-local-$mode" --jobs 2 --lean --mode "$mode")
        row "$mode, local engine" "$n" "$lw" "$lr" ""
        read -r r n w < <(rate "$sweep" "$work/s-slurm-$mode" --engine slurm --jobs 2 --lean --mode "$mode")
        row "$mode, Slurm engine (Slurm's cost per case below)" "$n" "$w" "$r" "$(printf '%.0f ms' "$(echo "($w - $lw) * 2 / $n * 1000" | bc -l)")"
        cmp -s "$work/s-local-$mode/campaign.csv" "$work/s-slurm-$mode/campaign.csv" \
            || echo "bench-campaign: the Slurm and local campaign.csv differ ($mode)" >&2
    done
    echo "(Slurm $(sinfo -V | awk '{print $2}') on this machine, one node of $(nproc) CPUs: SchedulerParameters=batch_sched_delay=0, Epilog=/bin/true)"
}
sweep=campaigns/paper-elevator-sweep.toml
# Planning a grid near the largest a campaign takes: 3 controllers × 200 × 160 values.
plan_table() {
    python3 - "$work/big.toml" "$PWD/scenarios/paper-elevator-channel-loss.toml" <<'PY'
import sys
values = lambda n, a, b: "[" + ", ".join(repr(round(a + (b - a) * i / (n - 1), 6)) for i in range(n)) + "]"
open(sys.argv[1], "w").write(f'''name = "big"
base = "{sys.argv[2]}"
controllers = ["nominal", "adaptive", "adaptive-only"]
[[parameter]]
name = "lambda_e"
set = "fault[0].lambda[1]"
values = {values(200, 0.1, 1.0)}
[[parameter]]
name = "fault_time_s"
set = "fault[0].start_s"
values = {values(160, 10.0, 60.0)}
''')
PY
    local t0 t1 t2
    t0=$(date +%s.%N)
    "$bin/simbus" plan "$work/big.toml" > "$work/big.list"
    t1=$(date +%s.%N)
    "$bin/simbus" plan "$work/big.toml" --out "$work/big" > /dev/null
    t2=$(date +%s.%N)
    printf '%-46s %8s %10s\n' "simbus plan, a 96,000-case grid" "cases" "wall s"
    printf '%-46s %8s %10.1f\n' "listed" "$(($(wc -l < "$work/big.list") - 1))" "$(awk -v a="$t0" -v b="$t1" 'BEGIN {print b - a}')"
    printf '%-46s %8s %10.1f\n' "planned into a folder (scenarios, plan.json)" "$(ls "$work/big/plan" | wc -l)" "$(awk -v a="$t1" -v b="$t2" 'BEGIN {print b - a}')"
}
if [ "$plan_only" = 1 ]; then plan_table; exit 0; fi
if [ "$loop_only" = 1 ]; then loop_table; exit 0; fi
if [ "$slurm_only" = 1 ]; then slurm_table; exit 0; fi

# The trio sweep paired with the in-process sweep, round by round: the machine's speed moves
# between days (and minutes), and the ratio of the two moves less than either.
rounds=3
printf '%-46s %12s %16s %8s\n' "paper sweep (180 cases), 2 jobs, lean" "trio /min" "in-process /min" "ratio"
trio_rates=(); ratios=()
for round in $(seq "$rounds"); do
    rm -rf "$work/lean" "$work/inproc"
    trace="$work/trace$round"; mkdir -p "$trace"
    read -r r n w < <(SIMBUS_TRACE="$trace" rate "$sweep" "$work/lean" --jobs 2 --lean)
    read -r ri ni wi < <(rate "$sweep" "$work/inproc" --jobs 2 --lean --mode in-process)
    ratio=$(echo "$r / $ri" | bc -l)
    trio_rates+=("$r"); ratios+=("$ratio")
    printf '%-46s %12s %16s %8.3f\n' "round $round" "$r" "$ri" "$ratio"
    cmp -s "$work/lean/campaign.csv" "$work/inproc/campaign.csv" || echo "bench-campaign: the in-process and trio campaign.csv differ" >&2
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
printf '%-46s %12s %16s %8.3f\n' "median (target: trio >= 450)" "$(median "${trio_rates[@]}")" "" "$(median "${ratios[@]}")"
echo "(the in-process and trio sweeps give the same campaign.csv unless said above)"
echo
echo "Where a trio case's time goes (the median round's trace, shared::trace; target: fixed cost <= 60 ms):"
best=1; for round in $(seq "$rounds"); do [ "${trio_rates[$((round - 1))]}" = "$(median "${trio_rates[@]}")" ] && best=$round; done
python3 scripts/bench/case_phases.py "$work/trace$best"
echo
if [ "$sweep_only" = 1 ]; then exit 0; fi
row "campaign" "cases" "wall s" "cases/min" "target"
row "----------------------------------------------------------------" "-----" "------" "---------" "------"
read -r r n w < <(rate "$sweep" "$work/kept" --jobs 2)
row "paper sweep, trios, 2 jobs, each trajectory.csv kept (22 MB)" "$n" "$w" "$r" ""

values=$(awk -v n="$cases" 'BEGIN { for (i = 0; i < n; i++) printf "%s%.2f", (i ? ", " : ""), 1.0 - 0.05 * i }')
cat > "$work/full.toml" <<TOML
name = "bench"
base = "$PWD/scenarios/paper-elevator-channel-loss.toml"
controllers = ["adaptive"]
[[parameter]]
name = "lambda_e"
set = "fault[0].lambda[1]"
values = [$values]
TOML
for jobs in 1 2; do
    read -r r n w < <(rate "$work/full.toml" "$work/full$jobs" --jobs "$jobs" --lean)
    row "full 160 s paper cases, trios, $jobs job$([ "$jobs" = 1 ] || echo s), lean" "$n" "$w" "$r" ""
done

echo
slurm_table
echo
loop_table
