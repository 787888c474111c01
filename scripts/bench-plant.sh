#!/usr/bin/env bash
# Full-model RK4 steps per second, this model beside JSBSim's X-15 on the same machine.
#   scripts/bench-plant.sh            # needs `pip install jsbsim` for the JSBSim column
# Prints one table. The JSBSim loop is 160 s at 1/120 s through its Python module
# (scripts/bench/jsbsim_loop.py); ours is the same 19,200 steps (flight/benches/rk4_steps.rs).
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/simbus-target}"

ours=$(cargo bench -q -p flight --bench rk4_steps 2>/dev/null | awk '/^simbus_steps_per_s/ {print $2}')
if python3 -c 'import jsbsim' 2>/dev/null; then
    jsb=$(python3 scripts/bench/jsbsim_loop.py | awk '/^jsbsim_steps_per_s/ {print $2}')
else
    jsb=""
    echo "note: python module jsbsim not found (pip install jsbsim); JSBSim column left empty" >&2
fi

printf '\n%-44s %14s %10s\n' "model (single thread, 160 s at 1/120 s)" "steps/s" "vs JSBSim"
printf '%-44s %14s %10s\n' "--------------------------------------------" "-------" "---------"
if [ -n "$jsb" ]; then
    printf '%-44s %14.0f %10s\n' "JSBSim 1.3.3 X-15 (Python module, FCS on)" "$jsb" "1.0x"
    printf '%-44s %14.0f %9.1fx\n' "simbus flight::X15 (RK4, full model)" "$ours" "$(echo "$ours / $jsb" | bc -l)"
else
    printf '%-44s %14.0f %10s\n' "simbus flight::X15 (RK4, full model)" "$ours" "-"
fi
printf 'load average: %s\n' "$(cut -d' ' -f1-3 /proc/loadavg)"
