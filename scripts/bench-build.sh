#!/usr/bin/env bash
# What Rerun's web viewer costs the build: monitor-proc built in release from an empty target
# folder without its `web` feature and with it (the default), one after the other.
#   scripts/bench-build.sh [TARGET_DIR]     # default: a fresh temporary folder, removed after
# Prints one table: wall time, compile time summed over crates (cargo --timings), crates built,
# and the monitor-proc binary's size. About half an hour on two cores; build nothing else
# meanwhile. The crates only the web build has are listed under the table.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -ge 1 ]; then target=$1; own_target=""; else target=$(mktemp -d); own_target=$target; fi
export CARGO_TARGET_DIR="$target"
report=$(mktemp -d)
trap 'rm -rf "$report" $own_target' EXIT

build() {  # NAME CARGO-ARGS...
    local name=$1; shift
    rm -rf "$target"
    local start=$SECONDS
    cargo build -q --release -p monitor-proc --timings "$@"
    cp "$target/cargo-timings/cargo-timing.html" "$report/$name.html"
    echo "$name $((SECONDS - start)) $(stat -c %s "$target/release/monitor-proc")" >> "$report/rows"
}
build without --no-default-features
build with

python3 - "$report" <<'EOF'
import json, re, sys
report = sys.argv[1]
def units(name):
    html = open(f"{report}/{name}.html").read()
    data = json.loads(re.search(r"const UNIT_DATA = (\[.*?\]);\n", html, re.S).group(1))
    out = {}
    for u in data:
        key = (u["name"], u.get("version"), u.get("target", ""))
        out[key] = out.get(key, 0.0) + u["duration"]
    return out
rows = {line.split()[0]: line.split()[1:] for line in open(f"{report}/rows")}
print(f"{'monitor-proc (release, from scratch)':<38} {'wall s':>8} {'compile s':>10} {'units':>6} {'binary MB':>10}")
built = {}
for name in ("without", "with"):
    u = built[name] = units(name)
    wall, size = float(rows[name][0]), int(rows[name][1])
    label = "without the web viewer" if name == "without" else "with it (the default)"
    print(f"{label:<38} {wall:>8.0f} {sum(u.values()):>10.0f} {len(u):>6} {size / 1e6:>10.0f}")
extra = {k: v for k, v in built["with"].items() if k not in built["without"]}
print(f"\nonly in the web build: {len(extra)} units, {sum(extra.values()):.1f} s of compile time")
for (name, version, target), s in sorted(extra.items(), key=lambda kv: -kv[1]):
    print(f"  {name} {version}{target}: {s:.1f} s")
EOF
