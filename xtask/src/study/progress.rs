//! Runs in parallel (rayon) under a progress bar on stderr.

use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

/// Whether the studies show progress bars on stderr.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Progress {
    /// One bar per stage.
    Shown,
    /// None (tests).
    Hidden,
}

/// A bar of `n` runs named `prefix` (a hidden one with [`Progress::Hidden`]).
fn bar(n: usize, prefix: &str, progress: Progress) -> ProgressBar {
    if progress == Progress::Hidden {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new(n as u64);
    pb.set_style(
        ProgressStyle::with_template("{prefix:>9} [{bar:30}] {pos}/{len} runs {elapsed} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    pb.set_prefix(prefix.to_string());
    pb.enable_steady_tick(std::time::Duration::from_millis(250));
    pb
}

/// `run` of every job in parallel, the answers in the order of `jobs`, under a bar named
/// `stage` that shows the `id` of the last job done; the first error, after all ran.
pub(crate) fn fit_in_parallel<J: Sync, R: Send>(
    jobs: &[J],
    stage: &str,
    progress: Progress,
    id: impl Fn(&J) -> &str + Sync,
    run: impl Fn(&J) -> anyhow::Result<R> + Sync,
) -> anyhow::Result<Vec<R>> {
    let pb = bar(jobs.len(), stage, progress);
    let out: Vec<anyhow::Result<R>> = jobs
        .par_iter()
        .map(|job| {
            let r = run(job);
            pb.set_message(id(job).to_string());
            pb.inc(1);
            r
        })
        .collect();
    pb.finish_and_clear();
    out.into_iter().collect()
}

/// The number of cores this process may use.
pub(crate) fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}
