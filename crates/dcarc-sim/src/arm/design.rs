//! The design constants no closed form gives for a general arm, estimated
//! std-side by sampling (docs/theory.md §10, "Where the ζ come from"), and
//! then handed to the core's design arithmetic (`dcarc::arm::arm_design`).
//!
//! | code | symbol | how |
//! |------|--------|-----|
//! | `k_m`, `k_big_m` | `k_m`, `k_M` of (P1) | `λ_min`, `λ_max` of `M(q; θ)` over sampled `q` and θ |
//! | `zeta` | ζ_1 … ζ_4 of (R8) | fitted on sampled `Ỹ_Lθ` and `∂(Ỹ_Lθ)/∂s`, times the safety factor |
//! | `b` | `b_i ≥ |(Ỹ_B θ)_i|` | `Σ_{j bounded} 2 θ̄_j sup|Y_ij|` (the bounded columns have `sup|Y_ij| = 1`) |
//!
//! # Sampling (what "estimate" means here)
//! * **k_m, k_M**: `design_samples` configurations `q`, uniform in the joint
//!   ranges; at each, `M(q; θ)` for the true θ (before and after a payload
//!   change), the nominal θ_0, and one θ drawn in turn from a pool of
//!   physically consistent box points: up to 64 random vertices of the box
//!   and up to 64 uniform interior points, each kept only if
//!   [`ArmDynamics::consistency`] accepts it (vertices can be impossible
//!   bodies with an indefinite `M`). The proofs need the true θ only; the
//!   box points make the numbers valid for any consistent θ sampled.
//! * **ζ_1, ζ_4** at `s = 0` (`q̇ = q̇_r = q̇_d − Λe`, `q̈_r = q̈_d + Λ²e`):
//!   on `T` reference times `t_k` (uniform over the run) × `E` errors
//!   `e` in the ball `‖e‖ ≤ e_max` (Gaussian directions, radii `e_max u`
//!   with `u` log-uniform in `[10⁻³, 1]` for half of them and uniform for the
//!   rest, so that the linear term near `e = 0` is sampled), `T E ≈
//!   design_samples`, the row bound `y = ‖(Σ_j |Ỹ_L,ij| θ̄_j)_i‖`, which bounds
//!   `‖Ỹ_Lθ‖` for every θ in the box (`θ̄_j = max(|θ_min,j|, |θ_max,j|)`; the
//!   supremum over θ sits at a vertex). Then the smallest `ζ_1, ζ_4 ≥ 0`
//!   with `ζ_1 r + ζ_4 r² ≥ y` at every sample, smallest in the sense of
//!   `ζ_1 + ζ_4 e_max/2` (the bound's slope at half the region's radius; at
//!   `e_max` itself every line through the worst sample there would tie).
//! * **ζ_2, ζ_3**: the same samples plus `e = 0` at every time; `Ỹ_Lθ` is affine
//!   in `s` (away from Coulomb friction, which goes to `b_i` by default), its
//!   Jacobian's columns are the differences at `s = h e_j` (`h = 10⁻⁶`),
//!   bounded entry-wise over the box like the rows above, and `‖J‖ ≤ ‖B‖₂`
//!   (the spectral norm is monotone on non-negative matrices); the smallest
//!   `ζ_2 + ζ_3 r ≥ ‖B‖₂`, smallest in `ζ_2 + ζ_3 e_max/2`.
//!
//! Every fitted ζ is multiplied by the safety factor (default 2). A sample
//! set cannot prove a bound: every report says "estimate", and every run
//! records the worst ratio of `‖Ỹ_Lθ‖` to the right side of (R8) along its
//! trajectory with the true θ (`controller.zeta` in `vouched`).

use super::model::{mul, ArmDynamics, Workspace};
use super::plan::{ArmPlan, Mismatch, ZetaPlan};
use super::reference::{ArmReference, JointTargets};
use dcarc::arm::ZetaSource;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::Serialize;

/// Largest number of box vertices and of interior points in the θ pool.
const POOL: usize = 64;
/// Largest number of free parameters of one body whose corners are all enumerated.
const MAX_CORNER_PARAMS: usize = 12;

/// The bounded part of the mismatch, per term (spec: "Offer the split per
/// term and say in the design report which terms went where").
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SplitTerm {
    /// The parameter (column of Y).
    pub param: String,
    /// `"bounded"` (into `b_i`) or `"lipschitz"` (into (R8)).
    pub side: &'static str,
    /// The joint whose `b_i` it enters (bounded terms), 0-based.
    pub joint: Option<usize>,
    /// Its share `2 θ̄_j` of `b_i` (bounded terms).
    pub b: f64,
}

/// Whether every corner of the box is a physically consistent arm.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CornerCheck {
    /// Every corner checked is consistent.
    pub all_consistent: bool,
    /// Corners checked (per body, the others at their true values).
    pub checked: u64,
    /// Corners that fail.
    pub failed: u64,
    /// The first failing corner's body and rule.
    pub first_failure: Option<String>,
    /// How: `"exhaustive per body"` or why not.
    pub method: String,
}

/// The sampled design constants of a manipulator scenario.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SampledDesign {
    /// Smallest eigenvalue of `M(q; θ)` met (an estimate).
    pub k_m: f64,
    /// Largest eigenvalue met (an estimate).
    pub k_big_m: f64,
    /// `k_M` for the true θ alone (what the proofs need).
    pub k_big_m_true: f64,
    /// Configurations sampled.
    pub q_samples: usize,
    /// Consistent box points in the θ pool (vertices, interior).
    pub theta_pool: (usize, usize),
    /// Why the true θ is not physically consistent (`None`: it is). It is
    /// simulated as given either way.
    pub true_inconsistent: Option<String>,
    /// The ζ the controller uses.
    pub zeta: [f64; 4],
    /// `"given"` or `"estimate"` (with `zeta_safety` and the fitted values).
    pub zeta_source: &'static str,
    /// The fitted ζ before the safety factor (estimate only).
    pub zeta_fitted: Option<[f64; 4]>,
    /// The safety factor (estimate only).
    pub zeta_safety: Option<f64>,
    /// (reference times, errors per time) of the ζ fit.
    pub zeta_samples: Option<(usize, usize)>,
    /// `b_i` per joint.
    pub b: Vec<f64>,
    /// Which terms went where.
    pub split: Vec<SplitTerm>,
    /// The box corners' consistency.
    pub corners: CornerCheck,
    /// Arms with revolute joints only: (R8) holds globally.
    pub revolute_only: bool,
    /// What every number here is.
    pub note: &'static str,
}

impl SampledDesign {
    /// Where the ζ come from, as the core's design report states it.
    pub fn zeta_source(&self) -> ZetaSource {
        match self.zeta_safety {
            Some(safety) => ZetaSource::Estimated {
                safety_factor: safety,
            },
            None => ZetaSource::Given,
        }
    }
}

/// The columns whose mismatch can go to `b_i`: a state-independent bound
/// `sup |Y_ij| = 1` (Coulomb `tanh`, cogging `sin`/`cos`), on joint `i`.
pub fn bounded_joint(name: &str) -> Option<usize> {
    let (head, tail) = name.split_once('.')?;
    let bounded = tail == "f_c" || tail.starts_with("cog_sin") || tail.starts_with("cog_cos");
    let k: usize = head.strip_prefix("joint")?.parse().ok()?;
    (bounded && k >= 1).then(|| k - 1)
}

/// A uniform draw in `[lo, hi]`.
fn uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.random::<f64>()
}

/// The sampled design of `plan`.
pub fn sample(plan: &ArmPlan) -> SampledDesign {
    let model = plan.model.dynamics();
    let pl = &plan.plant;
    let c = &plan.controller;
    let (n, p) = (plan.joints(), plan.num_params());
    let mut ws = Workspace::new(n, p);
    let mut rng = ChaCha8Rng::seed_from_u64(c.design.seed);
    let theta_bar = pl.theta_bar();

    // θ pool: consistent vertices and interior points.
    let free: Vec<usize> = (0..p).filter(|&j| !pl.is_known(j)).collect();
    let mut vertices = Vec::new();
    let mut interior = Vec::new();
    for _ in 0..POOL {
        let mut v = pl.theta.clone();
        for &j in &free {
            v[j] = if rng.random::<bool>() {
                pl.theta_max[j]
            } else {
                pl.theta_min[j]
            };
        }
        if model.consistency(&v).is_ok() {
            vertices.push(v);
        }
        let mut w = pl.theta.clone();
        for &j in &free {
            w[j] = uniform(&mut rng, pl.theta_min[j], pl.theta_max[j]);
        }
        if model.consistency(&w).is_ok() {
            interior.push(w);
        }
    }
    let pool: Vec<&Vec<f64>> = vertices.iter().chain(&interior).collect();
    // The true θ always (the proofs need it alone, consistent or not: it is
    // the arm that is simulated), the nominal one when it is consistent.
    let mut fixed: Vec<&[f64]> = vec![&pl.theta];
    if let Some(ch) = &pl.payload_change {
        fixed.push(&ch.theta);
    }
    if model.consistency(&pl.nominal).is_ok() {
        fixed.push(&pl.nominal);
    }
    let true_consistency = model.consistency(&pl.theta).err();
    let mut m = vec![0.0; n * n];
    let (mut k_m, mut k_big_m, mut k_big_m_true) = (f64::INFINITY, 0.0f64, 0.0f64);
    let mut q = vec![0.0; n];
    let samples = c.design.samples;
    for k in 0..samples {
        for i in 0..n {
            let [lo, hi] = pl.joint_ranges[i];
            q[i] = uniform(&mut rng, lo, hi);
        }
        let extra = (!pool.is_empty()).then(|| pool[k % pool.len()].as_slice());
        for (idx, th) in fixed.iter().copied().chain(extra).enumerate() {
            model.mass_matrix(th, &q, &mut m, &mut ws);
            let (lo, hi) = super::model::eigen_range(&m, n);
            k_m = k_m.min(lo);
            k_big_m = k_big_m.max(hi);
            if idx == 0 || (idx == 1 && pl.payload_change.is_some()) {
                k_big_m_true = k_big_m_true.max(hi);
            }
        }
    }

    // The bounded split.
    let names = &pl.param_names;
    let mut b = vec![0.0; n];
    let split = (0..p)
        .map(|j| {
            if c.law.bounded().contains(&j) {
                let i = bounded_joint(&names[j]).unwrap_or(0);
                b[i] += 2.0 * theta_bar[j];
                SplitTerm {
                    param: names[j].clone(),
                    side: "bounded",
                    joint: Some(i),
                    b: 2.0 * theta_bar[j],
                }
            } else {
                SplitTerm {
                    param: names[j].clone(),
                    side: "lipschitz",
                    joint: None,
                    b: 0.0,
                }
            }
        })
        .collect();

    let mismatch = c.law.mismatch();
    let (zeta, zeta_fitted, zeta_safety, zeta_samples, zeta_source) = match mismatch {
        Some(Mismatch {
            zeta: ZetaPlan::Given { zeta, .. },
            ..
        }) => (*zeta, None, None, None, "given"),
        None => ([0.0; 4], None, None, None, "unused"),
        Some(
            m @ Mismatch {
                zeta: &ZetaPlan::Estimate { safety, e_max },
                ..
            },
        ) => {
            let (fit, counts) = fit_zeta(plan, &m, e_max, &theta_bar, &mut rng, &mut ws);
            let z = fit.map(|v| v * safety);
            (z, Some(fit), Some(safety), Some(counts), "estimate")
        }
    };
    SampledDesign {
        k_m,
        k_big_m,
        k_big_m_true,
        q_samples: samples,
        theta_pool: (vertices.len(), interior.len()),
        true_inconsistent: true_consistency,
        zeta,
        zeta_source,
        zeta_fitted,
        zeta_safety,
        zeta_samples,
        b,
        split,
        corners: corners(plan),
        revolute_only: pl
            .joint_types
            .iter()
            .all(|t| *t == super::model::JointType::Revolute),
        note: "k_m, k_M and an estimated zeta are estimates from samples, not proofs; \
               every run checks (R8) and records the running max of lambda_max(M(q(t)))",
    }
}

/// The mismatch regressor `Ỹ_L = Y(q, q̇, q̇_r, q̈_r) − Y_d` with the bounded
/// columns zeroed, for the error `e` and `s` (`q = q_d + e`, `ė = s − Λe`).
#[allow(clippy::too_many_arguments)]
pub(crate) fn mismatch_regressor(
    model: &dyn ArmDynamics,
    lambda: &[f64],
    bounded: &[usize],
    at: &JointTargets,
    e: &[f64],
    s: &[f64],
    y_d: &mut [f64],
    y: &mut [f64],
    scratch: &mut [Vec<f64>; 4],
) {
    let n = e.len();
    let [q, dq, dq_r, ddq_r] = scratch;
    for i in 0..n {
        let de = s[i] - lambda[i] * e[i];
        q[i] = at.q[i] + e[i];
        dq[i] = at.dq[i] + de;
        dq_r[i] = at.dq[i] - lambda[i] * e[i];
        ddq_r[i] = at.ddq[i] - lambda[i] * de;
    }
    model.regressor(&at.q, &at.dq, &at.dq, &at.ddq, y_d);
    model.regressor(q, dq, dq_r, ddq_r, y);
    for (a, b) in y.iter_mut().zip(y_d.iter()) {
        *a -= b;
    }
    for &j in bounded {
        y[n * j..n * (j + 1)].fill(0.0);
    }
}

/// `‖(Σ_j |A_ij| w_j)_i‖` for a column-major `n × p` matrix.
fn row_bound(a: &[f64], w: &[f64], n: usize, out: &mut [f64]) -> f64 {
    out[..n].fill(0.0);
    for (j, wj) in w.iter().enumerate() {
        for i in 0..n {
            out[i] += a[i + n * j].abs() * wj;
        }
    }
    super::model::norm(&out[..n])
}

/// The smallest `a, b ≥ 0` with `a f_k + b g_k ≥ y_k` for every sample,
/// minimising `a + c b` (a convex piecewise-linear function of `b`, by
/// golden-section search on `[0, b_max]`).
pub fn fit_two(samples: &[(f64, f64, f64)], c: f64) -> (f64, f64) {
    let a_of = |b: f64| {
        samples
            .iter()
            .filter(|(f, _, _)| *f > 0.0)
            .map(|&(f, g, y)| (y - b * g) / f)
            .fold(0.0f64, f64::max)
    };
    // Samples with f = 0 need b alone.
    let b_min = samples
        .iter()
        .filter(|(f, g, _)| *f == 0.0 && *g > 0.0)
        .map(|&(_, g, y)| y / g)
        .fold(0.0f64, f64::max);
    let b_max = samples
        .iter()
        .filter(|(_, g, _)| *g > 0.0)
        .map(|&(_, g, y)| y / g)
        .fold(b_min, f64::max);
    let cost = |b: f64| a_of(b) + c * b;
    let (mut lo, mut hi) = (b_min, b_max.max(b_min));
    let r = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..200 {
        let m1 = hi - r * (hi - lo);
        let m2 = lo + r * (hi - lo);
        if cost(m1) <= cost(m2) {
            hi = m2;
        } else {
            lo = m1;
        }
    }
    let b = 0.5 * (lo + hi);
    // The constraints hold exactly at the returned point (a is the max over them).
    (a_of(b), b)
}

/// Fits ζ on the samples (before the safety factor); returns them and (times, errors per time).
fn fit_zeta(
    plan: &ArmPlan,
    mismatch: &Mismatch<'_>,
    e_max: f64,
    theta_bar: &[f64],
    rng: &mut ChaCha8Rng,
    ws: &mut Workspace,
) -> ([f64; 4], (usize, usize)) {
    let _ = ws;
    let model = plan.model.dynamics();
    let samples = plan.controller.design.samples;
    let (n, p) = (plan.joints(), plan.num_params());
    let reference = ArmReference::build(&plan.reference, n);
    let times = ((samples as f64).sqrt().ceil() as usize).max(2);
    let per = (samples / times).max(2);
    let mut at = JointTargets::new(n);
    let (mut y_d, mut y, mut y1) = (vec![0.0; n * p], vec![0.0; n * p], vec![0.0; n * p]);
    let mut scratch = [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]];
    let mut rows = vec![0.0; n];
    let mut jac = vec![0.0; n * n];
    let zero = vec![0.0; n];
    let mut s = vec![0.0; n];
    let mut e = vec![0.0; n];
    let (mut s14, mut s23) = (Vec::new(), Vec::new());
    let h = 1e-6;
    for k in 0..times {
        let t = plan.horizon.t_end * k as f64 / (times - 1) as f64;
        reference.eval(t, &mut at);
        for m in 0..=per {
            // m = 0: e = 0 (for ζ_2); then the ball.
            if m == 0 {
                e.fill(0.0);
            } else {
                for v in e.iter_mut() {
                    *v = StandardNormal.sample(rng);
                }
                let norm = super::model::norm(&e).max(1e-300);
                let u: f64 = if m % 2 == 0 {
                    10f64.powf(-3.0 * rng.random::<f64>())
                } else {
                    rng.random::<f64>()
                };
                let r = e_max * u;
                for v in e.iter_mut() {
                    *v *= r / norm;
                }
            }
            let r = super::model::norm(&e);
            mismatch_regressor(
                model,
                mismatch.lambda,
                mismatch.bounded,
                &at,
                &e,
                &zero,
                &mut y_d,
                &mut y,
                &mut scratch,
            );
            if r > 0.0 {
                s14.push((r, r * r, row_bound(&y, theta_bar, n, &mut rows)));
            }
            // Jacobian columns by differences in s.
            for j in 0..n {
                s.fill(0.0);
                s[j] = h;
                mismatch_regressor(
                    model,
                    mismatch.lambda,
                    mismatch.bounded,
                    &at,
                    &e,
                    &s,
                    &mut y_d,
                    &mut y1,
                    &mut scratch,
                );
                for (a, b) in y1.iter_mut().zip(&y) {
                    *a = (*a - b) / h;
                }
                // Column j of the bound matrix: Σ_l |D_j[i, l]| θ̄_l.
                for i in 0..n {
                    jac[i + n * j] = (0..p).map(|l| y1[i + n * l].abs() * theta_bar[l]).sum();
                }
            }
            let jn = super::model::spectral_norm(&jac, n, n);
            s23.push((1.0, r, jn));
        }
    }
    // Smallest at half the region's radius (at e_max itself every line through
    // the worst sample there would tie).
    let (z1, z4) = fit_two(&s14, 0.5 * e_max);
    let (z2, z3) = fit_two(&s23, 0.5 * e_max);
    let _ = mul;
    ([z1, z2, z3, z4], (times, per))
}

/// Every corner of the box, body by body (the other parameters at their
/// true values), through [`ArmDynamics::violations`] of that body.
fn corners(plan: &ArmPlan) -> CornerCheck {
    let model = plan.model.dynamics();
    let pl = &plan.plant;
    let p = plan.num_params();
    let bodies = model.bodies();
    let groups: Vec<(String, Vec<usize>)> = if bodies.is_empty() {
        vec![("the arm".into(), (0..p).collect())]
    } else {
        bodies
            .into_iter()
            .map(|(name, r)| (name, r.collect()))
            .collect()
    };
    let (mut checked, mut failed, mut first, mut skipped) = (0u64, 0u64, None, Vec::new());
    for (name, idx) in groups {
        let free: Vec<usize> = idx.into_iter().filter(|&j| !pl.is_known(j)).collect();
        if free.is_empty() {
            continue;
        }
        if free.len() > MAX_CORNER_PARAMS {
            skipped.push(name);
            continue;
        }
        for mask in 0u64..(1u64 << free.len()) {
            let mut th = pl.theta.clone();
            for (b, &j) in free.iter().enumerate() {
                th[j] = if mask >> b & 1 == 1 {
                    pl.theta_max[j]
                } else {
                    pl.theta_min[j]
                };
            }
            checked += 1;
            // Only this body's verdict counts (another body may be inconsistent at its true values).
            let mine = model
                .violations(&th)
                .into_iter()
                .find(|(body, _)| *body == name || body == "the arm");
            if let Some((_, why)) = mine {
                failed += 1;
                first.get_or_insert_with(|| format!("{name}: {why}"));
            }
        }
    }
    CornerCheck {
        all_consistent: failed == 0 && skipped.is_empty(),
        checked,
        failed,
        first_failure: first,
        method: if skipped.is_empty() {
            "exhaustive per body (the other parameters at their true values)".into()
        } else {
            format!(
                "exhaustive per body; not checked (more than {MAX_CORNER_PARAMS} free parameters): {}",
                skipped.join(", ")
            )
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_two_parameter_fit_is_tight_and_feasible() {
        // y = 2 r + 3 r² exactly: the fit recovers it (the bound at c = 1 is tight).
        let s: Vec<(f64, f64, f64)> = (1..=50)
            .map(|k| {
                let r = k as f64 / 50.0;
                (r, r * r, 2.0 * r + 3.0 * r * r)
            })
            .collect();
        // Minimise a + b/2 (the bound at r = 1/2): the data's own line is the unique optimum.
        let (a, b) = fit_two(&s, 0.5);
        assert!((a - 2.0).abs() < 1e-6 && (b - 3.0).abs() < 1e-6, "{a} {b}");
        for &(f, g, y) in &s {
            assert!(a * f + b * g >= y - 1e-9);
        }
        // A constant needs a (with g = r): y = 1 at r ∈ (0, 1] -> a + b r ≥ 1, minimise a + b.
        let s: Vec<(f64, f64, f64)> = (1..=10).map(|k| (1.0, k as f64 / 10.0, 1.0)).collect();
        let (a, b) = fit_two(&s, 1.0);
        assert!(
            (a + b - 1.0).abs() < 1e-6 && a >= 0.0 && b >= 0.0,
            "{a} {b}"
        );
    }

    #[test]
    fn bounded_columns_by_name() {
        assert_eq!(bounded_joint("joint2.f_c"), Some(1));
        assert_eq!(bounded_joint("joint1.cog_sin3"), Some(0));
        assert_eq!(bounded_joint("joint1.f_v"), None);
        assert_eq!(bounded_joint("link1.m"), None);
    }
}
