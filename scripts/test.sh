#!/usr/bin/env bash
# The project's tests, on a fresh machine: installs what the tests need when it is missing (the
# Rerun viewer matching the SDK, the Python SDK and websocket-client from PyPI; Xvfb, Mesa's
# software Vulkan, Chromium and Slurm from Debian), then runs every test of the workspace.
#   scripts/test.sh [cargo test arguments]      # the README's test command; .ci/run is exactly it
# An install that fails is reported and the tests run anyway: only some tests need each, and
# they then fail saying what is missing.
set -uo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/simbus-target}"
sudo_=""; [ "$(id -u)" = 0 ] || sudo_="sudo"
apt_install() {
    $sudo_ apt-get install -y -q "$@" >/dev/null 2>&1 || { $sudo_ apt-get update -q >/dev/null 2>&1 && $sudo_ apt-get install -y -q "$@" >/dev/null 2>&1; }
}
if ! command -v rerun >/dev/null || [ "$(rerun --version 2>/dev/null | awk '{print $2}')" != "0.36.3" ]; then
    echo "scripts/test.sh: installing the Rerun viewer (pip install rerun-sdk==0.36.3)" >&2
    command -v python3 >/dev/null && python3 -m pip --version >/dev/null 2>&1 || apt_install python3 python3-pip
    python3 -m pip install -q rerun-sdk==0.36.3 2>/dev/null || python3 -m pip install -q --break-system-packages rerun-sdk==0.36.3 \
        || echo "scripts/test.sh: warning: could not install rerun-sdk==0.36.3; the viewer tests will fail" >&2
    hash -r
fi
# The Python SDK's tests and the Python controllers of the trio tests: the simbus package and
# iceoryx2's own Python binding (the same wire as the Rust crate), numpy for the paper's law.
if ! python3 -c 'import iceoryx2, numpy, importlib.metadata as m; assert m.version("iceoryx2") == "0.10.0"' 2>/dev/null; then
    echo "scripts/test.sh: installing the Python SDK (pip install ./python[numpy]: iceoryx2==0.10.0, numpy)" >&2
    command -v python3 >/dev/null && python3 -m pip --version >/dev/null 2>&1 || apt_install python3 python3-pip
    python3 -m pip install -q "./python[numpy]" 2>/dev/null || python3 -m pip install -q --break-system-packages "./python[numpy]" \
        || echo "scripts/test.sh: warning: could not install the Python SDK; the Python controller tests will fail" >&2
fi
# The installed SDK must be this checkout's: one of another checkout (an older bus root, another
# protocol) would fly the tests' controllers that import the installed package.
installed=$(cd / && python3 -c 'import pathlib, simbus; print(pathlib.Path(simbus.__file__).parent)' 2>/dev/null)
if [ -z "$installed" ] || ! diff -rq -x __pycache__ "$installed" python/simbus >/dev/null 2>&1; then
    echo "scripts/test.sh: installing this checkout's Python SDK (pip install ./python)" >&2
    python3 -m pip install -q --no-deps --force-reinstall ./python 2>/dev/null || python3 -m pip install -q --no-deps --force-reinstall --break-system-packages ./python \
        || echo "scripts/test.sh: warning: could not install the Python SDK; the Python controller tests will fail" >&2
fi
if ! command -v xvfb-run >/dev/null || ! ldconfig -p | grep -q libvulkan.so.1; then
    echo "scripts/test.sh: installing xvfb libvulkan1 mesa-vulkan-drivers" >&2
    apt_install xvfb libvulkan1 mesa-vulkan-drivers || echo "scripts/test.sh: warning: could not install xvfb and software Vulkan; the viewer test will fail" >&2
fi
# The web viewer's test opens it in headless Chromium, driven over DevTools by websocket-client.
if ! command -v chromium >/dev/null; then
    echo "scripts/test.sh: installing chromium" >&2
    DEBIAN_FRONTEND=noninteractive apt_install chromium || echo "scripts/test.sh: warning: could not install chromium; the web viewer's test will fail" >&2
fi
if ! python3 -c 'import websocket' 2>/dev/null; then
    echo "scripts/test.sh: installing websocket-client (pip)" >&2
    python3 -m pip install -q websocket-client 2>/dev/null || python3 -m pip install -q --break-system-packages websocket-client \
        || echo "scripts/test.sh: warning: could not install websocket-client; the web viewer's test will fail" >&2
fi
# The Slurm engine's tests start a one-node cluster (scripts/slurm-node.sh) from Debian's
# packages; the host name must resolve for its daemons.
if ! command -v sbatch >/dev/null || ! [ -x /usr/sbin/slurmctld ] || ! [ -x /usr/sbin/munged ]; then
    echo "scripts/test.sh: installing slurmctld slurmd slurm-client munge" >&2
    DEBIAN_FRONTEND=noninteractive apt_install --no-install-recommends slurmctld slurmd slurm-client munge \
        || echo "scripts/test.sh: warning: could not install Slurm; the Slurm engine's tests will fail" >&2
fi
if ! getent hosts "$(hostname -s)" >/dev/null; then
    echo "127.0.0.1 $(hostname -s)" | $sudo_ tee -a /etc/hosts >/dev/null
fi
# Cargo shares a target folder's artifacts between checkouts at different paths, and each test
# binary has its package's folder (where its fixtures are) compiled in: when this folder was last
# built from another checkout, the workspace's own crates are rebuilt (their dependencies, Rerun
# above all, are kept), so that no test reads another checkout's files.
stamp="$CARGO_TARGET_DIR/simbus-checkout"
if [ -f "$stamp" ] && [ "$(cat "$stamp")" != "$PWD" ]; then
    echo "scripts/test.sh: $CARGO_TARGET_DIR was last built from $(cat "$stamp"); rebuilding this checkout's crates" >&2
    members=$(cargo metadata -q --no-deps --format-version 1 | python3 -c 'import json, sys; print(" ".join("-p " + p["name"] for p in json.load(sys.stdin)["packages"]))')
    # shellcheck disable=SC2086
    cargo clean -q --release $members
fi
mkdir -p "$CARGO_TARGET_DIR" && echo "$PWD" > "$stamp"
# The test build reuses the main job's only if both resolve the same features for the crates they
# share (dev-dependencies can turn more on): monitor-proc's feature pins keep them equal; a crate
# that drifts is named here, as it would be built twice (Rerun's stack with it, often).
. scripts/packages.sh
features() { cargo tree -q --offline "$@" -f '{p} [{f}]' --prefix none 2>/dev/null | sed 's/ (\*)$//' | sort -u; }
# shellcheck disable=SC2046
drift=$(python3 - <(features $(printf -- '-p %s ' $MAIN_PACKAGES) -e normal,build) <(features --workspace -e normal,build,dev) <<'PY'
import sys
def read(path):
    variants = {}
    for line in open(path):
        if " [" in line:
            crate, features = line.rstrip("\n").rsplit(" [", 1)
            variants.setdefault(crate, set()).add(features)
    return variants
main, tests = read(sys.argv[1]), read(sys.argv[2])
print(" ".join(sorted(k.split(" ")[0] for k in main if k in tests and main[k] != tests[k])))
PY
)
[ -z "$drift" ] || echo "scripts/test.sh: warning: the test build turns on more features than the main job's for: $drift; it builds them (and what depends on them) again — pin them in monitor-proc/Cargo.toml" >&2
# In release, the profile the main job (scripts/run.sh) builds: the test command then shares
# every crate the main job built — Rerun's stack above all, the most of both builds — and the
# process tests spawn the binaries the main job runs. Every test binary runs even after one
# fails (--no-fail-fast), so one failure cannot hide the others' results. The last line totals
# every test binary's result (cargo's own last line is a doc-test binary's, often "0 passed",
# which would read as if nothing ran).
log=$(mktemp)
trap 'rm -f "$log"' EXIT
status=0
cargo test --release --workspace --no-fail-fast "$@" 2>&1 | tee "$log" || status=$?
total() { awk -v word="$1" '/^test result:/ {for (i = 1; i <= NF; i++) if ($(i+1) ~ "^" word) s += $i} END {print s + 0}' "$log"; }
tests="tests: $(total passed) passed, $(total failed) failed"
# The code reads one way (rustfmt.toml) and clippy finds nothing in it, tests included: checked
# on the whole workspace, in the release profile (its check build of the dependencies is the
# only one of its kind, ~2.5 min on two cores).
style=ok
if ! cargo fmt --all --check >/dev/null 2>&1; then
    echo "scripts/test.sh: rustfmt: these files are not formatted (run cargo fmt --all):" >&2
    cargo fmt --all --check 2>&1 | grep "^Diff in" | cut -d: -f1 | sort -u >&2
    style=failed status=1
fi
if ! cargo clippy --release -q --workspace --all-targets -- -D warnings; then
    echo "scripts/test.sh: clippy found the warnings above" >&2
    style=failed status=1
fi
echo "$tests; rustfmt and clippy: $style"
exit "$status"
