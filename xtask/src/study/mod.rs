//! What `reproduce-paper` and `robustness` share: the paper's task ([`load`]), the three
//! procedures of Figures 3 and 4 ([`Procedure`], run for a [`Budget`]), one learning run
//! ([`fit`] of a [`Spec`]) and its record ([`FitRecord`], the one copy of an
//! `irl::FitResult`'s fields), runs in parallel under a progress bar ([`fit_in_parallel`]),
//! the tolerant comparison of `--check` ([`compare`]) and the helpers of their tables
//! ([`sig`], [`TIE`], [`upper_right`]).
//!
//! Neither command reaches into the other: what both need is here.

pub(crate) mod compare;
pub(crate) mod experts;
mod procedure;
mod progress;
mod run;

use anyhow::Context;
use std::path::Path;

pub(crate) use procedure::{Budget, PROCEDURES, Procedure};
pub use progress::Progress;
pub(crate) use progress::{cores, fit_in_parallel};
pub(crate) use run::{FitRecord, Fitted, Spec, Variant, fit, fit_or_failure, nan_if_null};

/// The paper's Figure 3 numbers (paper notes, "What the paper reports"): case, min and
/// mean over S_I, θ.
pub(crate) const PAPER: [(u8, f64, f64, [f64; 5]); 3] = [
    (1, 6.90e-9, 0.304, [8.5176, 4.2678, -0.0442, -0.8208, 3.7336]),
    (2, 0.430, 0.954, [9.6090, 2.3128, 2.7393, -0.0121, 2.3221]),
    (3, 0.962, 0.999, [10.2010, 1.8908, 3.9550, 8.1854, 1.8855]),
];

/// Differences below this are ties when checking an ordering.
pub(crate) const TIE: f64 = 1e-3;

/// The paper's task, loaded, with its grid.
pub(crate) struct Paper {
    pub(crate) task: irl::LoadedTask,
    pub(crate) grid: mdp::Grid,
    /// The formula of Figure 4's task, φ_cs without φ_safe.
    pub(crate) no_safe: String,
}

impl Paper {
    /// The same task with the demonstrations `demos`.
    pub(crate) fn with_demos(&self, demos: Vec<mdp::Trajectory>) -> Paper {
        let mut task = self.task.clone();
        task.demonstrations = demos;
        Paper { task, grid: self.grid.clone(), no_safe: self.no_safe.clone() }
    }
}

/// Loads `task.ron` and Figure 4's `task-no-safe.ron` of `fixtures`.
pub(crate) fn load(fixtures: &Path) -> anyhow::Result<Paper> {
    let task_path = fixtures.join("task.ron");
    let task = irl::Task::load(&task_path)
        .with_context(|| format!("loading the paper's task {}", task_path.display()))?;
    let grid = task
        .grid
        .clone()
        .with_context(|| format!("{}: the paper's task must be a grid", task_path.display()))?;
    let ns_path = fixtures.join("task-no-safe.ron");
    let text = std::fs::read_to_string(&ns_path)
        .with_context(|| format!("reading Figure 4's task {}", ns_path.display()))?;
    let no_safe = irl::Task::parse(&text, &ns_path)
        .with_context(|| format!("parsing {}", ns_path.display()))?
        .formula;
    Ok(Paper { task, grid, no_safe })
}

/// `v` with `n` significant digits, in scientific notation outside [1e-3, 1e5).
pub(crate) fn sig(v: f64, n: usize) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-3..1e5).contains(&a) {
        let d = (n as i32 - 1 - a.log10().floor() as i32).max(0) as usize;
        format!("{v:.d$}")
    } else {
        format!("{v:.*e}", n - 1)
    }
}

/// Rows 1–3 × columns 8–10: the undemonstrated upper-right corner.
pub(crate) fn upper_right(name: &str) -> bool {
    rc(name).is_some_and(|(r, c)| r <= 3 && c >= 8)
}

/// (row, col) of `r{row}c{col}`.
pub(crate) fn rc(name: &str) -> Option<(usize, usize)> {
    let rest = name.strip_prefix('r')?;
    let (r, c) = rest.split_once('c')?;
    Some((r.parse().ok()?, c.parse().ok()?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_digits_and_cell_names() {
        assert_eq!(sig(0.0123456, 3), "0.0123");
        assert_eq!(sig(6.9e-9, 3), "6.90e-9");
        assert_eq!(rc("r10c5"), Some((10, 5)));
        assert!(upper_right("r3c8") && !upper_right("r4c8"));
    }
}
