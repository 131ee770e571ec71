//! Grid worlds: an ASCII map and a legend (character → labels) become a labelled MDP with
//! the four moves `up, right, down, left` (ActionId 0..3, in that order).
//!
//! ```text
//!   col:  1 2 3          state index = (row − 1)·cols + (col − 1)
//!   row 1 . Y .          state name  = r{row}c{col} (1-based, top left is r1c1)
//!   row 2 B . R
//! ```
//!
//! A move off the grid stays put. With slip probability p the intended move happens with
//! probability 1 − p and each of the three other moves with p/3 (targets that coincide
//! are merged). A cell is terminal (no actions, value 0) when one of its labels is listed
//! as terminal (paper notes, "Terminal states").

use crate::{ActionId, Mdp, MdpBuilder, MdpError, StateId};
use std::collections::BTreeMap;

/// The moves, in [`ActionId`] order.
pub const GRID_ACTIONS: [&str; 4] = ["up", "right", "down", "left"];

/// (Δrow, Δcol) of each move.
const MOVES: [(i64, i64); 4] = [(-1, 0), (0, 1), (1, 0), (0, -1)];

/// A rectangular grid world: the cells of the map and what they mean.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Grid {
    n_rows: usize,
    n_cols: usize,
    cells: Vec<char>,
    legend: BTreeMap<char, Vec<String>>,
    terminal: Vec<String>,
    slip: f64,
}

/// The one check of a grid world's slip probability p (the intended move with
/// probability 1 − p, each other move with p/3): p ∈ [0, 1). The error is the message, for the
/// caller to place (a map's, a task file's field `model.slip`, a flag, a keyword).
pub fn check_slip(slip: f64) -> Result<(), String> {
    if (0.0..1.0).contains(&slip) {
        return Ok(());
    }
    Err(format!("slip probability {} is not in [0, 1); use e.g. 0.0 or 0.1", crate::Short(slip)))
}

impl Grid {
    /// Parse `map` (one row per line; whitespace inside a line and blank lines are
    /// ignored) with `legend` (every character of the map must be in it), the labels
    /// that make a cell terminal, and the slip probability in [0, 1).
    pub fn parse(
        map: &str,
        legend: BTreeMap<char, Vec<String>>,
        terminal: Vec<String>,
        slip: f64,
    ) -> Result<Grid, MdpError> {
        let mut cells = Vec::new();
        let mut n_rows = 0;
        let mut n_cols = 0;
        for (line_no, line) in map.lines().enumerate() {
            let mut row: Vec<(usize, char)> = Vec::new();
            for (col, c) in line.chars().enumerate() {
                if !c.is_whitespace() {
                    row.push((col + 1, c));
                }
            }
            if row.is_empty() {
                continue;
            }
            for &(col, c) in &row {
                if !legend.contains_key(&c) {
                    return Err(MdpError::GridMap {
                        line: line_no + 1,
                        col,
                        message: format!("character `{c}` is not in the legend; add it"),
                    });
                }
            }
            if n_rows == 0 {
                n_cols = row.len();
            } else if row.len() != n_cols {
                return Err(MdpError::GridMap {
                    line: line_no + 1,
                    col: 1,
                    message: format!(
                        "row has {} cells but the first row has {n_cols}; make the map rectangular",
                        row.len()
                    ),
                });
            }
            cells.extend(row.into_iter().map(|(_, c)| c));
            n_rows += 1;
            crate::limits::check_states(cells.len() as u128).map_err(|e| MdpError::GridMap {
                line: line_no + 1,
                col: 1,
                message: format!("the map has {e}; use a smaller map"),
            })?;
        }
        if n_rows == 0 {
            return Err(MdpError::GridMap { line: 1, col: 1, message: "the map is empty".into() });
        }
        check_slip(slip).map_err(|message| MdpError::GridMap { line: 1, col: 1, message })?;
        Ok(Grid { n_rows, n_cols, cells, legend, terminal, slip })
    }

    /// Parse a map given as rows of characters (see [`Grid::parse`]).
    pub fn from_rows(
        rows: &[String],
        legend: BTreeMap<char, Vec<String>>,
        terminal: Vec<String>,
        slip: f64,
    ) -> Result<Grid, MdpError> {
        Grid::parse(&rows.join("\n"), legend, terminal, slip)
    }

    /// Number of rows.
    pub fn n_rows(&self) -> usize {
        self.n_rows
    }

    /// Number of columns.
    pub fn n_cols(&self) -> usize {
        self.n_cols
    }

    /// Number of cells (= states).
    pub fn n_states(&self) -> usize {
        self.cells.len()
    }

    /// The map character at 1-based (`row`, `col`).
    pub fn cell(&self, row: usize, col: usize) -> Option<char> {
        (1..=self.n_rows).contains(&row).then_some(())?;
        (1..=self.n_cols).contains(&col).then_some(())?;
        Some(self.cells[self.state_idx(row, col)])
    }

    /// The map characters, row-major.
    pub fn cells(&self) -> &[char] {
        &self.cells
    }

    /// The legend: character → labels.
    pub fn legend(&self) -> &BTreeMap<char, Vec<String>> {
        &self.legend
    }

    /// The labels that make a cell terminal.
    pub fn terminal_labels(&self) -> &[String] {
        &self.terminal
    }

    /// The slip probability.
    pub fn slip(&self) -> f64 {
        self.slip
    }

    /// State index of 1-based (`row`, `col`): (row − 1)·cols + (col − 1).
    pub fn state_idx(&self, row: usize, col: usize) -> usize {
        (row - 1) * self.n_cols + (col - 1)
    }

    /// 1-based (row, col) of state index `s`.
    pub fn row_col(&self, s: usize) -> (usize, usize) {
        (s / self.n_cols + 1, s % self.n_cols + 1)
    }

    /// The name of the state at 1-based (`row`, `col`): `r{row}c{col}`.
    pub fn state_name(row: usize, col: usize) -> String {
        format!("r{row}c{col}")
    }

    /// The labels of cell `s`.
    pub fn labels(&self, s: usize) -> &[String] {
        self.legend.get(&self.cells[s]).map(Vec::as_slice).unwrap_or(&[])
    }

    /// Whether cell `s` is terminal.
    pub fn is_terminal(&self, s: usize) -> bool {
        self.labels(s).iter().any(|l| self.terminal.contains(l))
    }

    /// The cell a move leads to (off the grid: stay put).
    pub fn step(&self, s: usize, a: usize) -> usize {
        let (r, c) = self.row_col(s);
        let (dr, dc) = MOVES[a];
        let (nr, nc) = (r as i64 + dr, c as i64 + dc);
        if nr < 1 || nc < 1 || nr > self.n_rows as i64 || nc > self.n_cols as i64 {
            s
        } else {
            self.state_idx(nr as usize, nc as usize)
        }
    }

    /// The map as text, one row per line.
    pub fn render(&self) -> String {
        let mut out = String::with_capacity(self.cells.len() + self.n_rows);
        for row in self.cells.chunks(self.n_cols) {
            out.extend(row.iter());
            out.push('\n');
        }
        out
    }

    /// The labelled MDP of the grid. Every non-terminal cell is initial (a task narrows
    /// S_I with its `initial` formula).
    pub fn to_mdp(&self) -> Result<Mdp, MdpError> {
        let n = self.cells.len();
        let mut b = MdpBuilder::new(GRID_ACTIONS.iter().map(|a| a.to_string()).collect());
        b.reserve(n, 4 * n, if self.slip > 0.0 { 16 * n } else { 4 * n });
        for s in 0..n {
            let (r, c) = self.row_col(s);
            b.add_state_owned(Grid::state_name(r, c), self.labels(s).to_vec());
        }
        let mut any_initial = false;
        let mut row: Vec<(StateId, f64)> = Vec::with_capacity(4);
        for s in 0..n {
            let sid = StateId(s as u32);
            if self.is_terminal(s) {
                b.set_terminal(sid);
                continue;
            }
            b.set_initial(sid);
            any_initial = true;
            for a in 0..4 {
                row.clear();
                row.push((StateId(self.step(s, a) as u32), 1.0 - self.slip));
                if self.slip > 0.0 {
                    for other in (0..4).filter(|&o| o != a) {
                        let t = StateId(self.step(s, other) as u32);
                        let p = self.slip / 3.0;
                        match row.iter_mut().find(|(u, _)| *u == t) {
                            Some(e) => e.1 += p,
                            None => row.push((t, p)),
                        }
                    }
                }
                b.add_row(sid, ActionId(a as u32), &row);
            }
        }
        if !any_initial {
            return Err(MdpError::GridMap {
                line: 1,
                col: 1,
                message: "every cell is terminal; the MDP has no initial state".into(),
            });
        }
        b.build()
    }
}

#[cfg(test)]
mod tests {
    use super::check_slip;

    #[test]
    fn a_slip_probability_is_in_zero_to_one_excluding_one() {
        let cases = [
            (0.0, None),
            (0.1, None),
            (0.999, None),
            (1.0, Some("slip probability 1 is not in [0, 1); use e.g. 0.0 or 0.1")),
            (-1e-300, Some("slip probability -1e-300 is not in [0, 1)")),
            (f64::NAN, Some("slip probability NaN is not in [0, 1)")),
            (f64::INFINITY, Some("is not in [0, 1)")),
        ];
        for (slip, want) in cases {
            match (check_slip(slip), want) {
                (Ok(()), None) => {}
                (Err(e), Some(w)) => assert!(e.contains(w), "{slip}: {e}"),
                (got, want) => panic!("{slip}: {got:?}, want {want:?}"),
            }
        }
    }
}
