//! Tests of the references: derivatives against finite differences and by hand, boundary
//! and continuity properties, periodicity, and the specs' parsing and validation.

use super::binomial::binom;
use super::*;
use approx::assert_relative_eq;

const MAXD: usize = 8;

/// Central difference of out[k] gives out[k+1]; checks orders 0..=5.
fn check_fd(r: &dyn Reference, ts: &[f64], h: f64, rel: f64) {
    let mut lo = [0.0; MAXD];
    let mut hi = [0.0; MAXD];
    let mut mid = [0.0; MAXD];
    for &t in ts {
        r.eval(t, &mut mid);
        r.eval(t - h, &mut lo);
        r.eval(t + h, &mut hi);
        for k in 0..=5 {
            let fd = (hi[k] - lo[k]) / (2.0 * h);
            let scale = 1.0 + mid[k + 1].abs() + mid[k].abs();
            assert!(
                (fd - mid[k + 1]).abs() <= rel * scale,
                "t={t} k={k}: fd={fd} exact={}",
                mid[k + 1]
            );
        }
    }
}

#[test]
fn sinusoids_match_finite_differences() {
    let r = Sinusoids {
        offset: 0.3,
        terms: vec![
            SineTerm {
                amplitude: 1.0,
                frequency_hz: 0.5,
                phase_rad: 0.2,
            },
            SineTerm {
                amplitude: -0.4,
                frequency_hz: 1.3,
                phase_rad: -1.0,
            },
        ],
    };
    check_fd(&r, &[0.0, 0.37, 1.9, 4.2], 1e-5, 1e-6);
    let mut out = [0.0; 3];
    r.eval(0.0, &mut out);
    // y(0) = 0.3 + sin(0.2) − 0.4 sin(−1).
    assert_relative_eq!(
        out[0],
        0.3 + 0.2f64.sin() - 0.4 * (-1.0f64).sin(),
        epsilon = 1e-15
    );
}

#[test]
fn quintic_by_hand() {
    let r = PointToPoint {
        y0: 1.0,
        y1: 3.0,
        t0: 1.0,
        duration: 2.0,
        smoothness: 2,
        return_after: None,
    };
    let mut out = [0.0; 7];
    // t = 2 → s = 0.5: p = 10/8 − 15/16 + 6/32 = 0.5, y = 1 + 2·0.5 = 2.
    // p'(s) = 30s² − 60s³ + 30s⁴ = 30/4 − 60/8 + 30/16 = 1.875;
    // ẏ = 2 · 1.875 / 2 = 1.875.
    // p''(s) = 60s − 180s² + 120s³ = 30 − 45 + 15 = 0 → ÿ = 0.
    // p'''(s) = 60 − 360s + 360s² = 60 − 180 + 90 = −30 → y⁽³⁾ = 2·(−30)/8 = −7.5.
    // p⁽⁴⁾ = −360 + 720 s = 0; p⁽⁵⁾ = 720 → y⁽⁵⁾ = 2·720/32 = 45; p⁽⁶⁾ = 0.
    r.eval(2.0, &mut out);
    let expect = [2.0, 1.875, 0.0, -7.5, 0.0, 45.0, 0.0];
    for (o, e) in out.iter().zip(expect) {
        assert_relative_eq!(*o, e, epsilon = 1e-12);
    }
    // s = 0.25: p = 10/64 − 15/256 + 6/1024 = 0.103515625.
    r.eval(1.5, &mut out);
    assert_relative_eq!(out[0], 1.0 + 2.0 * 0.103515625, epsilon = 1e-14);
    r.eval(0.0, &mut out);
    assert_eq!(out, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    r.eval(10.0, &mut out);
    assert_eq!(out, [3.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
}

#[test]
fn point_to_point_boundary_derivatives_vanish() {
    for r in 0..=8 {
        for k in 1..=r {
            assert!(PointToPoint::poly_derivative(r, k, 0.0).abs() < 1e-9);
            assert!(PointToPoint::poly_derivative(r, k, 1.0).abs() < 1e-6 * binom(2 * r + 1, r));
        }
        assert_relative_eq!(
            PointToPoint::poly_derivative(r, 0, 1.0),
            1.0,
            epsilon = 1e-12
        );
        // Symmetry p(s) + p(1−s) = 1.
        assert_relative_eq!(
            PointToPoint::poly_derivative(r, 0, 0.3) + PointToPoint::poly_derivative(r, 0, 0.7),
            1.0,
            epsilon = 1e-12
        );
    }
}

#[test]
fn point_to_point_matches_finite_differences() {
    for smoothness in [2, 4, 7] {
        let r = PointToPoint {
            y0: -1.0,
            y1: 2.0,
            t0: 0.5,
            duration: 1.5,
            smoothness,
            return_after: Some(0.7),
        };
        // Interior points of both moves and of the dwells (second and third period too).
        let ts = [0.6, 1.1, 1.9, 2.5, 3.1, 4.0, 5.2, 7.35, 9.55];
        check_fd(&r, &ts, 1e-5, 1e-5);
    }
}

#[test]
fn point_to_point_return_is_periodic_and_continuous() {
    let r = PointToPoint {
        y0: 0.0,
        y1: 1.0,
        t0: 0.0,
        duration: 1.0,
        smoothness: 3,
        return_after: Some(0.5),
    };
    let period = 3.0;
    let mut a = [0.0; 4];
    let mut b = [0.0; 4];
    for t in [0.2, 1.2, 1.7, 2.3] {
        r.eval(t, &mut a);
        r.eval(t + 2.0 * period, &mut b);
        for k in 0..4 {
            assert_relative_eq!(a[k], b[k], epsilon = 1e-9);
        }
    }
    // Derivatives 0..=3 continuous at the switching instants.
    for ts in [1.0, 1.5, 2.5, 3.0] {
        r.eval(ts - 1e-9, &mut a);
        r.eval(ts + 1e-9, &mut b);
        for k in 0..4 {
            assert!((a[k] - b[k]).abs() < 1e-6, "t={ts} k={k}");
        }
    }
}

fn fsq(order: usize) -> FilteredSquare {
    FilteredSquare {
        offset: 0.5,
        amplitude: 1.2,
        period: 2.0,
        omega: 6.0,
        order,
    }
}

#[test]
fn filtered_square_matches_finite_differences() {
    for order in [1, 3, 6, 8] {
        let r = fsq(order);
        // Avoid the switching instants (multiples of 1.0) by more than h.
        let ts = [0.05, 0.4, 0.99, 1.01, 1.6, 2.3, 7.77, 40.5];
        check_fd(&r, &ts, 1e-6, 2e-5);
    }
}

/// Integrates the chain ẋ_1 = ω(c(t) − x_1), ẋ_i = ω(x_{i−1} − x_i) with RK4.
fn simulate_filter(f: &FilteredSquare, t_end: f64, h: f64) -> Vec<f64> {
    let r = f.order;
    let half = f.period / 2.0;
    let command = |t: f64| {
        if ((t / half).floor() as i64) % 2 == 0 {
            f.offset + f.amplitude
        } else {
            f.offset - f.amplitude
        }
    };
    let rhs = |t: f64, x: &[f64], dx: &mut [f64], c: f64| {
        let _ = t;
        dx[0] = f.omega * (c - x[0]);
        for i in 1..r {
            dx[i] = f.omega * (x[i - 1] - x[i]);
        }
    };
    let mut x = vec![f.offset; r];
    let n = (t_end / h).round() as usize;
    let (mut k1, mut k2, mut k3, mut k4, mut tmp) = (
        vec![0.0; r],
        vec![0.0; r],
        vec![0.0; r],
        vec![0.0; r],
        vec![0.0; r],
    );
    for i in 0..n {
        let t = i as f64 * h;
        // Steps are aligned with the switching instants; hold the command of this interval.
        let c = command(t + 0.5 * h);
        rhs(t, &x, &mut k1, c);
        for j in 0..r {
            tmp[j] = x[j] + 0.5 * h * k1[j];
        }
        rhs(t, &tmp, &mut k2, c);
        for j in 0..r {
            tmp[j] = x[j] + 0.5 * h * k2[j];
        }
        rhs(t, &tmp, &mut k3, c);
        for j in 0..r {
            tmp[j] = x[j] + h * k3[j];
        }
        rhs(t, &tmp, &mut k4, c);
        for j in 0..r {
            x[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
    }
    x
}

#[test]
fn filtered_square_closed_form_matches_ode() {
    for order in [1, 2, 4, 7] {
        let f = fsq(order);
        for t_end in [0.5, 1.0, 1.75, 3.3, 6.0] {
            let x = simulate_filter(&f, t_end, 1e-3);
            let mut out = [0.0; 1];
            f.eval(t_end, &mut out);
            assert!(
                (x[order - 1] - out[0]).abs() < 1e-9,
                "order {order} t {t_end}: ode {} closed {}",
                x[order - 1],
                out[0]
            );
        }
    }
}

#[test]
fn filtered_square_continuity_up_to_order_minus_one() {
    let f = fsq(4);
    let mut a = [0.0; 6];
    let mut b = [0.0; 6];
    for ts in [0.0, 1.0, 2.0, 5.0] {
        f.eval(ts - 1e-10, &mut a);
        f.eval(ts, &mut b);
        for k in 0..4 {
            assert!(
                (a[k] - b[k]).abs() < 1e-5 * 6f64.powi(k as i32),
                "t={ts} k={k}"
            );
        }
        // The r-th derivative jumps by a_j ω^r.
        let aj = if ts == 0.0 {
            1.2
        } else if (ts as i64) % 2 == 1 {
            -2.4
        } else {
            2.4
        };
        assert_relative_eq!(b[4] - a[4], aj * 6f64.powi(4), max_relative = 1e-6);
    }
    // At rest before t = 0.
    f.eval(-1.0, &mut a);
    assert_eq!(a, [0.5, 0.0, 0.0, 0.0, 0.0, 0.0]);
}

#[test]
fn filtered_square_long_horizon_is_periodic() {
    let f = fsq(5);
    let mut a = [0.0; 6];
    let mut b = [0.0; 6];
    f.eval(20.3, &mut a);
    f.eval(2000.3, &mut b);
    for k in 0..6 {
        assert_relative_eq!(a[k], b[k], epsilon = 1e-9 * 6f64.powi(k as i32));
    }
}

#[test]
fn constant_reference() {
    let r = ReferenceSpec::Constant { value: 2.5 }.build();
    let mut out = [1.0; 4];
    r.eval(3.0, &mut out);
    assert_eq!(out, [2.5, 0.0, 0.0, 0.0]);
    r.eval(3.0, &mut []);
}

#[test]
fn spec_parses_and_rejects_unknown_fields() {
    let spec: ReferenceSpec = serde_json::from_str(
        r#"{"kind":"filtered_square","amplitude":1,"period":2,"omega":5,"order":4}"#,
    )
    .unwrap();
    spec.validate("reference").unwrap();
    let bad =
        serde_json::from_str::<ReferenceSpec>(r#"{"kind":"constant","value":1,"colour":"red"}"#);
    assert!(bad.is_err());
    let p2p: ReferenceSpec = serde_json::from_str(
        r#"{"kind":"point_to_point","y0":0,"y1":1,"duration":1,"smoothness":2}"#,
    )
    .unwrap();
    assert!(matches!(p2p, ReferenceSpec::PointToPoint { return_after: None, t0, .. } if t0 == 0.0));
    let sines: ReferenceSpec = serde_json::from_str(
        r#"{"kind":"sinusoids","terms":[{"amplitude":1,"frequency_hz":0.5}]}"#,
    )
    .unwrap();
    sines.validate("reference").unwrap();
}

#[test]
fn validation_names_the_field() {
    let e = ReferenceSpec::FilteredSquare {
        offset: 0.0,
        amplitude: 1.0,
        period: 1.0,
        omega: -2.0,
        order: 3,
    }
    .validate("reference")
    .unwrap_err();
    assert_eq!(e.path, "reference.omega");
    assert_eq!(e.value, "-2");
    let e = ReferenceSpec::FilteredSquare {
        offset: 0.0,
        amplitude: 1.0,
        period: 1.0,
        omega: 2.0,
        order: 0,
    }
    .validate("reference")
    .unwrap_err();
    assert_eq!(e.path, "reference.order");
    let e = ReferenceSpec::Sinusoids {
        offset: 0.0,
        terms: vec![],
    }
    .validate("ref")
    .unwrap_err();
    assert_eq!(e.path, "ref.terms");
    let e = ReferenceSpec::Sinusoids {
        offset: 0.0,
        terms: vec![SineTerm {
            amplitude: 1.0,
            frequency_hz: f64::NAN,
            phase_rad: 0.0,
        }],
    }
    .validate("ref")
    .unwrap_err();
    assert_eq!(e.path, "ref.terms[0].frequency_hz");
    let e = ReferenceSpec::PointToPoint {
        y0: 0.0,
        y1: 1.0,
        t0: 0.0,
        duration: 0.0,
        smoothness: 2,
        return_after: None,
    }
    .validate("reference")
    .unwrap_err();
    assert_eq!(e.path, "reference.duration");
    assert!(e.to_string().starts_with("reference.duration = 0: "));
    let e = ReferenceSpec::PointToPoint {
        y0: 0.0,
        y1: 1.0,
        t0: 0.0,
        duration: 1.0,
        smoothness: 2,
        return_after: Some(-1.0),
    }
    .validate("reference")
    .unwrap_err();
    assert_eq!(e.path, "reference.return_after");
    let e = ReferenceSpec::Constant {
        value: f64::INFINITY,
    }
    .validate("r")
    .unwrap_err();
    assert_eq!(e.path, "r.value");
}
