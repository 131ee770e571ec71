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
    /// Side length N (≥ 2).
    pub n: usize,
    /// The seed.
    pub seed: u64,
    /// Fraction of the cells that are red, in [0, 1).
    pub obstacle_fraction: f64,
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
    /// Generate the task.
    pub fn generate(&self) -> Result<GeneratedTask, MdpError> {
        let n = self.n;
        if n < 2 {
            return Err(MdpError::Generator(format!("size {n} is too small; use N ≥ 2")));
        }
        if !(0.0..1.0).contains(&self.obstacle_fraction) {
            return Err(MdpError::Generator(format!(
                "obstacle fraction {} is not in [0, 1)",
                self.obstacle_fraction
            )));
        }
        crate::limits::check_states((n as u128) * (n as u128)).map_err(|e| {
            MdpError::Generator(format!(
                "size {n}: the {n}×{n} grid has {e}; use a size of at most {}",
                crate::limits::MAX_STATES.isqrt()
            ))
        })?;
        let n_cells = n * n;
        let n_red = ((self.obstacle_fraction * n_cells as f64).round() as usize).min(n_cells - 4);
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
                    demonstrations: None,
                    learning: Default::default(),
                };
                return Ok(GeneratedTask { task, grid, attempt });
            }
        }
        Err(MdpError::Generator(format!(
            "no satisfiable task in {MAX_ATTEMPTS} attempts (size {n}, seed {}, obstacles {}); lower the obstacle fraction",
            self.seed, self.obstacle_fraction
        )))
    }
}
