//! Fuzz target: arbitrary bytes → UTF-8 → `siso::Scenario::from_toml_str` (read the
//! document's kind, parse and resolve a single-input scenario) → `Setup::new` (design) → a short simulation. The only acceptable outcomes are `Ok`
//! or a clean error; a panic, an abort, a hang or an out-of-memory is a bug.
//!
//! Run (nightly): `cargo +nightly fuzz run scenario fuzz/corpus/scenario examples`
//! — see docs/RELIABILITY.md.
#![no_main]

use dcarc_sim::siso::{simulate, Recording, Scenario, Setup};
use libfuzzer_sys::fuzz_target;

#[path = "../../crates/dcarc-sim/tests/support/budget.rs"]
mod budget;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let scenario = match Scenario::from_toml_str(text) {
        Ok(s) => s,
        Err(e) => {
            // The message must be printable (no panic in Display).
            let _ = e.to_string();
            return;
        }
    };
    // The design of the scenario as written: what `dcarc design`/`dcarc run` do.
    if let Err(e) = Setup::new(&scenario) {
        let _ = e.to_string();
        return;
    }
    // A short run of the same scenario under the time budget.
    let short = budget::budgeted(&scenario);
    let setup = match Setup::new(&short) {
        Ok(s) => s,
        Err(e) => {
            let _ = e.to_string();
            return;
        }
    };
    let mut rec = Recording::default();
    match simulate(&setup, &mut rec) {
        Ok(summary) => {
            let _ = summary.metrics.rms_e;
        }
        Err(e) => {
            let _ = e.to_string();
        }
    }
    // Rows recorded before any stop are complete and hold the true state.
    for w in rec.t().windows(2) {
        assert!(w[0] <= w[1], "time went backwards: {w:?}");
    }
    assert!(
        rec.y().iter().all(|v| v.is_finite()),
        "non-finite state logged"
    );
    for col in rec.theta_hats() {
        assert_eq!(col.len(), rec.t().len(), "incomplete row");
    }
});
