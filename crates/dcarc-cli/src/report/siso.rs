//! The single-input kind's outputs: its design report (the core's
//! [`dcarc::DesignReport`], the error system (28)–(30), δ_φ, the backstepping
//! layer), its terminal summary and its figure ([`crate::figure`]).

use super::Report;
use crate::figure::figure_for_run;
use crate::plot::Figure;
use crate::run::num;
use anyhow::Result;
use dcarc_sim::sim::{Guarantee, Recording};
use dcarc_sim::siso::{ControllerPlan, Quantity, RunSummary, Setup};
use serde::Serialize;

/// What `dcarc design --json` prints for a single-input scenario: [`design_json`]
/// with the vouched constants checked before the run
/// ([`dcarc_sim::siso::vouched_before_run`]) and the warnings
/// ([`dcarc_sim::siso::warnings`]).
pub fn design_report(setup: &Setup) -> Result<serde_json::Value> {
    let mut d = design_json(setup);
    d["vouched_before_run"] = serde_json::to_value(dcarc_sim::siso::vouched_before_run(setup))?;
    d["warnings"] = serde_json::to_value(dcarc_sim::siso::warnings(setup))?;
    Ok(d)
}

/// The error system of (28)–(30) as plain rows (`XiSystem` holds nalgebra
/// matrices), with the eigenvalues of `A_ξ` that the `no_std` core does not
/// compute. λ(P_ξ) and k_Q are `None` when `x_ξ` is empty (n = 1 without
/// compensator).
#[derive(Debug, Serialize)]
pub struct XiJson {
    /// `A_ξ` of (29), rows.
    pub a_xi: Vec<Vec<f64>>,
    /// Eigenvalues of `A_ξ` as `[re, im]` pairs.
    pub a_xi_eigenvalues: Vec<[f64; 2]>,
    /// `B_ξ` of (29).
    pub b_xi: Vec<f64>,
    /// `Q_ξ` of (30), rows.
    pub q_xi: Vec<Vec<f64>>,
    /// `P_ξ` solving (30), rows.
    pub p_xi: Vec<Vec<f64>>,
    /// `‖A_ξᵀP_ξ + P_ξA_ξ + Q_ξ‖_F/‖Q_ξ‖_F`.
    pub lyapunov_residual: f64,
    /// λ_min(P_ξ).
    pub lambda_min_p: Option<f64>,
    /// λ_max(P_ξ).
    pub lambda_max_p: Option<f64>,
    /// k_Q of (34).
    pub k_q: Option<f64>,
    /// δ_ξ of (32).
    pub delta_xi: f64,
    /// δ_xξ of (32).
    pub delta_x_xi: f64,
}

fn rows(m: &dcarc::nalgebra::DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| m.row(i).iter().copied().collect())
        .collect()
}

impl XiJson {
    /// The error system of `setup` (the α layer's for backstepping).
    pub fn new(setup: &Setup) -> Self {
        let xi = &setup.xi;
        let nx = xi.a_xi.nrows();
        let eig = if nx == 0 {
            Vec::new()
        } else {
            let mut v: Vec<[f64; 2]> = xi
                .a_xi
                .complex_eigenvalues()
                .iter()
                .map(|c| [c.re, c.im])
                .collect();
            v.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
            v
        };
        let some = |v: f64| (nx > 0).then_some(v);
        Self {
            a_xi: rows(&xi.a_xi),
            a_xi_eigenvalues: eig,
            b_xi: xi.b_xi.iter().copied().collect(),
            q_xi: rows(&xi.q_xi),
            p_xi: rows(&xi.p_xi),
            lyapunov_residual: xi.lyapunov_residual,
            lambda_min_p: some(xi.lambda_min_p),
            lambda_max_p: some(xi.lambda_max_p),
            k_q: some(xi.k_q),
            delta_xi: xi.delta_xi,
            delta_x_xi: xi.delta_x_xi,
        }
    }
}

fn object(v: impl Serialize) -> serde_json::Map<String, serde_json::Value> {
    match serde_json::to_value(v) {
        Ok(serde_json::Value::Object(m)) => m,
        _ => unreachable!("a struct serializes to a JSON object"),
    }
}

/// The design of a scenario as JSON (what `dcarc design --json` prints and
/// `summary.json` holds under `design`): the core's [`dcarc::DesignReport`]
/// (serialized by dcarc's `serde` feature), the error system ([`XiJson`]),
/// the δ_φ of (23) used and the region of a catalogue δ_φ. `conditions`
/// lists every condition checked. For backstepping (§5) the fields above
/// describe the α layer (33), and `backstepping` holds the core's
/// [`dcarc::BacksteppingReport`] (without `alpha_layer`, which is the top
/// level) with what the scenario told the controller: δ_φu3, δ_φu4, δ_u.
pub fn design_json(setup: &Setup) -> serde_json::Value {
    let mut j = object(setup.report);
    j.extend(object(XiJson::new(setup)));
    j.insert("delta_phi".into(), setup.delta_phi.clone().into());
    j.insert(
        "operating_region".into(),
        serde_json::to_value(&setup.region).unwrap_or_default(),
    );
    if let Some(b) = &setup.backstepping {
        let (dphi_u3, dphi_u4, delta_u) = input_layer_bounds(setup);
        j.insert(
            "conditions".into(),
            serde_json::to_value(setup.conditions()).unwrap_or_default(),
        );
        let mut bj = object(b.report);
        bj.remove("alpha_layer");
        bj.insert("delta_phi_u3".into(), dphi_u3.into());
        bj.insert("delta_phi_u4".into(), dphi_u4.into());
        bj.insert("delta_u".into(), delta_u.into());
        j.insert("backstepping".into(), bj.into());
    }
    j.into()
}

/// What a backstepping scenario told the controller about the input layer:
/// `(δ_φu3, δ_φu4, δ_u)` of (43)–(45) (zeros for every other law).
fn input_layer_bounds(setup: &Setup) -> (f64, f64, f64) {
    let delta_u = setup.plan.plant.input.as_ref().map_or(0.0, |i| i.delta_u);
    match &setup.plan.controller {
        ControllerPlan::Backstepping(b) => (b.delta_phi_u3, b.delta_phi_u4, delta_u),
        _ => (0.0, 0.0, delta_u),
    }
}

/// Prints the design report for people.
fn print_design(name: &str, setup: &Setup) {
    let r = &setup.report;
    let d = XiJson::new(setup);
    println!("design of {name}: n = {}, n_c = {}", r.n, r.n_c);
    match setup.theorem() {
        Some(th) => println!("  guarantee: {th}, part A: {}", th.statement()),
        None => println!(
            "  guarantee: none (law = \"{}\" has no theorem in this theory)",
            setup.plan.controller.kind().name()
        ),
    }
    if !d.a_xi.is_empty() {
        println!("  A_xi (29) = {:?}", d.a_xi);
        println!("  eigenvalues of A_xi = {:?}", d.a_xi_eigenvalues);
        println!(
            "  P_xi (30) = {:?}   (residual {:.2e})",
            d.p_xi, d.lyapunov_residual
        );
        println!(
            "  lambda(P_xi) in [{:.6}, {:.6}], k_Q = {:.6}",
            d.lambda_min_p.unwrap_or(f64::NAN),
            d.lambda_max_p.unwrap_or(f64::NAN),
            d.k_q.unwrap_or(f64::NAN)
        );
        println!(
            "  delta_phi (23) = {:?} -> delta_xi = {:.6}, delta_xxi = {:.6} (32)",
            setup.delta_phi, d.delta_xi, d.delta_x_xi
        );
        if let Some(m) = &setup.region {
            println!("  (delta_phi from the catalogue, valid while |x_j| <= {m:?})");
        }
    }
    for c in setup.conditions() {
        let tag = if c.holds { " ok " } else { "FAIL" };
        println!(
            "  [{tag}] {:<62} lhs = {:<12.6} rhs = {:<12.6}",
            c.name, c.lhs, c.rhs
        );
    }
    println!("  k_s1 = {} (required >= {})", r.k_s1, r.k_s1_required);
    println!(
        "  lambda_V (38) = {:.6}; V_s(inf) <= eps/lambda_V = {:.4e}; |e_1(inf)| <= {:.4e}",
        r.lambda_v, r.predicted_final_vs, r.predicted_final_e1
    );
    if let Some(bs) = &setup.backstepping {
        let b = &bs.report;
        let (dphi_u3, dphi_u4, delta_u) = input_layer_bounds(setup);
        // The core's serialized name ("closed_form", "autodiff").
        let partials = serde_json::to_value(b.partials).unwrap_or_default();
        println!(
            "  backstepping (46), partials of alpha_s: {}",
            partials.as_str().unwrap_or("?")
        );
        println!(
            "  delta_phiu3 = {}, delta_phiu4 = {} (44)-(45); delta_u = {}; |d alpha_s/d xi| <= {:.6}",
            dphi_u3, dphi_u4, delta_u,
            b.alpha_s_xi_bound
        );
        println!(
            "  d_1 = {}, d_2 = {}, d_3 = {}; k_su = {} (required >= {} by (55))",
            b.d_1, b.d_2, b.d_3, b.k_su, b.k_su_required
        );
        println!(
            "  lambda_V (56) = {:.6}; eps_V = eps + eps_u = {}; V_st(inf) <= eps_V/lambda_V = {:.4e}; |e_1(inf)| <= {:.4e}",
            b.lambda_v, b.epsilon_v, b.predicted_final_vst, b.predicted_final_e1
        );
    }
}

/// The vouched constants checked before the run and the warnings, for people.
fn print_before_run(setup: &Setup) {
    let vouched = dcarc_sim::siso::vouched_before_run(setup);
    let warnings = dcarc_sim::siso::warnings(setup);
    for c in &vouched {
        if let Some(b) = &c.before_run {
            println!(
                "  vouched {} = {:?}: {}: worst required/vouched = {:.4} at t = {:.4} s ({})",
                c.name,
                c.value,
                b.rule,
                b.worst_ratio,
                b.at_t,
                if b.held { "held" } else { "DOES NOT HOLD" }
            );
        }
    }
    for w in &warnings {
        println!("  warning {}: {}", w.field, w.message);
    }
}

impl Report for Setup {
    fn design_json(&self) -> serde_json::Value {
        design_json(self)
    }

    fn design_report(&self) -> Result<serde_json::Value> {
        design_report(self)
    }

    fn print_design(&self) {
        print_design(&self.plan.name, self);
        print_before_run(self);
    }

    fn print_metrics(&self, r: &RunSummary) {
        let m = &r.metrics;
        println!(
            "tracking      rms |e| = {}, max |e| = {}  (over {} evaluation points)",
            num(m.rms_e),
            num(m.max_e),
            m.points
        );
        println!(
            "final window  rms |e| = {}, max |e| = {}  (from t = {} s; predicted final bound {})",
            num(m.rms_e_final),
            num(m.max_e_final),
            num(m.final_window_start),
            if r.guarantee.theorem.is_some() {
                num(r.guarantee.predicted_final_e1)
            } else {
                "none for this law".into()
            }
        );
    }

    fn print_estimates(&self, r: &RunSummary) {
        let m = &r.metrics;
        println!(
            "input         max |u| = {}, rms u = {}, chattering = {} per s",
            num(m.max_u),
            num(m.rms_u),
            num(m.chattering)
        );
        println!(
            "estimates     theta_hat = {:?} (true {:?}), stayed in box: {}",
            r.theta_hat_final
                .iter()
                .map(|v| (v * 1e4).round() / 1e4)
                .collect::<Vec<_>>(),
            r.theta_true,
            m.theta_hat_in_box
        );
    }

    fn figure(&self, rec: &Recording<Quantity>, g: &Guarantee) -> Figure {
        figure_for_run(self, rec, g)
    }
}
