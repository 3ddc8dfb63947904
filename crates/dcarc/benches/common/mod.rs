//! What the dcarc benches share.

use std::hint::black_box;

/// Batches run for one candidate under `DCARC_BENCH_ONLY`.
pub const ONLY_BATCHES: usize = 1000;

/// Interleaved ("paired") timing for a noisy shared machine: every round
/// times one batch of each candidate back to back (order alternating between
/// rounds), so a load change hits all candidates alike; prints the median
/// time per step of each and the median [10 %, 90 %] of the per-round ratio
/// to the first candidate. Criterion's separate runs are the detailed
/// figures; these ratios are the ones to quote. `batch` is the number of
/// steps one call of a candidate performs.
///
/// With `DCARC_BENCH_ONLY=<label>/<candidate>` in the environment, runs
/// that one candidate for [`ONLY_BATCHES`] batches instead and prints
/// nothing: the hook `bench/instructions.sh` uses to count instructions per
/// step under callgrind (deterministic, unlike time on a shared machine).
pub fn paired(label: &str, batch: usize, cands: &mut [(&str, &mut dyn FnMut() -> f64)]) {
    if let Ok(only) = std::env::var("DCARC_BENCH_ONLY") {
        for c in cands.iter_mut() {
            if format!("{label}/{}", c.0) == only {
                for _ in 0..ONLY_BATCHES {
                    black_box((c.1)());
                }
            }
        }
        return;
    }
    const ROUNDS: usize = 301;
    let m = cands.len();
    let mut t = vec![vec![0.0f64; ROUNDS]; m];
    // Warm-up by time, not by count: on this VM the first ~0.1–0.5 s of a
    // process sometimes ran ≈ 1.6× slower for every candidate alike.
    let warm = std::time::Instant::now();
    while warm.elapsed() < std::time::Duration::from_millis(500) {
        for f in cands.iter_mut() {
            black_box((f.1)());
        }
    }
    for r in 0..ROUNDS {
        for j in 0..m {
            let i = if r % 2 == 0 { j } else { m - 1 - j };
            let start = std::time::Instant::now();
            black_box((cands[i].1)());
            t[i][r] = start.elapsed().as_secs_f64() * 1e9 / batch as f64;
        }
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        (v[v.len() / 2], v[v.len() / 10], v[v.len() * 9 / 10])
    };
    println!("paired/{label} ({ROUNDS} interleaved rounds of {batch} steps):");
    for i in 0..m {
        let mut ratio: Vec<f64> = (0..ROUNDS).map(|r| t[i][r] / t[0][r]).collect();
        let (tm, tlo, thi) = median(&mut t[i].clone());
        let (rm, rlo, rhi) = median(&mut ratio);
        println!(
            "paired/{label}/{:<32} {tm:8.2} ns/step [{tlo:.2} {thi:.2}]   ratio to {}: {rm:.3} [{rlo:.3} {rhi:.3}]",
            cands[i].0, cands[0].0
        );
    }
}
