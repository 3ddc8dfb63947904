//! Comparative studies and parameter sweeps (docs/theory.md §7): one base scenario, a
//! list of controllers, a list of conditions, seeded Monte Carlo
//! repetitions, and verdicts on the paper's claims computed from the numbers.
//!
//! A study file is TOML:
//!
//! ```toml
//! name = "claim3_noise"
//! base = "../first_order_dcarc_sampled.toml"   # relative to the study file
//! seeds = 4                                    # Monte Carlo repetitions
//!
//! [[controllers]]
//! name = "DCARC"
//! set = { law = "dcarc" }                      # overrides of [controller] keys
//!
//! [[conditions]]
//! name = "noise x10"
//! set = { noise_scale = 10.0, "simulation.t_end" = 5.0 }
//! ```
//!
//! A top-level `set` applies to every run. Condition keys are dotted paths into the scenario (`"sensor.quantum"`,
//! `"plant.disturbance"`, …) or one of the study parameters:
//! `gamma_scale` (multiplies every Γ_i), `noise_scale` (multiplies every
//! sensor noise σ_i), `quantum_scale`, and `disturbance_off = true` (the
//! plant's Δ is set to zero while the controller keeps the designed bound δ).
//! Repetition `s` adds `s` to the sensor seed and to the seed of a
//! `random_smooth` Δ.
//!
//! Results are deterministic: every job is a pure function of the study and
//! its index, and jobs are collected in index order whatever the number of
//! worker threads. The only non-deterministic figure, the on-line time per
//! controller step, is kept out of the results and measured separately.

pub use crate::any::AnyRecording as StudyRecording;
use crate::any::{law_reads, AnyRecording, Plan, Setup};
use crate::error::FieldError;
use crate::kind::Designed;
use crate::scenario::{parse_toml, Document, FileKind, PlantKind, ScenarioError};
use crate::sim::{NullObserver, RunStatus};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// A loaded study: the spec and its base scenario document.
#[derive(Debug, Clone)]
pub struct Study {
    /// The spec.
    pub spec: StudySpec,
    /// The base scenario as a TOML table.
    pub base: toml::Table,
    /// Where the study file lives.
    pub path: PathBuf,
    /// The base's plant kind (its `[plant] kind`, read once with the base).
    pub kind: PlantKind,
}

/// The steady-state window the arm overlay plots zoom into
/// ([`Horizon::zoom_window`](crate::plan::Horizon::zoom_window)).
pub fn zoom_window(h: &crate::plan::Horizon) -> (f64, f64) {
    h.zoom_window()
}

/// One simulation of a study.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// Index (the order of results).
    pub index: usize,
    /// Controller index.
    pub controller: usize,
    /// Condition index (or grid point for a sweep).
    pub condition: usize,
    /// Repetition.
    pub seed: u32,
}

fn field(path: &str, value: impl std::fmt::Display, rule: impl Into<String>) -> ScenarioError {
    ScenarioError::Field(FieldError::new(path, value, rule))
}

impl Study {
    /// Reads a study file and its base scenario; checks names and sizes.
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| ScenarioError::Io(format!("{}: {e}", path.display())))?;
        let spec: StudySpec =
            parse_toml(&text).map_err(|e| match crate::scenario::file_kind(&text) {
                Some(FileKind::Scenario) => ScenarioError::WrongKind {
                    found: FileKind::Scenario,
                },
                _ => e,
            })?;
        let base_path = path.parent().unwrap_or(Path::new(".")).join(&spec.base);
        let base = Document::from_file(&base_path).map_err(|e| match e {
            ScenarioError::Io(why) => ScenarioError::Io(format!("base = {:?}: {why}", spec.base)),
            e => e,
        })?;
        Self::new(spec, base.table, path.to_path_buf())
    }

    /// Validates a study against its base scenario (every variant must build).
    pub fn new(
        mut spec: StudySpec,
        base: toml::Table,
        path: PathBuf,
    ) -> Result<Self, ScenarioError> {
        if spec.controllers.is_empty() {
            return Err(field(
                "controllers",
                "[]",
                "a study needs at least one controller",
            ));
        }
        if spec.seeds == 0 || spec.seeds > 10_000 {
            return Err(field("seeds", spec.seeds, "must be in 1..=10000"));
        }
        if spec.conditions.is_empty() {
            spec.conditions.push(Variant {
                name: "nominal".into(),
                set: toml::Table::new(),
            });
        }
        for (what, list) in [
            ("controllers", &spec.controllers),
            ("conditions", &spec.conditions),
        ] {
            for (i, v) in list.iter().enumerate() {
                if list.iter().take(i).any(|w| w.name == v.name) {
                    return Err(field(
                        &format!("{what}[{i}].name"),
                        &v.name,
                        "names must be unique",
                    ));
                }
            }
        }
        if let Some(sw) = &spec.sweep {
            if sw.axes.is_empty() || sw.axes.len() > 2 {
                return Err(field(
                    "sweep.axes",
                    sw.axes.len(),
                    "a sweep has one or two axes",
                ));
            }
            for (i, a) in sw.axes.iter().enumerate() {
                if a.values.is_empty() || a.values.iter().any(|v| !v.is_finite()) {
                    return Err(field(
                        &format!("sweep.axes[{i}].values"),
                        format!("{:?}", a.values),
                        "needs finite values",
                    ));
                }
            }
        }
        if let Some(c) = &spec.claim {
            for (key, v) in [
                ("claim.saturation_max", c.saturation_max),
                ("claim.edge_rate_max", c.edge_rate_max),
            ] {
                if let Some(x) = v {
                    if !(x.is_finite() && x >= 0.0) {
                        return Err(field(key, x, "must be finite and >= 0"));
                    }
                }
            }
            if c.settle_at == SettleAt::Largest {
                // "Largest" is the last in file order: the Γ multipliers must ascend.
                let g: Vec<Option<f64>> = spec
                    .conditions
                    .iter()
                    .map(|k| k.set.get("gamma_scale").and_then(number))
                    .collect();
                let ascending = g.iter().all(Option::is_some) && g.windows(2).all(|w| w[0] < w[1]);
                if !ascending {
                    return Err(field(
                        "claim.settle_at",
                        "\"largest\"",
                        "needs every condition to set gamma_scale, in ascending order",
                    ));
                }
            }
            if c.metrics.as_ref().is_some_and(|m| m.is_empty()) {
                return Err(field("claim.metrics", "[]", "needs at least one metric"));
            }
            if c.kind == ClaimKind::FastAdaptation
                && !c.tolerance.is_some_and(|t| t > 0.0 && t.is_finite())
            {
                return Err(field(
                    "claim.tolerance",
                    format!("{:?}", c.tolerance),
                    "fast_adaptation needs a finite tolerance > 0",
                ));
            }
        }
        let kind = Document::kind_of(&base)?;
        let study = Self {
            spec,
            base,
            path,
            kind,
        };
        // Every controller × condition must give a valid scenario.
        for ci in 0..study.spec.controllers.len() {
            for ki in 0..study.spec.conditions.len() {
                study
                    .plan(ci, &study.spec.conditions[ki].set, 0)
                    .map_err(|e| {
                        let who = format!(
                            "{} / {}",
                            study.spec.controllers[ci].name, study.spec.conditions[ki].name
                        );
                        match e {
                            ScenarioError::Field(f) => {
                                field(&f.path, &f.value, format!("{} (in {who})", f.rule))
                            }
                            other => ScenarioError::Parse {
                                path: who,
                                message: other.to_string(),
                            },
                        }
                    })?;
            }
        }
        Ok(study)
    }

    /// `true` for a manipulator base.
    pub fn manipulator(&self) -> bool {
        self.kind == PlantKind::Manipulator
    }

    /// The directory the base scenario's relative paths (a URDF) start from.
    pub fn base_dir(&self) -> PathBuf {
        let file = self
            .path
            .parent()
            .unwrap_or(Path::new("."))
            .join(&self.spec.base);
        file.parent()
            .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
    }

    /// The resolved scenario of controller `ci` under the overrides `cond`
    /// and repetition `seed` (parsed and resolved once, here).
    pub fn plan(&self, ci: usize, cond: &toml::Table, seed: u32) -> Result<Plan, ScenarioError> {
        let mut doc = self.base.clone();
        let ctrl = &self.spec.controllers[ci];
        {
            let c = doc
                .entry("controller")
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            let toml::Value::Table(ct) = c else {
                return Err(field("controller", "(not a table)", "must be a table"));
            };
            for (k, v) in &ctrl.set {
                set_path(ct, k, v.clone());
            }
            // A compared law does not inherit the base's keys it does not read
            // (PID has no Γ, k or ε; PD no Γ, ε or ζ); keys the controller sets
            // itself stay, so that a wrong one is still refused.
            if let Some(law) = ct.get("law").cloned() {
                ct.retain(|k, _| ctrl.set.contains_key(k) || law_reads(self.kind, &law, k));
            }
        }
        // δ as the base scenario tells it (parsed only: the document is
        // resolved once, below, after the study's parameters are applied).
        let original_delta = match self.kind {
            PlantKind::NormalForm => {
                parse_toml::<crate::siso::Scenario>(&toml::to_string(&doc).unwrap_or_default())
                    .ok()
                    .map(|s| s.delta())
            }
            _ => None,
        };
        for (k, v) in self.spec.set.iter().chain(cond) {
            apply_parameter(&mut doc, k, v, original_delta, self.kind)?;
        }
        if seed > 0 {
            bump_seeds(&mut doc, seed);
        }
        let name = format!("{}/{}", self.spec.name, ctrl.name);
        doc.insert("name".into(), toml::Value::String(name));
        let text =
            toml::to_string(&doc).map_err(|e| field("study", "(document)", e.to_string()))?;
        // A generated document: its errors carry no snippet, which would point
        // at no line of the user's files.
        Plan::from_document(&Document::generated(text, &self.base_dir(), self.kind))
    }

    /// The jobs of `dcarc compare`: controllers × conditions × seeds.
    pub fn compare_jobs(&self) -> Vec<Job> {
        let mut jobs = Vec::new();
        for controller in 0..self.spec.controllers.len() {
            for condition in 0..self.spec.conditions.len() {
                for seed in 0..self.spec.seeds {
                    jobs.push(Job {
                        index: jobs.len(),
                        controller,
                        condition,
                        seed,
                    });
                }
            }
        }
        jobs
    }

    /// The grid points of the sweep (each a set of overrides with its label),
    /// row-major over the axes; empty without `[sweep]`.
    pub fn grid(&self) -> Vec<(String, toml::Table)> {
        let Some(sw) = &self.spec.sweep else {
            return Vec::new();
        };
        let mut points = vec![(String::new(), toml::Table::new())];
        for a in &sw.axes {
            let mut next = Vec::new();
            for (label, set) in &points {
                for &v in &a.values {
                    let mut s = set.clone();
                    s.insert(a.name.clone(), toml::Value::Float(v));
                    let l = if label.is_empty() {
                        format!("{}={v}", a.name)
                    } else {
                        format!("{label};{}={v}", a.name)
                    };
                    next.push((l, s));
                }
            }
            points = next;
        }
        points
    }

    /// The jobs of `dcarc sweep`: controllers × grid points × seeds; with a
    /// shard `(i, n)` only the jobs whose index is `i` modulo `n`.
    pub fn sweep_jobs(&self, shard: Option<(usize, usize)>) -> Vec<Job> {
        let mut jobs = Vec::new();
        let points = self.grid().len();
        let mut index = 0;
        for controller in 0..self.spec.controllers.len() {
            for condition in 0..points {
                for seed in 0..self.spec.seeds {
                    if shard.is_none_or(|(i, n)| index % n == i) {
                        jobs.push(Job {
                            index,
                            controller,
                            condition,
                            seed,
                        });
                    }
                    index += 1;
                }
            }
        }
        jobs
    }
}

/// Sets `table[a][b]… = value` for the dotted path `key`.
fn set_path(table: &mut toml::Table, key: &str, value: toml::Value) {
    let mut parts = key.split('.').peekable();
    let mut t = table;
    while let Some(p) = parts.next() {
        if parts.peek().is_none() {
            t.insert(p.to_string(), value);
            return;
        }
        let entry = t
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if !entry.is_table() {
            *entry = toml::Value::Table(toml::Table::new());
        }
        let toml::Value::Table(inner) = entry else {
            return;
        };
        t = inner;
    }
}

fn get_path<'a>(table: &'a mut toml::Table, key: &str) -> Option<&'a mut toml::Value> {
    let mut parts = key.split('.');
    let first = parts.next()?;
    let mut v = table.get_mut(first)?;
    for p in parts {
        v = v.as_table_mut()?.get_mut(p)?;
    }
    Some(v)
}

fn number(v: &toml::Value) -> Option<f64> {
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

/// Multiplies the number, or every number of the array, at `path` by `factor`.
fn scale_array(doc: &mut toml::Table, path: &str, factor: f64) {
    match get_path(doc, path) {
        Some(toml::Value::Array(a)) => {
            for x in a.iter_mut() {
                if let Some(f) = number(x) {
                    *x = toml::Value::Float(f * factor);
                }
            }
        }
        Some(x) => {
            if let Some(f) = number(x) {
                *x = toml::Value::Float(f * factor);
            }
        }
        None => {}
    }
}

/// Applies one study parameter or dotted-path override to a scenario document.
fn apply_parameter(
    doc: &mut toml::Table,
    key: &str,
    v: &toml::Value,
    original_delta: Option<f64>,
    kind: PlantKind,
) -> Result<(), ScenarioError> {
    let manipulator = kind == PlantKind::Manipulator;
    let num = || number(v).ok_or_else(|| field(key, v, "must be a number"));
    let only = |arm: bool| -> Result<(), ScenarioError> {
        if arm == manipulator {
            Ok(())
        } else if arm {
            Err(field(
                key,
                v,
                "applies to manipulator scenarios only (single-input: quantum_scale)",
            ))
        } else {
            Err(field(
                key,
                v,
                "applies to single-input scenarios only (manipulators: encoder_bits, or a dotted path such as \"plant.disturbance\")",
            ))
        }
    };
    match key {
        "gamma_scale" => {
            let f = num()?;
            if !(f.is_finite() && f >= 0.0) {
                return Err(field(key, f, "must be finite and >= 0"));
            }
            scale_array(doc, "controller.gamma", f)
        }
        "noise_scale" => {
            let f = num()?;
            if !(f.is_finite() && f >= 0.0) {
                return Err(field(key, f, "must be finite and >= 0"));
            }
            for path in ["sensor.noise_std", "sensor.noise_std_q", "sensor.noise_std_dq"] {
                scale_array(doc, path, f);
            }
        }
        "quantum_scale" => {
            only(false)?;
            scale_array(doc, "sensor.quantum", num()?)
        }
        "encoder_bits" => {
            only(true)?;
            let b = num()?;
            if !(b.fract() == 0.0 && (1.0..=40.0).contains(&b)) {
                return Err(field(key, b, "must be a whole number of bits in 1..=40"));
            }
            let counts = toml::Value::Float(2f64.powi(b as i32));
            match get_path(doc, "sensor.encoder_counts") {
                Some(toml::Value::Array(a)) => a.iter_mut().for_each(|x| *x = counts.clone()),
                _ => set_path(doc, "sensor.encoder_counts", counts),
            }
        }
        "sample_rate_hz" => {
            let f = num()?;
            if !(f.is_finite() && f > 0.0) {
                return Err(field(key, f, "must be finite and > 0"));
            }
            set_path(doc, "simulation.sample_period", toml::Value::Float(1.0 / f));
        }
        "disturbance_off" => {
            only(false)?;
            let off = v.as_bool().ok_or_else(|| field(key, v, "must be true or false"))?;
            if off {
                // The controller keeps the bound it was designed with.
                if let Some(d) = original_delta {
                    set_path(doc, "plant.delta", toml::Value::Float(d));
                }
                let mut zero = toml::Table::new();
                zero.insert("kind".into(), toml::Value::String("zero".into()));
                set_path(doc, "plant.disturbance", toml::Value::Table(zero));
            }
        }
        _ if key.contains('.') => set_path(doc, key, v.clone()),
        _ => {
            return Err(field(
                key,
                v,
                "unknown study parameter: use gamma_scale, noise_scale, quantum_scale, encoder_bits, sample_rate_hz, disturbance_off or a dotted scenario path",
            ))
        }
    }
    Ok(())
}

fn bump_seeds(doc: &mut toml::Table, seed: u32) {
    let s = seed as i64;
    let sensor = doc
        .entry("sensor")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    if let toml::Value::Table(t) = sensor {
        let base = t.get("seed").and_then(|v| v.as_integer()).unwrap_or(0);
        t.insert("seed".into(), toml::Value::Integer(base.wrapping_add(s)));
    }
    if let Some(toml::Value::Table(d)) = get_path(doc, "plant.disturbance") {
        if d.get("kind").and_then(|k| k.as_str()) == Some("random_smooth") {
            let base = d.get("seed").and_then(|v| v.as_integer()).unwrap_or(0);
            d.insert("seed".into(), toml::Value::Integer(base.wrapping_add(s)));
        }
    }
    // A manipulator's true parameters drawn inside their box.
    if let Some(toml::Value::Table(r)) = get_path(doc, "plant.randomize") {
        let base = r.get("seed").and_then(|v| v.as_integer()).unwrap_or(0);
        r.insert("seed".into(), toml::Value::Integer(base.wrapping_add(s)));
    }
}

/// Runs one job; with `record`, also returns a thinned recording (≤ ~4000 rows;
/// manipulators also keep every row of the [`zoom_window`]).
pub fn run_job(
    study: &Study,
    job: &Job,
    sweep: bool,
    record: bool,
) -> (JobResult, Option<StudyRecording>) {
    let (cond_name, cond_set) = if sweep {
        study.grid().swap_remove(job.condition)
    } else {
        let c = &study.spec.conditions[job.condition];
        (c.name.clone(), c.set.clone())
    };
    let params = if sweep {
        cond_name.clone()
    } else {
        String::new()
    };
    let cname = study.spec.controllers[job.controller].name.clone();
    let fail = |status: RunStatus| {
        JobResult::missing(
            job.index,
            cname.clone(),
            cond_name.clone(),
            job.seed,
            params.clone(),
            status,
        )
    };
    let setup = match study
        .plan(job.controller, &cond_set, job.seed)
        .and_then(Setup::from_plan)
    {
        Ok(s) => s,
        Err(e) => return (fail(RunStatus::Failed(e.to_string())), None),
    };
    let row = fail(RunStatus::Completed);
    match &setup {
        Setup::Siso(s) => run_designed(&**s, row, record, AnyRecording::Siso),
        Setup::Arm(s) => run_designed(&**s, row, record, AnyRecording::Arm),
    }
}

/// Runs a designed job of any kind: the row of its metrics (or of how it
/// failed) and, with `record`, the kind's thinned recording.
fn run_designed<S: Designed>(
    setup: &S,
    row: JobResult,
    record: bool,
    wrap: fn(crate::sim::Recording<S::Quantity>) -> AnyRecording,
) -> (JobResult, Option<AnyRecording>) {
    let mut thin = setup.study_recorder();
    let res = if record {
        setup.simulate(&mut thin, None)
    } else {
        setup.simulate(&mut NullObserver, None)
    };
    let rec = record.then(|| wrap(thin.rec));
    let failed = |row: JobResult, e: &crate::sim::SimError| JobResult {
        status: RunStatus::from(e),
        ..row
    };
    match res {
        Ok(f) => match &f.stopped {
            None => (row.complete(&f.summary, setup.predicted_final_error()), rec),
            Some(e) => (failed(row, e), rec),
        },
        Err(e) => (failed(row, &e), rec),
    }
}

/// Runs jobs in parallel on the current rayon pool, calling `progress` after
/// each; results come back in job order (deterministic for any thread count).
/// Recordings are kept for seed 0 when `record_seed0`.
pub fn run_jobs(
    study: &Study,
    jobs: &[Job],
    sweep: bool,
    record_seed0: bool,
    progress: &(dyn Fn() + Sync),
) -> Vec<(JobResult, Option<StudyRecording>)> {
    jobs.par_iter()
        .map(|j| {
            let r = run_job(study, j, sweep, record_seed0 && j.seed == 0);
            progress();
            r
        })
        .collect()
}

mod claim;
mod result;
mod spec;
mod timing;

pub use result::{mean_std, summarize, summary_mean, JobResult, Metric, SummaryRow};
pub use spec::{Axis, ClaimKind, ClaimSpec, SettleAt, StudySpec, SweepSpec, Variant};

pub use claim::{broken_rule, evaluate_claim, tolerated, tolerated_run, Outcome, Verdict};
pub use timing::{
    time_arm_step, time_controller_step, time_interleaved, time_study_controller, StepTime,
    StepTiming, Timings,
};
