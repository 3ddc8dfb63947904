//! `dcarc compare`, `dcarc sweep` and `dcarc merge`: comparative studies
//! (docs/theory.md §7) with tables, plots, a Markdown and a self-contained HTML report,
//! and parameter sweeps that can be sharded over a batch scheduler.
//!
//! The pieces: `command` (`dcarc compare`: runs the study and writes its data, figures and
//! reports), `overlay` (the overlay figures of a condition), `bars` (the bar charts of the
//! main metrics), `table` (the results table and its glossary), `why` (the paragraph that
//! explains a verdict from the numbers), `report` (report.md and report.html), `markup`
//! (Markdown and HTML pieces), `sweep` (`dcarc sweep` and `dcarc merge`), `heatmap` (a
//! sweep's heat maps), `workers` (the worker threads and their progress), `files` (the CSV
//! files of results) and `timing` (the on-line time per controller call).

mod bars;
mod command;
mod files;
mod heatmap;
mod markup;
mod overlay;
mod report;
mod sweep;
mod table;
mod timing;
mod why;
mod workers;

pub use bars::{bar_charts, short_description, BAR_SIZE};
pub use command::{compare, strict_failures, CompareOutcome};
pub use heatmap::HEATMAP_SIZE;
pub use overlay::{arm_overlay_figures, overlay_figure, overlay_runs, OVERLAY_SIZE};
pub use sweep::{merge, parse_shard, sweep, SweepMeta};
pub use table::table_columns;
pub use why::verdict_reason;
