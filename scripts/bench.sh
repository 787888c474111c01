#!/usr/bin/env bash
# Speed of the plant and of the closed loop, beside JSBSim's X-15 on the same machine.
#   scripts/bench.sh            # needs `pip install jsbsim` for the JSBSim rows
# Prints one table. JSBSim flies 160 s at 1/120 s through its Python module
# (scripts/bench/jsbsim_loop.py); the plant rows are the same 19,200 RK4 steps
# (flight/benches/rk4_steps.rs), through X15::step (the AVX2+FMA copy of the model where the
# CPU has them: what the plant flies) and through the portable copy; the closed-loop row is the
# paper scenario in one process through the simulation loop (sim::fly), plant + adaptive
# controller, 16,001 ticks at 0.01 s, no file (simbus/benches/closed_loop.rs); the DAVE-ML row
# is NESC check case 2 (a tumbling brick given as DAVE-ML) through the same loop, 6,001 ticks;
# the WGS-84 row is the closed-loop row over the rotating ellipsoid (paper-elevator-loss-wgs84);
# the F-16 rows pair NASA's F-16 under the paper's controller (f16-climb-elevator-loss, 12,001
# ticks) with JSBSim's own f16 under its FCS, 12,000 steps at the same dt, in the same run.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/simbus-target}"

plant_out=$(cargo bench -q -p flight --bench rk4_steps 2>/dev/null)
plant=$(echo "$plant_out" | awk '/^simbus_steps_per_s/ {print $2}')
portable=$(echo "$plant_out" | awk '/^simbus_portable_steps_per_s/ {print $2}')
wide=$(echo "$plant_out" | awk '/^simbus_step_is_wide/ {print $2}')
loop_out=$(cargo bench -q -p simbus --bench closed_loop 2>/dev/null)
loop=$(echo "$loop_out" | awk '/^closed_loop_steps_per_s/ {print $2}')
design=$(echo "$loop_out" | awk '/^schedule_design_s/ {print $2}')
data=$(echo "$loop_out" | awk '/^data_vehicle_steps_per_s/ {print $2}')
wgs84=$(echo "$loop_out" | awk '/^closed_loop_wgs84_steps_per_s/ {print $2}')
f16=$(echo "$loop_out" | awk '/^f16_closed_loop_steps_per_s/ {print $2}')
if python3 -c 'import jsbsim' 2>/dev/null; then
    jsb=$(python3 scripts/bench/jsbsim_loop.py | awk '/^jsbsim_steps_per_s/ {print $2}')
    jsb_f16=$(python3 scripts/bench/jsbsim_loop.py --aircraft f16 | awk '/^jsbsim_f16_steps_per_s/ {print $2}')
else
    jsb=""
    jsb_f16=""
    echo "note: python module jsbsim not found (pip install jsbsim); the ratio column is left empty" >&2
fi
ratio() { [ -n "$jsb" ] && printf '%.1fx' "$(echo "$1 / $jsb" | bc -l)" || printf -- '-'; }

printf '\n%-58s %12s %10s\n' "single thread" "steps/s" "vs JSBSim"
printf '%-58s %12s %10s\n' "----------------------------------------------------------" "-------" "---------"
[ -n "$jsb" ] && printf '%-58s %12.0f %10s\n' "JSBSim 1.3.3 X-15, Python module, FCS + autopilot" "$jsb" "1.0x"
if [ "$wide" = true ]; then
    printf '%-58s %12.0f %10s\n' "simbus plant: flight::X15, RK4, AVX2+FMA copy (target 10x)" "$plant" "$(ratio "$plant")"
    printf '%-58s %12.0f %10s\n' "simbus plant, portable x86-64 copy (a CPU without AVX2)" "$portable" "$(ratio "$portable")"
else
    printf '%-58s %12.0f %10s\n' "simbus plant: flight::X15, RK4, portable (target 10x)" "$plant" "$(ratio "$plant")"
fi
printf '%-58s %12.0f %10s\n' "simbus closed loop: plant + adaptive controller (target 5x)" "$loop" "$(ratio "$loop")"
printf '%-58s %12.0f %10s\n' "simbus closed loop over the rotating WGS-84 Earth" "$wgs84" "$(ratio "$wgs84")"
printf '%-58s %12.0f %10s\n' "simbus loop, DAVE-ML brick (NESC case 2), no controller" "$data" "$(ratio "$data")"
# The F-16 pair: each against JSBSim's own F-16, flown in the same run.
ratio_f16() { [ -n "$jsb_f16" ] && printf '%.1fx' "$(echo "$1 / $jsb_f16" | bc -l)" || printf -- '-'; }
[ -n "$jsb_f16" ] && printf '%-58s %12.0f %10s\n' "JSBSim 1.3.3 f16, Python module, its FCS (trimmed level)" "$jsb_f16" "1.0x (F-16)"
printf '%-58s %12.0f %10s\n' "simbus F-16 (DAVE-ML) + the paper's adaptive controller" "$f16" "$(ratio_f16 "$f16")"
printf '%-58s %12s\n' "schedule design, 53 operating points (s)" "$design"
printf 'load average: %s\n' "$(cut -d' ' -f1-3 /proc/loadavg)"
