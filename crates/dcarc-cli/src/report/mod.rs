//! What the CLI writes about a scenario, per plant kind: the design report
//! (`dcarc design`, `summary.json`'s `design`), the terminal summary of a run
//! and its figure. Each kind implements [`Report`] in a file of its own
//! (`siso.rs`, `arm.rs`); the commands are written once against it and reach
//! the typed setup through the one dispatch, [`with_report`].

mod arm;
mod siso;

pub use arm::design_json as arm_design_json;
pub use siso::{design_json, design_report, XiJson};

use crate::plot::Figure;
use anyhow::Result;
use dcarc_sim::sim::{Guarantee, Recording};
use dcarc_sim::{Designed, Setup};
use serde::Serialize;

/// A plant kind's outputs.
pub trait Report: Designed {
    /// The design as JSON (what `summary.json` holds under `design`).
    fn design_json(&self) -> serde_json::Value;
    /// What `dcarc design --json` prints: the design and what is checked before
    /// the run (default: [`Report::design_json`]).
    fn design_report(&self) -> Result<serde_json::Value> {
        Ok(self.design_json())
    }
    /// `dcarc design` for people.
    fn print_design(&self);
    /// The `plant` field of `summary.json` (`None`: the single-input default).
    fn plant_tag(&self) -> Option<&'static str> {
        None
    }
    /// The estimates at the end by parameter name (`None`: the kind names none).
    fn estimates(&self, _run: &Self::Summary) -> Option<Vec<Estimate>> {
        None
    }
    /// What follows the scenario's name on the terminal (e.g. `(manipulator, 2 joints)`).
    fn scenario_note(&self, _run: &Self::Summary) -> String {
        String::new()
    }
    /// The tracking metrics for people (before the guarantee).
    fn print_metrics(&self, run: &Self::Summary);
    /// The input and the estimates for people (after the guarantee).
    fn print_estimates(&self, _run: &Self::Summary) {}
    /// The figure of a run from its thinned recording; where the run is not
    /// covered (`g`), the panels that draw a theorem's bound say so.
    fn figure(&self, rec: &Recording<Self::Quantity>, g: &Guarantee) -> Figure;
}

/// One estimate at the end of a run.
#[derive(Debug, Serialize)]
pub struct Estimate {
    /// Parameter name.
    pub param: String,
    /// θ̂ at the end.
    pub theta_hat: f64,
    /// The true value at the end.
    pub theta: f64,
    /// The box.
    pub theta_min: f64,
    /// The box.
    pub theta_max: f64,
}

/// Generic work on a designed scenario of any kind ([`with_report`]).
pub trait Visit {
    /// What the work returns.
    type Output;
    /// The work, on the typed setup.
    fn visit<S: Report>(self, setup: &S) -> Self::Output;
}

/// Hands the typed setup of `setup` to `v`: the CLI's one dispatch on the kind.
pub fn with_report<V: Visit>(setup: &Setup, v: V) -> V::Output {
    match setup {
        Setup::Siso(s) => v.visit(&**s),
        Setup::Arm(s) => v.visit(&**s),
    }
}

/// `dcarc design`: the design of a scenario of any kind, as text or JSON.
pub fn design(path: &std::path::Path, json: bool) -> Result<()> {
    struct Design {
        json: bool,
    }
    impl Visit for Design {
        type Output = Result<()>;
        fn visit<S: Report>(self, setup: &S) -> Result<()> {
            if self.json {
                println!("{}", serde_json::to_string_pretty(&setup.design_report()?)?);
            } else {
                setup.print_design();
            }
            Ok(())
        }
    }
    with_report(&Setup::from_file(path)?, Design { json })
}
