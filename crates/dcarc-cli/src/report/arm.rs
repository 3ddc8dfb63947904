//! The manipulator kind's outputs: its design report (the core's
//! `ArmDesignReport`, the sampled estimates k_m, k_M, ζ, b_i and the box
//! corners' consistency, the gains as the law uses them), its terminal
//! summary (per joint, the whole arm, the estimated ζ), the final estimates by
//! parameter name and its figure ([`crate::arm::figure`]).

use super::{Estimate, Report};
use crate::plot::Figure;
use crate::run::num;
use dcarc_sim::arm::scenario::ArmLawKind;
use dcarc_sim::arm::{ArmQuantity, ArmRunSummary, ArmSetup};
use dcarc_sim::sim::{Guarantee, Recording};

/// The design of a manipulator scenario as JSON (`dcarc design --json`,
/// `summary.json` `design`): the core's report (rates, bounds, conditions,
/// region, DCAL's conditions), the sampled estimates (k_m, k_M, ζ with its
/// source — the word "estimate" when sampled — b_i per term, the box
/// corners' consistency) and the gains as the law uses them.
pub fn design_json(setup: &ArmSetup) -> serde_json::Value {
    let plan = &setup.plan;
    let g = setup.controller.gains();
    serde_json::json!({
        "law": plan.controller.kind(),
        "joints": plan.plant.joint_names,
        "params": plan.plant.param_names,
        "theorem": setup.theorem().map(|t| t.number()),
        "report": setup.report,
        "sampled": setup.sampled,
        "zeta": setup.sampled.zeta,
        "zeta_source": setup.sampled.zeta_source,
        "mu": setup.controller.mu(),
        "lambda": g.lambda.as_slice(),
        "b": setup.sampled.b,
        "predicted_final_e": setup.predicted_final_e(),
        "v0": setup.v0,
    })
}

/// The gist of the design for people.
fn print_design(setup: &ArmSetup) {
    let plan = &setup.plan;
    let r = &setup.report;
    let sd = &setup.sampled;
    println!(
        "design of {}: {} joints ({}), {} parameters, law = {}",
        plan.name,
        plan.joints(),
        plan.plant.joint_names.join(", "),
        plan.num_params(),
        plan.controller.kind().name()
    );
    match setup.theorem() {
        Some(th) => println!("  guarantee: {th}: {}", th.statement()),
        None => println!(
            "  guarantee: none (law = \"{}\" has no theorem in this theory)",
            plan.controller.kind().name()
        ),
    }
    println!(
        "  k_m = {:.6}, k_M = {:.6} (estimate: {} configurations; consistent box points: {} vertices, {} interior)",
        sd.k_m, sd.k_big_m, sd.q_samples, sd.theta_pool.0, sd.theta_pool.1
    );
    match sd.zeta_source {
        "estimate" => println!(
            "  zeta (R8) = {:?} (estimate: fitted {:?} x safety factor {}; not a proof, every run checks it)",
            sd.zeta,
            sd.zeta_fitted.unwrap_or_default(),
            sd.zeta_safety.unwrap_or(f64::NAN)
        ),
        "given" => println!("  zeta (R8) = {:?} (given)", sd.zeta),
        _ => {}
    }
    let bounded: Vec<&str> = sd
        .split
        .iter()
        .filter(|t| t.side == "bounded")
        .map(|t| t.param.as_str())
        .collect();
    if !bounded.is_empty() {
        println!(
            "  bounded part of the mismatch -> b_i = {:?}: {} (R-D then does not follow)",
            sd.b,
            bounded.join(", ")
        );
    }
    println!(
        "  box corners physically consistent: {} ({} of {} checked fail{}; {})",
        sd.corners.all_consistent,
        sd.corners.failed,
        sd.corners.checked,
        sd.corners
            .first_failure
            .as_ref()
            .map_or(String::new(), |f| format!(", e.g. {f}")),
        sd.corners.method
    );
    for c in r.conditions.as_slice() {
        let tag = if c.holds { " ok " } else { "FAIL" };
        println!(
            "  [{tag}] {:<62} lhs = {:<12.6} rhs = {:<12.6}",
            c.name, c.lhs, c.rhs
        );
    }
    match plan.controller.kind() {
        ArmLawKind::Arc => println!(
            "  R-A: lambda = {:.6}; ||s(inf)||^2 <= {:.4e}; ||e(inf)|| <= {:.4e}",
            r.lambda_a, r.final_s_sq_a, r.final_e_a
        ),
        ArmLawKind::Dcarc | ArmLawKind::Drc => {
            println!(
                "  R-C: mu = {:.6}, beta = {:.6}, c_s = {:.6}, lambda_W = {:.6}; W(inf) <= {:.4e}; ||e(inf)|| <= {:.4e}",
                r.mu, r.beta, r.c_s, r.lambda_w, r.final_w, r.final_e_c
            );
            println!(
                "  region of (R8): {:?} (2 max(W(0), eps/lambda_W)/beta = {:.4e}, e_max^2 = {:.4e})",
                r.region, r.region_lhs, r.region_rhs
            );
        }
        _ => {}
    }
}

impl Report for ArmSetup {
    fn design_json(&self) -> serde_json::Value {
        design_json(self)
    }

    fn print_design(&self) {
        print_design(self);
    }

    fn plant_tag(&self) -> Option<&'static str> {
        Some("manipulator")
    }

    fn estimates(&self, run: &ArmRunSummary) -> Option<Vec<Estimate>> {
        let pl = &self.plan.plant;
        Some(
            (0..self.plan.num_params())
                .filter(|&j| !pl.is_known(j))
                .map(|j| Estimate {
                    param: pl.param_names[j].clone(),
                    theta_hat: run.theta_hat_final[j],
                    theta: run.theta_true[j],
                    theta_min: pl.theta_min[j],
                    theta_max: pl.theta_max[j],
                })
                .collect(),
        )
    }

    fn scenario_note(&self, run: &ArmRunSummary) -> String {
        format!(" (manipulator, {} joints)", run.joints.len())
    }

    fn print_metrics(&self, r: &ArmRunSummary) {
        for j in &r.joints {
            println!(
                "joint {:<8} rms e = {:.4e}, max e = {:.4e}, final-window max e = {:.4e}; rms tau = {:.4}, torque noise = {:.3e}, chattering = {:.4e}/s",
                j.joint, j.rms_e, j.max_e, j.max_e_final, j.rms_tau, j.torque_noise, j.chattering
            );
        }
        println!(
            "whole arm     final-window max ||e|| = {:.4e} (predicted final bound {})",
            r.overall.max_e_final,
            if self.theorem().is_some() {
                format!("{:.4e}", self.predicted_final_e())
            } else {
                "none for this law".into()
            }
        );
        if self.sampled.zeta_source == "estimate" {
            println!(
                "zeta          [{}]: an estimate (sampled at design time, x {}), not a proof; this run's \
                 worst ratio to (R8) is in `estimated controller.zeta` below",
                self.sampled
                    .zeta
                    .iter()
                    .map(|&z| num(z))
                    .collect::<Vec<_>>()
                    .join(", "),
                self.sampled.zeta_safety.unwrap_or(f64::NAN)
            );
        }
    }

    fn figure(&self, rec: &Recording<ArmQuantity>, g: &Guarantee) -> Figure {
        crate::arm::figure(self, rec, g)
    }
}
