//! Binomial coefficients and falling factorials, as `f64`, for the closed-form derivatives.

/// Binomial coefficient `C(n, k)` as `f64` (exact while it fits in 53 bits).
pub(super) fn binom(n: usize, k: usize) -> f64 {
    if k > n {
        return 0.0;
    }
    let k = k.min(n - k);
    let mut c = 1.0;
    for i in 0..k {
        c = c * (n - i) as f64 / (i + 1) as f64;
    }
    c
}

/// Falling factorial `(n)_i = n (n-1) … (n-i+1)`, zero when `i > n`.
pub(super) fn falling(n: usize, i: usize) -> f64 {
    if i > n {
        return 0.0;
    }
    (0..i).fold(1.0, |acc, j| acc * (n - j) as f64)
}
