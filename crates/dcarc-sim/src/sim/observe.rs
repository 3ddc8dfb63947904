//! What a run reports, whatever the plant kind: its columns, its logged rows and
//! the observers that receive them — an in-memory [`Recording`], a thinned
//! [`Decimated`] one for plots, a [`Tee`] of two, the CLI's CSV stream. Written
//! once: a kind names its quantities (a type implementing [`Quantity`], with
//! the name of each column) and fills each row; everything else is here.
//!
//! Column 0 of every run is the time `t`. The step status is stored as its code
//! ([`status_code`]: 0 ok, 1 saturated, 2 fault) and written as a word
//! ([`status_word`]).

use crate::plan::Horizon;
use dcarc::Status;
use std::fmt::Debug;

/// One quantity of a plant kind's rows: a column of `trajectory.csv`, of a
/// [`Recording`] and of the plots (the single-input `siso::Quantity`, the
/// manipulator's `arm::ArmQuantity`).
pub trait Quantity: Copy + PartialEq + Debug + Send + Sync + 'static {
    /// `true` for the step-status column (stored as [`status_code`], written as
    /// [`status_word`]).
    fn is_status(self) -> bool;
}

/// The columns of a run's rows, in order: each quantity with its name
/// (`trajectory.csv`'s header). Column 0 is the time.
#[derive(Debug, Clone, PartialEq)]
pub struct Columns<Q> {
    quantities: Vec<Q>,
    names: Vec<String>,
}

impl<Q: Quantity> Columns<Q> {
    /// The columns `quantities` with their `names` (one each).
    pub fn new(quantities: Vec<Q>, names: Vec<String>) -> Self {
        assert_eq!(quantities.len(), names.len(), "one name per column");
        Self { quantities, names }
    }

    /// The quantities, in column order.
    pub fn quantities(&self) -> &[Q] {
        &self.quantities
    }

    /// The column names, in order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Number of columns.
    pub fn len(&self) -> usize {
        self.quantities.len()
    }

    /// `true` without columns.
    pub fn is_empty(&self) -> bool {
        self.quantities.is_empty()
    }

    /// The column of `q`, if the run has it.
    pub fn position(&self, q: Q) -> Option<usize> {
        self.quantities.iter().position(|&c| c == q)
    }
}

/// One logged row: the value of every column of `columns`.
#[derive(Debug, Clone, Copy)]
pub struct Row<'a, Q> {
    /// The run's columns.
    pub columns: &'a Columns<Q>,
    /// One value per column (the status as its code).
    pub values: &'a [f64],
}

impl<Q: Quantity> Row<'_, Q> {
    /// The time of the row (column 0).
    pub fn t(&self) -> f64 {
        self.values[0]
    }

    /// The value of `q` in this row (NaN if the run has no such column).
    pub fn value(&self, q: Q) -> f64 {
        self.columns
            .position(q)
            .map_or(f64::NAN, |i| self.values[i])
    }
}

/// The code a row stores for a step status: 0 ok, 1 saturated, 2 fault.
pub fn status_code(s: Status) -> f64 {
    match s {
        Status::Ok => 0.0,
        Status::Saturated => 1.0,
        _ => 2.0,
    }
}

/// `ok`, `saturated` or `fault` (`other` for a status a later core adds), as
/// `trajectory.csv` writes a step's status.
pub fn status_name(s: Status) -> &'static str {
    match s {
        Status::Ok => "ok",
        Status::Saturated => "saturated",
        Status::Fault(_) => "fault",
        _ => "other",
    }
}

/// The word of a stored status code ([`status_code`]).
pub fn status_word(code: f64) -> &'static str {
    match code {
        0.0 => "ok",
        1.0 => "saturated",
        2.0 => "fault",
        _ => "other",
    }
}

/// Receives logged rows (an in-memory recording, a CSV stream, …).
pub trait Observer<Q> {
    /// Called once per logged row, in time order.
    fn record(&mut self, row: &Row<'_, Q>) -> Result<(), String>;

    /// `false` when every row is discarded, so that the run need not build them.
    fn wants_rows(&self) -> bool {
        true
    }
}

/// Discards everything (metrics only).
#[derive(Debug, Default, Clone, Copy)]
pub struct NullObserver;

impl<Q> Observer<Q> for NullObserver {
    fn record(&mut self, _row: &Row<'_, Q>) -> Result<(), String> {
        Ok(())
    }

    fn wants_rows(&self) -> bool {
        false
    }
}

/// Sends every row to two observers, the first first.
pub struct Tee<'a, Q>(pub &'a mut dyn Observer<Q>, pub &'a mut dyn Observer<Q>);

impl<Q> Observer<Q> for Tee<'_, Q> {
    fn record(&mut self, r: &Row<'_, Q>) -> Result<(), String> {
        self.0.record(r)?;
        self.1.record(r)
    }

    fn wants_rows(&self) -> bool {
        self.0.wants_rows() || self.1.wants_rows()
    }
}

/// An in-memory recording: one column per quantity of the rows it was given
/// (the columns of the first row).
#[derive(Debug, Clone, PartialEq)]
pub struct Recording<Q> {
    columns: Option<Columns<Q>>,
    data: Vec<Vec<f64>>,
}

impl<Q> Default for Recording<Q> {
    fn default() -> Self {
        Self {
            columns: None,
            data: Vec::new(),
        }
    }
}

impl<Q: Quantity> Recording<Q> {
    /// The quantities recorded, in column order (empty before the first row).
    pub fn columns(&self) -> &[Q] {
        self.columns.as_ref().map_or(&[], Columns::quantities)
    }

    /// The column names, in order (empty before the first row).
    pub fn names(&self) -> &[String] {
        self.columns.as_ref().map_or(&[], Columns::names)
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.data.first().map_or(0, Vec::len)
    }

    /// `true` before the first row.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The column of `q`, if recorded.
    pub fn get(&self, q: Q) -> Option<&[f64]> {
        let i = self.columns.as_ref()?.position(q)?;
        Some(&self.data[i])
    }

    /// The column of `q` (empty if not recorded).
    pub fn column(&self, q: Q) -> &[f64] {
        self.get(q).unwrap_or(&[])
    }

    /// The column called `name`, if recorded.
    pub fn by_name(&self, name: &str) -> Option<&[f64]> {
        let i = self.names().iter().position(|n| n == name)?;
        Some(&self.data[i])
    }

    /// The time column.
    pub fn t(&self) -> &[f64] {
        self.data.first().map_or(&[], Vec::as_slice)
    }

    /// Every column, in order.
    pub fn data(&self) -> &[Vec<f64>] {
        &self.data
    }
}

impl<Q: Quantity> Observer<Q> for Recording<Q> {
    fn record(&mut self, r: &Row<'_, Q>) -> Result<(), String> {
        if self.columns.is_none() {
            self.columns = Some(r.columns.clone());
            self.data = vec![Vec::new(); r.columns.len()];
        }
        for (col, &v) in self.data.iter_mut().zip(r.values) {
            col.push(v);
        }
        Ok(())
    }
}

/// Keeps every `stride`-th logged row in a [`Recording`] (plots of long runs,
/// whose full data goes to a stream), and optionally every row of a window.
#[derive(Debug, Clone)]
pub struct Decimated<Q> {
    /// The rows kept.
    pub rec: Recording<Q>,
    stride: u64,
    seen: u64,
    /// Rows with `t` in this window are all kept.
    window: Option<(f64, f64)>,
}

impl<Q> Default for Decimated<Q> {
    fn default() -> Self {
        Self {
            rec: Recording::default(),
            stride: 1,
            seen: 0,
            window: None,
        }
    }
}

impl<Q: Quantity> Decimated<Q> {
    /// Keeps about `max_rows` of the rows a run over `horizon` will log.
    pub fn for_horizon(horizon: &Horizon, max_rows: u64) -> Self {
        Self {
            rec: Recording::default(),
            stride: (horizon.rows() / max_rows.max(1)).max(1),
            seen: 0,
            window: None,
        }
    }

    /// Also keeps every row with `window.0 <= t <= window.1` (a zoom on the
    /// steady state, where thinning would hide the per-sample noise).
    pub fn keep_window(mut self, window: (f64, f64)) -> Self {
        self.window = Some(window);
        self
    }
}

impl<Q: Quantity> Observer<Q> for Decimated<Q> {
    fn record(&mut self, r: &Row<'_, Q>) -> Result<(), String> {
        let t = r.t();
        let keep = self.seen.is_multiple_of(self.stride)
            || self.window.is_some_and(|(a, b)| t >= a && t <= b);
        self.seen += 1;
        if keep {
            self.rec.record(r)?;
        }
        Ok(())
    }
}
