#!/usr/bin/env bash
# The Python package's step and run() against Rust and the CLI, in one run.
#
#   bench/python/run.sh [bench.py options, e.g. --steps 20000 --reps 11]
#
# Builds, in release: the dcarc binary, the Rust side of the step timing
# (crates/dcarc-sim/examples/step_timing.rs) and the Python extension (into
# target/bench-python-venv, with bench/python/requirements.txt; the extension's
# own release profile, as `pip install ./python` builds it), then runs
# bench/python/bench.py. CARGO_TARGET_DIR, when set, holds all three builds. Results: target/bench-python/results.json and a table.
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$root"
venv="$root/target/bench-python-venv"
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
py="$venv/bin/python"
"$py" -m pip install --disable-pip-version-check --quiet -r bench/python/requirements.txt
cargo build --quiet --release -p dcarc-cli
cargo build --quiet --release -p dcarc-sim --example step_timing
PATH="$venv/bin:$PATH" "$py" -m pip install --disable-pip-version-check --quiet \
    --no-build-isolation --no-deps --force-reinstall ./python
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(date -u +%Y-%m-%dT%H:%MZ)"
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"
bin="${CARGO_TARGET_DIR:-$root/target}/release"
"$venv/bin/python" bench/python/bench.py --step-timing "$bin/examples/step_timing" \
    --cli "$bin/dcarc" "$@"
