//! Random grid maps with goals to visit in sequence, avoiding red: the robustness study's
//! generated world (`fixtures/grid20/`, written by `cargo xtask gen-sequence-grid`).
//!
//! An N×N map of white cells `.`, red cells `R` (label `r`, a fraction of the cells) and
//! k goals `1`, `2`, …, `k` (labels `g1` … `gk`), for the co-safe formula
//! [`sequence_formula`]
//!
//! ```text
//!   φ = !r U (g1 & (!r U (g2 & … (!r U gk))))
//! ```
//!
//! ("visit g1, then g2, …, then gk, never entering red before"). Deterministic per seed:
//! attempt j draws from `ChaCha8Rng::seed_from_u64(seed)` on stream j, first the goals
//! (distinct cells, any two at least N/2 apart in Manhattan distance, so that each leg
//! crosses a good part of the map), then the red cells (uniform over the other cells). An
//! attempt is kept when the white and goal cells form one 4-connected region (so every
//! start of S_I can reach every goal without touching red); otherwise the next stream is
//! tried, at most [`crate::generator::MAX_ATTEMPTS`] of them.

use crate::MdpError;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::VecDeque;

/// A generator of sequence-grid maps (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct SequenceGridGen {
    /// Side length N.
    pub n: usize,
    /// Number of goals k, visited in order.
    pub n_goals: usize,
    /// Fraction of the cells that are red, in [0, 1).
    pub red_fraction: f64,
    /// The seed.
    pub seed: u64,
}

/// A generated map.
#[derive(Clone, Debug, PartialEq)]
pub struct SequenceGrid {
    /// The map, one line per row (N lines of N characters).
    pub rows: Vec<String>,
    /// Which attempt (stream) succeeded.
    pub attempt: u64,
}

/// φ = !r U (g1 & (!r U (g2 & … (!r U gk)))) for k = `n_goals` (module docs).
pub fn sequence_formula(n_goals: usize) -> String {
    let mut phi = format!("g{n_goals}");
    for k in (1..n_goals).rev() {
        phi = format!("(g{k} & (!r U {phi}))");
    }
    format!("!r U {phi}")
}

impl SequenceGridGen {
    /// The map (module docs). An error when the parameters cannot give one (N < 2, no
    /// goal or more than 9, a red fraction outside [0, 1) or leaving no room) or when no
    /// attempt gives a connected map.
    pub fn generate(&self) -> Result<SequenceGrid, MdpError> {
        let n = self.n;
        let n_cells = n.saturating_mul(n);
        if n < 2 || n_cells > crate::limits::MAX_STATES {
            return Err(MdpError::Generator(format!("size {n} is not in [2, MAX_STATES^½]")));
        }
        if !(1..=9).contains(&self.n_goals) {
            return Err(MdpError::Generator(format!(
                "{} goals: the map has room for 1 to 9 (characters 1–9)",
                self.n_goals
            )));
        }
        if !(0.0..1.0).contains(&self.red_fraction) {
            return Err(MdpError::Generator(format!(
                "red fraction {} is not in [0, 1)",
                crate::Short(self.red_fraction)
            )));
        }
        let n_red = (self.red_fraction * n_cells as f64).round() as usize;
        if n_red + self.n_goals >= n_cells {
            return Err(MdpError::Generator(format!(
                "{n_red} red cells and {} goals leave no white cell on {n}×{n}",
                self.n_goals
            )));
        }
        for attempt in 0..crate::generator::MAX_ATTEMPTS {
            let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
            rng.set_stream(attempt);
            if let Some(rows) = self.try_once(&mut rng, n_red) {
                return Ok(SequenceGrid { rows, attempt });
            }
        }
        Err(MdpError::Generator(format!(
            "no connected {n}×{n} map with {} goals in {} attempts; lower the red fraction",
            self.n_goals,
            crate::generator::MAX_ATTEMPTS
        )))
    }

    /// One attempt: the map when it is connected, else `None`.
    fn try_once(&self, rng: &mut ChaCha8Rng, n_red: usize) -> Option<Vec<String>> {
        let n = self.n;
        let mut cells = vec![b'.'; n * n];
        let manhattan = |a: usize, b: usize| (a / n).abs_diff(b / n) + (a % n).abs_diff(b % n);
        let mut goals: Vec<usize> = Vec::new();
        // Rejection sampling of each goal; bounded so that a tight map fails the attempt.
        for _ in 0..self.n_goals {
            let cell = (0..1000)
                .map(|_| rng.random_range(0..n * n))
                .find(|&c| goals.iter().all(|&g| manhattan(c, g) >= n / 2))?;
            goals.push(cell);
        }
        for (k, &g) in goals.iter().enumerate() {
            cells[g] = b'1' + k as u8;
        }
        let mut placed = 0;
        while placed < n_red {
            let c = rng.random_range(0..n * n);
            if cells[c] == b'.' {
                cells[c] = b'R';
                placed += 1;
            }
        }
        connected(&cells, n)
            .then(|| cells.chunks(n).map(|row| String::from_utf8_lossy(row).into_owned()).collect())
    }
}

/// Whether the non-red cells of the n×n map `cells` form one 4-connected region.
fn connected(cells: &[u8], n: usize) -> bool {
    let Some(first) = cells.iter().position(|&c| c != b'R') else { return false };
    let mut seen = vec![false; cells.len()];
    seen[first] = true;
    let mut queue = VecDeque::from([first]);
    let mut count = 1;
    while let Some(c) = queue.pop_front() {
        let (r, col) = (c / n, c % n);
        let mut next = Vec::with_capacity(4);
        if r > 0 {
            next.push(c - n);
        }
        if r + 1 < n {
            next.push(c + n);
        }
        if col > 0 {
            next.push(c - 1);
        }
        if col + 1 < n {
            next.push(c + 1);
        }
        for d in next {
            if !seen[d] && cells[d] != b'R' {
                seen[d] = true;
                count += 1;
                queue.push_back(d);
            }
        }
    }
    count == cells.iter().filter(|&&c| c != b'R').count()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_formula_nests_the_goals_in_order() {
        assert_eq!(sequence_formula(1), "!r U g1");
        assert_eq!(sequence_formula(3), "!r U (g1 & (!r U (g2 & (!r U g3))))");
    }

    #[test]
    fn maps_are_seeded_connected_and_have_the_goals_apart() {
        let g = SequenceGridGen { n: 12, n_goals: 3, red_fraction: 0.2, seed: 5 };
        let a = g.generate().unwrap();
        assert_eq!(a, g.generate().unwrap());
        assert_ne!(a.rows, SequenceGridGen { seed: 6, ..g.clone() }.generate().unwrap().rows);
        let text: Vec<u8> = a.rows.concat().into_bytes();
        assert_eq!(text.len(), 144);
        assert!(connected(&text, 12));
        assert_eq!(text.iter().filter(|&&c| c == b'R').count(), 29);
        let pos = |ch: u8| text.iter().position(|&c| c == ch).unwrap();
        let (p1, p2, p3) = (pos(b'1'), pos(b'2'), pos(b'3'));
        for (x, y) in [(p1, p2), (p2, p3), (p1, p3)] {
            assert!((x / 12).abs_diff(y / 12) + (x % 12).abs_diff(y % 12) >= 6);
        }
        let err = SequenceGridGen { red_fraction: 0.99, ..g }.generate().unwrap_err();
        assert!(
            err.to_string().contains("leave no white cell")
                || err.to_string().contains("no connected"),
            "{err}"
        );
    }
}
