//! Random grid tasks for scaling experiments, with the paper's kinds of cells: a start
//! (blue, `b`), two greens (`g1`, `g2`), one absorbing yellow (`y`), reds (`r`, a fraction
//! of the cells) and white cells (`w`), and the paper's specification.
//!
//! Deterministic per seed: attempt k draws from `ChaCha8Rng::seed_from_u64(seed)` on stream
//! k. An attempt is kept when the task is satisfiable from the start, i.e. the product
//! state of the start cell can reach an accepting state (breadth-first search in the
//! product, [`crate::Product::reach`]); otherwise the next stream is tried.

use crate::{Grid, MdpError, ModelSpec, Product, Task};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;

/// The paper's specification φ_cs (intended form; paper notes, "φ_goal as printed").
pub const PAPER_FORMULA: &str = "(r | y) | ((!r U y) & (!y U g1) & (!y U g2))";

/// The paper's φ_init.
pub const PAPER_INITIAL: &str = "!r & !y";

/// The paper's legend: map character → labels.
pub fn paper_legend() -> BTreeMap<char, Vec<String>> {
    [('B', "b"), ('Y', "y"), ('R', "r"), ('1', "g1"), ('2', "g2"), ('.', "w")]
        .into_iter()
        .map(|(c, l)| (c, vec![l.to_string()]))
        .collect()
}

/// How many attempts the generator makes before giving up.
pub const MAX_ATTEMPTS: u64 = 100;

/// A generator of random N×N grid tasks.
#[derive(Clone, Debug, PartialEq)]
pub struct GridTaskGen {
    /// Side length N (≥ 3: the start, the greens and the yellow take four cells, and the
    /// formula needs a red one).
    pub n: usize,
    /// The seed.
    pub seed: u64,
    /// Fraction of the cells that are red, in [0, 1), at least one cell's worth.
    pub obstacle_fraction: f64,
}

/// A parameter of [`GridTaskGen`], so that a caller can name the flag or field it came
/// from.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum GenParam {
    /// [`GridTaskGen::n`].
    Size,
    /// [`GridTaskGen::obstacle_fraction`].
    Obstacles,
}

/// A parameter of [`GridTaskGen`] that cannot give a task the task loader accepts.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct GenParamError {
    /// Which parameter.
    pub param: GenParam,
    /// What is wrong and what to use instead.
    pub message: String,
}

/// A generated task.
#[derive(Clone, Debug)]
pub struct GeneratedTask {
    /// The task (inline map, no demonstrations).
    pub task: Task,
    /// Its grid.
    pub grid: Grid,
    /// Which attempt (stream) succeeded.
    pub attempt: u64,
}

impl GridTaskGen {
    /// The number of red cells: the obstacle fraction of the N² cells, rounded, and at
    /// most all but the four cells of the start, the greens and the yellow.
    pub fn n_red(&self) -> usize {
        let n_cells = self.n.saturating_mul(self.n);
        let wanted = (self.obstacle_fraction * n_cells as f64).round();
        // `as` saturates (and NaN gives 0); the check refuses both.
        (wanted as usize).min(n_cells.saturating_sub(4))
    }

    /// Checks that the parameters give a task that the task loader accepts, before
    /// anything is allocated: a size within [`crate::limits::MAX_STATES`] with room for
    /// every kind of cell, and an obstacle fraction in [0, 1) that gives at least one red
    /// cell (the paper's formula speaks of `r`, and a task whose model has no `r` cell is
    /// refused as naming an unknown label).
    pub fn check(&self) -> Result<(), GenParamError> {
        let n = self.n;
        let size = |message: String| GenParamError { param: GenParam::Size, message };
        let obstacles = |message: String| GenParamError { param: GenParam::Obstacles, message };
        if n < 3 {
            return Err(size(format!(
                "size {n} is too small: the start, the two greens and the yellow take four \
                 cells and the formula needs a red one; use N ≥ 3"
            )));
        }
        crate::limits::check_states((n as u128) * (n as u128)).map_err(|e| {
            size(format!(
                "size {n}: the {n}×{n} grid has {e}; use a size of at most {}",
                crate::limits::MAX_STATES.isqrt()
            ))
        })?;
        let f = self.obstacle_fraction;
        if !(0.0..1.0).contains(&f) {
            return Err(obstacles(format!(
                "obstacle fraction {} is not in [0, 1); use e.g. 0.2",
                crate::Short(f)
            )));
        }
        if self.n_red() == 0 {
            return Err(obstacles(format!(
                "obstacle fraction {} gives no red cell on the {n}×{n} grid, and the paper's \
                 formula speaks of `r` (a task with no `r` cell does not load); use at least {} \
                 (one cell)",
                crate::Short(f),
                crate::Short(1.0 / (n * n) as f64)
            )));
        }
        Ok(())
    }

    /// Generate the task.
    pub fn generate(&self) -> Result<GeneratedTask, MdpError> {
        let n = self.n;
        self.check().map_err(|e| MdpError::Generator(e.message))?;
        let n_cells = n * n;
        let n_red = self.n_red();
        for attempt in 0..MAX_ATTEMPTS {
            let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
            rng.set_stream(attempt);
            // Partial Fisher–Yates: the first 4 + n_red cells of a random permutation.
            let mut cells: Vec<u32> = (0..n_cells as u32).collect();
            for i in 0..4 + n_red {
                let j = rng.random_range(i..n_cells);
                cells.swap(i, j);
            }
            let mut map = vec!['.'; n_cells];
            for (k, c) in ['B', '1', '2', 'Y'].into_iter().enumerate() {
                map[cells[k] as usize] = c;
            }
            for &c in &cells[4..4 + n_red] {
                map[c as usize] = 'R';
            }
            let rows: Vec<String> = map.chunks(n).map(|r| r.iter().collect()).collect();
            let grid = Grid::from_rows(&rows, paper_legend(), vec!["y".into()], 0.0)?;
            let mdp = grid.to_mdp()?;
            let product = Product::build(&mdp, PAPER_FORMULA, &ltl::BuildOptions::default())?;
            let start = crate::StateId(cells[0]);
            let ok = product.initial_of(start).is_some_and(|i| product.can_reach_accepting(i));
            if ok {
                let task = Task {
                    name: format!("grid-{n}-seed-{}", self.seed),
                    model: ModelSpec::Grid {
                        map: None,
                        rows: Some(rows),
                        legend: paper_legend(),
                        terminal: vec!["y".into()],
                        slip: 0.0,
                    },
                    initial: Some(PAPER_INITIAL.into()),
                    terminal: None,
                    formula: PAPER_FORMULA.into(),
                    semantics: ltl::Semantics::CoSafe,
                    demonstrations: None,
                    learning: Default::default(),
                };
                return Ok(GeneratedTask { task, grid, attempt });
            }
        }
        Err(MdpError::Generator(format!(
            "no satisfiable task in {MAX_ATTEMPTS} attempts (size {n}, seed {}, obstacles {}); lower the obstacle fraction",
            self.seed,
            crate::Short(self.obstacle_fraction)
        )))
    }
}
