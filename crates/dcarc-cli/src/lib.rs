//! The library behind the `dcarc` command-line tool: running scenarios,
//! writing outputs atomically, and plotting. The binary is a thin layer over
//! it, so the same functions can be called from tests and scripts.
#![deny(missing_docs)]

pub mod arm;
pub mod compare;
pub mod exit;
pub mod figure;
pub mod output;
pub mod plot;
pub mod report;
pub mod robot;
pub mod run;
pub mod schema;
