#!/usr/bin/env bash
# dcarc against scipy and python-control, side by side, in one run.
#
#   bench/peers/run.sh [--reps N]
#
# Creates target/peers-venv (once), installs bench/peers/requirements.txt,
# builds the dcarc side (crates/dcarc-sim/examples/peer_case.rs) in release,
# and runs bench/peers/peers.py, which times the simulation call of each side
# (imports and start-up excluded), counts rhs evaluations, and compares the
# trajectories. Results: target/peers/results.json and a table on stdout.
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$root"
venv="$root/target/peers-venv"
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
"$venv/bin/pip" install --quiet --disable-pip-version-check -r bench/peers/requirements.txt
cargo build --quiet --release -p dcarc-sim --example peer_case
bin="$root/target/release/examples/peer_case"
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(date -u +%Y-%m-%dT%H:%MZ)"
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"
"$venv/bin/python" bench/peers/peers.py "$bin" "$root/target/peers" "$@"
