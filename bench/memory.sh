#!/usr/bin/env bash
# Peak resident memory of a 10^7-sample `dcarc run` (target: < 50 MB).
#
#   bench/memory.sh [--table] [--output-interval S]
#
# Writes a sampled first-order DCARC scenario (T_s = 1e-4 s for 1000 s =
# 10^7 samples, 1 RK4 sub-step, rows every 0.1 s = 10^4 rows) into a temp
# dir, runs the release CLI on it under /usr/bin/time -v and prints the peak
# resident set size. `--table` tabulates phi_d off-line for the whole run
# (10^7 x 4 doubles: expect ~320 MB more — the table is held in memory).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
phi_d="online"
interval="0.1"
while [ $# -gt 0 ]; do
    case "$1" in
        --table) phi_d="table" ;;
        --output-interval) interval="$2"; shift ;;
        *) echo "unknown argument $1" >&2; exit 2 ;;
    esac
    shift
done
if [ ! -x /usr/bin/time ]; then
    (apt-get install -y time >/dev/null 2>&1 || { apt-get update >/dev/null && apt-get install -y time >/dev/null; })
fi
cargo build --quiet --release -p dcarc-cli
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
cat > "$tmp/memory.toml" <<TOML
name = "memory_1e7_samples"
description = "10^7 samples at 10 kHz, rows every ${interval} s"

[plant]
order = 1
regressor = [
    { kind = "constant" },
    { kind = "sin", omega = 2.0 },
    { kind = "tanh", c = 0.05 },
    { kind = "signed_square" },
]
theta = [0.5, 1.0, -0.8, -0.3]
theta_min = [-1.0, 0.0, -2.0, -1.0]
theta_max = [1.0, 2.0, 0.0, 0.5]
x0 = [0.3]
disturbance = { kind = "sinusoid", amplitude = 0.2, frequency_hz = 2.0 }

[reference]
kind = "sinusoids"
terms = [
    { amplitude = 1.0, frequency_hz = 0.25 },
    { amplitude = 0.3, frequency_hz = 0.7, phase_rad = 1.0 },
]

[controller]
law = "dcarc"
k = 10.0
epsilon = 0.005
gamma = [20.0, 20.0, 20.0, 20.0]
delta_phi = "catalogue"
phi_d = "${phi_d}"

[simulation]
mode = "sampled"
sample_period = 1e-4
substeps = 1
t_end = 1000.0
output_interval = ${interval}
TOML
/usr/bin/time -v "$root/target/release/dcarc" run "$tmp/memory.toml" --out "$tmp/out" --quiet 2> "$tmp/time.txt"
rss_kb="$(grep 'Maximum resident set size' "$tmp/time.txt" | awk '{print $NF}')"
wall="$(grep 'Elapsed (wall clock)' "$tmp/time.txt" | awk '{print $NF}')"
rows="$(($(wc -l < "$tmp/out/trajectory.csv") - 1))"
csv_mb="$(du -m "$tmp/out/trajectory.csv" | cut -f1)"
echo "samples: 10000000, phi_d: ${phi_d}, output_interval: ${interval} s, rows in trajectory.csv: ${rows} (${csv_mb} MB)"
echo "wall time: ${wall}"
echo "peak RSS: $((rss_kb / 1024)) MB (${rss_kb} kB); target < 50 MB: $([ "$rss_kb" -lt 51200 ] && echo met || echo MISSED)"
