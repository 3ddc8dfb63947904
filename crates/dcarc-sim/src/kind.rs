//! What a plant kind implements to go down the one pipeline — file →
//! plan → design → run → report — so that the CLI, the studies and the Python
//! package drive every kind through the same code (docs/architecture.md).
//!
//! A kind is a folder ([`crate::siso`], [`crate::arm`]) with its file format,
//! its resolver, its design and its run (a [`crate::sim::Loop`] the engine
//! drives), whose designed scenario implements [`Designed`], and one line in
//! [`crate::Setup`] / [`crate::Plan`] (the registry: [`crate::any`]).

use crate::plan::{Horizon, Mode};
use crate::scenario::PlantKind;
use crate::sim::{
    Decimated, Finished, Observer, Progress, Quantity, RunReport, SimError, Theorem, Warning,
};
use serde::Serialize;

/// A designed scenario of some plant kind: what every tool needs of it.
pub trait Designed: Send + Sync {
    /// The columns of its rows.
    type Quantity: Quantity;
    /// The summary of a run (`summary.json`'s `run`).
    type Summary: RunReport + Serialize + Clone + Send + Sync + 'static;

    /// The plant kind.
    const KIND: PlantKind;

    /// The scenario's name.
    fn name(&self) -> &str;
    /// The law, as the scenario names it (`"dcarc"`, `"pid"`, …).
    fn law_name(&self) -> &'static str;
    /// Continuous or sampled.
    fn mode(&self) -> Mode;
    /// Length of the run, logging and the metrics' windows.
    fn horizon(&self) -> &Horizon;
    /// The theorem whose envelope a run checks (`None`: the law has none).
    fn theorem(&self) -> Option<Theorem>;
    /// The predicted final error bound of that theorem (`|e_1|`; an arm's
    /// `‖e‖`), NaN without one.
    fn predicted_final_error(&self) -> f64;
    /// Valid but doubtful settings (`None`: the kind gives no advice).
    fn warnings(&self) -> Option<Vec<Warning>> {
        None
    }
    /// The thinned recording a study keeps of a run for its overlay plots
    /// (default: about 4000 rows).
    fn study_recorder(&self) -> Decimated<Self::Quantity> {
        Decimated::for_horizon(self.horizon(), 4000)
    }
    /// Runs the scenario through the engine, sending logged rows to `obs` and
    /// the simulated time to `progress`; a run that stops early returns its
    /// summary up to there with the reason. Fails only when the run cannot
    /// start (the controller's initial state).
    fn simulate(
        &self,
        obs: &mut dyn Observer<Self::Quantity>,
        progress: Option<&Progress>,
    ) -> Result<Finished<Self::Summary>, SimError>;
}

/// Runs `setup` of any kind, sending logged rows to `obs`; returns the
/// summary, or why the run stopped early (the rows already recorded stay valid).
pub fn simulate<S: Designed>(
    setup: &S,
    obs: &mut dyn Observer<S::Quantity>,
) -> Result<S::Summary, SimError> {
    setup.simulate(obs, None)?.completed()
}
