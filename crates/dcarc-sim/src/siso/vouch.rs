//! The constants a single-input scenario vouches for, checked against the
//! truth the simulator knows (docs/theory.md §9).
//!
//! A guarantee of Theorems 1–4 rests on bounds the user states and the
//! controller trusts: the δ of assumption A1, a given robust gain `h`
//! ((14), (36)) or `h_u` (52), a constant δ_φ of (10)/(23), δ_φu3 and δ_φu4
//! of (44)–(45), and a bound on `|∂α_s/∂ξ|` for (55). The simulator knows
//! the true θ, Δ and state, so at every evaluation point (every accepted
//! integrator step, every sample) it computes the quantity each constant
//! must bound and keeps the worst ratio `actual / vouched`: the constant
//! held along the run when that ratio stayed ≤ 1.
//!
//! The check is the pointwise inequality the proof uses along this
//! trajectory: e.g. for a given `h` the robust term satisfies (13)/(35)(i)
//! wherever `h ≥ |−φᵀθ̃ + Δ|` with the run's actual `θ̃ = θ̂ − θ`. Where
//! the quantity depends only on the reference (a given `h` under DCARC,
//! whose `φ_d` is a function of time — Remark 2), it is also checked
//! before the run against the worst case over the parameter box,
//! `Σ_i |φ_d,i(t)| θ_M,i + δ` (14): [`before_run`].

use super::observe::Terms;
use super::plan::{ControllerPlan, DeltaPhiPlan, Structure};
use super::setup::Setup;
use crate::sim::{vouch_held as held, vouch_ratio as ratio, BeforeRun, VouchedCheck};
use dcarc::{DeltaPhi, HBound, RegressorSource};

/// Times at which a before-run check evaluates the reference: the grid of
/// the catalogue region (C3), 20 001 points over `[0, t_end]`.
const BEFORE_RUN_POINTS: usize = 20_001;

/// `(φ − φ_d)ᵀθ`, the regressor mismatch (23)/(44) at the true θ.
fn mismatch(phi: &[f64], phi_d: &[f64], theta: &[f64]) -> f64 {
    phi.iter()
        .zip(phi_d)
        .zip(theta)
        .map(|((p, q), th)| (p - q) * th)
        .sum()
}

/// What each check compares.
#[derive(Debug, Clone)]
enum Kind {
    /// `|Δ(x,t)| ≤ δ` (A1).
    Delta(f64),
    /// `|Δ_u(x,t)| ≤ δ_u` (43).
    DeltaU(f64),
    /// `|−φᵀθ̃ + Δ| ≤ h`, with the law's φ (13)/(35).
    HGiven,
    /// `|φ̃ᵀθ| ≤ δ_φᵀ|e|` (10)/(23).
    DeltaPhi(Vec<f64>),
    /// `|φ̃_uᵀθ| ≤ δ_φu3‖x_e‖ + δ_φu4|z_u|` (44)–(45).
    DeltaPhiU(f64, f64),
    /// `|∂α_s/∂ξ| ≤ bound` (55).
    AlphaSXi(f64),
    /// `|−ϕ_uᵀθ̃ + Δ_u − (∂α_s/∂ξ)Δ| ≤ h_u` (51)–(52).
    HUGiven,
}

#[derive(Debug, Clone)]
struct Item {
    kind: Kind,
    check: VouchedCheck,
}

/// The state of one evaluation point, as the checks read it.
pub(crate) struct At<'a> {
    /// Time.
    pub t: f64,
    /// True plant state (`[x | u]` with input dynamics).
    pub xs: &'a [f64],
    /// True error `x − x_d` (n entries).
    pub e: &'a [f64],
    /// `[y_d, …]` at t.
    pub y_d: &'a [f64],
    /// θ̂ the law used.
    pub theta_hat: &'a [f64],
    /// The compensator state.
    pub x_c: &'a [f64],
    /// The law's terms at this point.
    pub terms: &'a Terms,
}

/// The checks of one run, accumulated point by point.
#[derive(Debug, Clone)]
pub(crate) struct Checks {
    items: Vec<Item>,
    n: usize,
    phi_x: Vec<f64>,
    phi_xd: Vec<f64>,
}

fn check(name: impl Into<String>, value: Vec<f64>, rule: &'static str) -> VouchedCheck {
    VouchedCheck {
        name: name.into(),
        value,
        rule,
        worst_ratio: f64::NEG_INFINITY,
        at_t: 0.0,
        held: false,
        before_run: None,
        estimated: false,
    }
}

impl Checks {
    /// The checks `setup` needs: none for a law without a guarantee.
    pub(crate) fn new(setup: &Setup) -> Self {
        let plan = &setup.plan;
        let mut items = Vec::new();
        let p = plan.num_params();
        if setup.has_guarantee() {
            let pl = &plan.plant;
            items.push(Item {
                kind: Kind::Delta(pl.delta),
                check: check(
                    "plant.delta",
                    vec![pl.delta],
                    "|Delta(x,t)| <= delta (A1; default delta: the disturbance's own bound)",
                ),
            });
            if let Some(inp) = &pl.input {
                items.push(Item {
                    kind: Kind::DeltaU(inp.delta_u),
                    check: check(
                        "plant.input.delta_u",
                        vec![inp.delta_u],
                        "|Delta_u(x,t)| <= delta_u (43)",
                    ),
                });
            }
            if let Some(law) = plan.controller.law() {
                if let HBound::Given(h) = law.gains.h_bound {
                    let mut c = check(
                        "controller.h_given",
                        vec![h],
                        "|-phi^T theta~ + Delta| <= h, the law's phi, actual theta~ (13)/(35)",
                    );
                    c.before_run = before_run_h(setup, h);
                    items.push(Item {
                        kind: Kind::HGiven,
                        check: c,
                    });
                }
                let constant = match &law.structure {
                    Structure::FirstOrder {
                        delta_phi: DeltaPhi::Constant(d),
                    } => Some(vec![*d]),
                    Structure::NormalForm(nf) => match &nf.delta_phi {
                        DeltaPhiPlan::Constant(d) => Some(d.clone()),
                        _ => None,
                    },
                    _ => None,
                };
                // Only the DCARC family has the mismatch term (10)/(23); ARC's
                // φ(x) has none, so a δ_φ given to it bounds nothing.
                if let Some(d) = constant.filter(|_| law.source == RegressorSource::Desired) {
                    items.push(Item {
                        kind: Kind::DeltaPhi(d.clone()),
                        check: check(
                            "controller.delta_phi_value",
                            d,
                            "|(phi(x) - phi(x_d))^T theta| <= delta_phi^T |e| (10)/(23)",
                        ),
                    });
                }
            }
            if let ControllerPlan::Backstepping(b) = &plan.controller {
                items.push(Item {
                    kind: Kind::DeltaPhiU(b.delta_phi_u3, b.delta_phi_u4),
                    check: check(
                        "controller.delta_phi_u3, controller.delta_phi_u4",
                        vec![b.delta_phi_u3, b.delta_phi_u4],
                        "|(phi_u(x,u) - phi_u(x_d,u_d))^T theta| <= delta_phi_u3 ||x_e|| + delta_phi_u4 |z_u| (44)-(45)",
                    ),
                });
                if let Some(bound) = b.alpha_s_xi_bound {
                    items.push(Item {
                        kind: Kind::AlphaSXi(bound),
                        check: check(
                            "controller.alpha_s_xi_bound",
                            vec![bound],
                            "|d alpha_s / d xi| <= alpha_s_xi_bound (55)",
                        ),
                    });
                }
                if let HBound::Given(h_u) = b.h_u_bound {
                    items.push(Item {
                        kind: Kind::HUGiven,
                        check: check(
                            "controller.h_u_given",
                            vec![h_u],
                            "|-varphi_u^T theta~ + Delta_u - (d alpha_s/d xi) Delta| <= h_u (51)-(52)",
                        ),
                    });
                }
            }
        }
        Self {
            items,
            n: plan.order(),
            phi_x: vec![0.0; p],
            phi_xd: vec![0.0; p],
        }
    }

    /// Checks one evaluation point.
    pub(crate) fn observe(&mut self, setup: &Setup, a: &At<'_>) {
        if self.items.is_empty() {
            return;
        }
        let n = self.n;
        let plant = &setup.plant;
        let theta = plant.theta();
        let x = &a.xs[..n];
        let delta = plant.disturbance(a.t, x);
        let tm = a.terms;
        // θ̃ᵀv = (θ̂ − θ)ᵀv.
        let tilde = |v: &[f64]| -> f64 {
            v.iter()
                .zip(a.theta_hat.iter().zip(theta))
                .map(|(v, (th, t))| v * (th - t))
                .sum()
        };
        for item in &mut self.items {
            let r = match &item.kind {
                Kind::Delta(d) => ratio(delta.abs(), *d),
                Kind::DeltaU(d) => ratio(plant.input_disturbance(a.t, x).abs(), *d),
                Kind::HGiven => {
                    if tm.phi.is_empty() {
                        continue;
                    }
                    ratio((-tilde(&tm.phi) + delta).abs(), tm.h)
                }
                Kind::DeltaPhi(d) => {
                    plant.regressor(x, &mut self.phi_x);
                    plant.regressor(&a.y_d[..n], &mut self.phi_xd);
                    let mismatch = mismatch(&self.phi_x, &self.phi_xd, theta);
                    let bound: f64 = d.iter().zip(a.e).map(|(d, e)| d * e.abs()).sum();
                    ratio(mismatch.abs(), bound)
                }
                Kind::DeltaPhiU(d3, d4) => {
                    let Some(b) = &tm.backstepping else { continue };
                    plant.input_regressor(x, a.xs[n], &mut self.phi_x);
                    let mismatch = mismatch(&self.phi_x, &tm.phi_ud, theta);
                    // x_e = [x_c; e_1 … e_{n−1}; ξ].
                    let x_e2 = a.x_c.iter().map(|v| v * v).sum::<f64>()
                        + a.e[..n - 1].iter().map(|v| v * v).sum::<f64>()
                        + tm.xi * tm.xi;
                    ratio(mismatch.abs(), d3 * x_e2.sqrt() + d4 * b.z_u.abs())
                }
                Kind::AlphaSXi(bound) => {
                    let Some(b) = &tm.backstepping else { continue };
                    ratio(b.d_alpha_s_dxi.abs(), *bound)
                }
                Kind::HUGiven => {
                    let Some(b) = &tm.backstepping else { continue };
                    let du = plant.input_disturbance(a.t, x);
                    let eta = -tilde(&tm.varphi_u) + du - b.d_alpha_s_dxi * delta;
                    ratio(eta.abs(), b.h_u)
                }
            };
            // A NaN (the quantity could not be evaluated) dominates and stays.
            let c = &mut item.check;
            if r > c.worst_ratio || (r.is_nan() && !c.worst_ratio.is_nan()) {
                c.worst_ratio = r;
                c.at_t = a.t;
            }
        }
    }

    /// The checks with their verdicts.
    pub(crate) fn finish(&self) -> Vec<VouchedCheck> {
        self.items
            .iter()
            .map(|i| {
                let mut c = i.check.clone();
                if c.worst_ratio == f64::NEG_INFINITY {
                    c.worst_ratio = f64::NAN;
                }
                // NaN (never evaluated, or not evaluable) does not count as held.
                c.held = held(c.worst_ratio);
                c
            })
            .collect()
    }
}

/// The before-run check of a given `h` under a law whose regressor is
/// `φ_d(t)` (Remark 2): `max_t (Σ_i |φ_d,i(t)| θ_M,i + δ)/h` over the
/// reference's time grid — the worst case over the box that (14) asks `h`
/// to dominate. `None` for a law that uses φ(x).
fn before_run_h(setup: &Setup, h: f64) -> Option<BeforeRun> {
    let plan = &setup.plan;
    let law = plan.controller.law()?;
    if law.source != RegressorSource::Desired {
        return None;
    }
    let n = plan.order();
    let pl = &plan.plant;
    let width: Vec<f64> = pl
        .theta_min
        .iter()
        .zip(&pl.theta_max)
        .map(|(lo, hi)| hi - lo)
        .collect();
    let mut y_d = vec![0.0; n + 1];
    let mut phi = vec![0.0; width.len()];
    let t_end = plan.horizon.t_end;
    let mut worst = (f64::NEG_INFINITY, 0.0);
    for k in 0..BEFORE_RUN_POINTS {
        let t = t_end * k as f64 / (BEFORE_RUN_POINTS - 1) as f64;
        setup.reference.eval(t, &mut y_d);
        setup.plant.regressor(&y_d[..n], &mut phi);
        let required: f64 = phi
            .iter()
            .zip(&width)
            .map(|(p, w)| p.abs() * w)
            .sum::<f64>()
            + pl.delta;
        let r = ratio(required, h);
        if r > worst.0 || r.is_nan() {
            worst = (r, t);
        }
    }
    Some(BeforeRun {
        rule: "sum_i |phi_d,i(t)| theta_M,i + delta <= h over the reference, worst case over the box (14)",
        worst_ratio: worst.0,
        at_t: worst.1,
        held: held(worst.0),
    })
}

/// The checks that can be made before a run (from the reference and the
/// box alone): what `dcarc design` reports.
pub fn before_run(setup: &Setup) -> Vec<VouchedCheck> {
    Checks::new(setup)
        .items
        .into_iter()
        .filter(|i| i.check.before_run.is_some())
        .map(|i| i.check)
        .collect()
}
