//! Soak: 10⁶ sampled-mode controller steps (1000 s at 1 kHz) under noise,
//! quantisation and a disturbance. θ̂ stays in its box at every step, no
//! non-finite value appears, no step faults, and the tracking error stays at
//! its steady level: the RMS over the last quarter is within a factor of the
//! RMS over the second quarter. The 10⁸-step version is the example
//! `cargo run --release -p dcarc-sim --example soak -- 100000000`
//! (docs/RELIABILITY.md).

#[path = "support/soak.rs"]
mod soak;

#[test]
fn one_million_sampled_steps_stay_bounded_finite_and_steady() {
    let start = std::time::Instant::now();
    let r = soak::soak(1_000_000, 42, |_| {});
    eprintln!("soak 1e6 steps in {:.2?}: {r:?}", start.elapsed());
    assert_eq!(r.non_finite, 0, "{r:?}");
    assert_eq!(r.out_of_box, 0, "{r:?}");
    assert_eq!(r.faults, 0, "{r:?}");
    // Steady level: no drift of the error between the second and the last quarter.
    let [_, q2, _, q4] = r.rms_quarter;
    assert!(q2 > 0.0 && q4 > 0.0);
    assert!(
        q4 <= 1.5 * q2 && q2 <= 1.5 * q4,
        "RMS e: second quarter {q2:.3e}, last quarter {q4:.3e}"
    );
    // And that level is the designed one: within the Theorem 2 final bound
    // √(ε/k) (a continuous-time bound; sampling and noise add little here).
    assert!(
        r.max_quarter[1] <= r.predicted_final_bound && r.max_quarter[3] <= r.predicted_final_bound,
        "max |e| per quarter {:?} vs √(ε/k) = {:.3e}",
        r.max_quarter,
        r.predicted_final_bound
    );
}

/// The soak loop is deterministic: the same seed gives the same bits.
#[test]
fn the_soak_loop_is_bit_reproducible() {
    let a = soak::soak(20_000, 7, |_| {});
    let b = soak::soak(20_000, 7, |_| {});
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
    let c = soak::soak(20_000, 8, |_| {});
    assert_ne!(a.rms_quarter, c.rms_quarter, "the seed has an effect");
}
