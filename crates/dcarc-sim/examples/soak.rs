//! Long soak run of the sampled-data DCARC loop (docs/RELIABILITY.md):
//!
//! ```text
//! cargo run --release -p dcarc-sim --example soak -- [STEPS] [SEED]
//! ```
//!
//! `STEPS` defaults to 10⁸ (10⁵ s of plant time at 1 kHz), `SEED` to 42.
//! Prints the report as JSON-like text and exits non-zero if θ̂ left its
//! box, a non-finite value or a fault appeared, or the last quarter's RMS
//! tracking error is more than 1.5× the second quarter's (or vice versa).

#[path = "../tests/support/soak.rs"]
mod soak;

use std::process::ExitCode;

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let steps: u64 = match args.next().map(|s| s.replace('_', "").parse()) {
        None => 100_000_000,
        Some(Ok(n)) => n,
        Some(Err(e)) => {
            eprintln!("usage: soak [STEPS] [SEED]: STEPS: {e}");
            return ExitCode::from(2);
        }
    };
    let seed: u64 = match args.next().map(|s| s.parse()) {
        None => 42,
        Some(Ok(n)) => n,
        Some(Err(e)) => {
            eprintln!("usage: soak [STEPS] [SEED]: SEED: {e}");
            return ExitCode::from(2);
        }
    };
    let start = std::time::Instant::now();
    let r = soak::soak(steps, seed, |k| {
        eprintln!(
            "  {k:>12} steps ({:.1} %), {:.0} s",
            100.0 * k as f64 / steps as f64,
            start.elapsed().as_secs_f64()
        )
    });
    let wall = start.elapsed().as_secs_f64();
    println!("{r:#?}");
    println!(
        "wall time {wall:.1} s, {:.1} ns per step",
        1e9 * wall / steps as f64
    );
    let [_, q2, _, q4] = r.rms_quarter;
    let steady = q4 <= 1.5 * q2 && q2 <= 1.5 * q4;
    let ok = r.non_finite == 0 && r.out_of_box == 0 && r.faults == 0 && steady;
    println!("{}", if ok { "PASS" } else { "FAIL" });
    if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}
