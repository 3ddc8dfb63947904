//! The worker threads a study's runs go to, and the progress they report.

use anyhow::{Context, Result};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Progress reporting: a bar on a terminal, a few plain lines otherwise.
pub(super) struct Progress {
    bar: Option<indicatif::ProgressBar>,
    done: AtomicUsize,
    total: usize,
    quiet: bool,
}

impl Progress {
    /// A progress report of `total` runs (nothing at all when `quiet`).
    pub(super) fn new(total: usize, quiet: bool) -> Self {
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let b = indicatif::ProgressBar::new(total as u64);
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} runs  {elapsed} (eta {eta})",
            ) {
                b.set_style(style);
            }
            b
        });
        Self {
            bar,
            done: AtomicUsize::new(0),
            total,
            quiet,
        }
    }

    /// One more run done.
    pub(super) fn tick(&self) {
        let k = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        match &self.bar {
            Some(b) => b.inc(1),
            None if !self.quiet => {
                let step = (self.total / 10).max(1);
                if k.is_multiple_of(step) || k == self.total {
                    eprintln!("progress: {k}/{} runs", self.total);
                }
            }
            None => {}
        }
    }

    /// All runs done: clears the bar.
    pub(super) fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

/// A pool of `threads` worker threads (rayon's default without a number).
pub(super) fn pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(t) = threads {
        if t == 0 {
            crate::usage!("--threads 0: must be at least 1");
        }
        b = b.num_threads(t);
    }
    b.build().context("cannot start the worker threads")
}
