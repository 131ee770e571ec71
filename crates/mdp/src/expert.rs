//! The documented expert that generates the paper task's demonstrations
//! (`cargo xtask gen-demos`, `fixtures/paper/demos.ron`).
//!
//! Each demonstration is a shortest path in the grid from the blue cell (`b`) through the
//! two greens in a given order to the yellow cell (`y`), computed leg by leg (blue → first
//! green → second green → yellow) by breadth-first search. Every leg avoids red cells
//! (`r`) and the forbidden cells (for the paper: the upper-right corner, rows 1–3 ×
//! columns 8–10, which stays undemonstrated); the first leg also avoids the second green
//! and every leg but the last avoids yellow, so the order is as stated. Ties between
//! equally short moves are broken by a fixed preference over the moves. The paper's
//! expert uses both orders (g1 then g2, g2 then g1) × two preferences ("vertical first":
//! up, down, right, left; "horizontal first": right, left, up, down), four trajectories
//! `d1`…`d4`, which must be pairwise distinct.
//!
//! [`Expert::randomised`] is the same expert with the choices drawn from a seed (the order
//! of the greens, the tie-break preference, the start cell), for the robustness study
//! (`cargo xtask robustness`).

use crate::{ActionId, Grid, LoadedTask, Mdp, MdpError, StateId, Trajectory};
use std::collections::VecDeque;

/// "Vertical first": up, down, right, left.
pub const VERTICAL_FIRST: [u32; 4] = [0, 2, 1, 3];
/// "Horizontal first": right, left, up, down.
pub const HORIZONTAL_FIRST: [u32; 4] = [1, 3, 0, 2];

/// The expert's parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Expert {
    /// Label of the start cell.
    pub start: String,
    /// Label of the goal cell.
    pub goal: String,
    /// Labels never entered.
    pub avoid: Vec<String>,
    /// Cells (1-based row, col) never entered.
    pub forbidden: Vec<(usize, usize)>,
    /// The variants: waypoint labels in order, and the move preference.
    pub variants: Vec<(Vec<String>, [u32; 4])>,
}

impl Expert {
    /// The expert for the paper's task.
    pub fn paper() -> Expert {
        let forbidden = (1..=3).flat_map(|r| (8..=10).map(move |c| (r, c))).collect();
        let g12 = vec!["g1".to_string(), "g2".to_string()];
        let g21 = vec!["g2".to_string(), "g1".to_string()];
        Expert {
            start: "b".into(),
            goal: "y".into(),
            avoid: vec!["r".into()],
            forbidden,
            variants: vec![
                (g12.clone(), VERTICAL_FIRST),
                (g12, HORIZONTAL_FIRST),
                (g21.clone(), VERTICAL_FIRST),
                (g21, HORIZONTAL_FIRST),
            ],
        }
    }

    /// The demonstrations on a grid task, named `d1`, `d2`, … in variant order.
    pub fn demonstrations<L>(&self, task: &LoadedTask<L>) -> Result<Vec<Trajectory>, MdpError> {
        let start = Self::cell_with(&task.mdp, &self.start)?;
        let mut out: Vec<Trajectory> = Vec::new();
        for (k, (order, pref)) in self.variants.iter().enumerate() {
            let traj = self.path_through(task, start, order, pref, format!("d{}", k + 1))?;
            if let Some(same) = out.iter().find(|d| d.states == traj.states) {
                return Err(MdpError::Generator(format!(
                    "variants {} and {} give the same trajectory; change a preference",
                    same.name, traj.name
                )));
            }
            out.push(traj);
        }
        Ok(out)
    }

    /// The one cell labelled `label` (an error when there is none or more than one).
    fn cell_with(mdp: &Mdp, label: &str) -> Result<usize, MdpError> {
        let cells: Vec<usize> = (0..mdp.n_states()).filter(|&s| mdp.has_label(s, label)).collect();
        match cells.as_slice() {
            [s] => Ok(*s),
            _ => Err(MdpError::Generator(format!(
                "the expert needs exactly one cell labelled `{label}`, found {}",
                cells.len()
            ))),
        }
    }

    /// The grid of a task (the expert walks grids only).
    fn grid_of<L>(task: &LoadedTask<L>) -> Result<&Grid, MdpError> {
        task.grid.as_ref().ok_or_else(|| MdpError::Generator("the expert needs a grid task".into()))
    }

    /// Cells never entered: the avoided labels and the forbidden cells.
    fn blocked<L>(&self, task: &LoadedTask<L>) -> Result<Vec<bool>, MdpError> {
        let grid = Self::grid_of(task)?;
        let mdp = &task.mdp;
        Ok((0..mdp.n_states())
            .map(|s| {
                self.avoid.iter().any(|l| mdp.has_label(s, l))
                    || self.forbidden.contains(&grid.row_col(s))
            })
            .collect())
    }

    /// The shortest path from `start` through the cells labelled `order` to the goal, leg
    /// by leg, ties broken by `pref` (see the module docs), checked against the MDP.
    fn path_through<L>(
        &self,
        task: &LoadedTask<L>,
        start: usize,
        order: &[String],
        pref: &[u32; 4],
        name: String,
    ) -> Result<Trajectory, MdpError> {
        let grid = Self::grid_of(task)?;
        let mdp = &task.mdp;
        let blocked = self.blocked(task)?;
        let mut targets: Vec<usize> =
            order.iter().map(|l| Self::cell_with(mdp, l)).collect::<Result<_, _>>()?;
        targets.push(Self::cell_with(mdp, &self.goal)?);
        let mut states = vec![StateId(start as u32)];
        let mut actions = Vec::new();
        let mut here = start;
        for (leg, &target) in targets.iter().enumerate() {
            let mut leg_blocked = blocked.clone();
            // Later waypoints and the goal are not entered before their leg.
            for &later in &targets[leg + 1..] {
                leg_blocked[later] = true;
            }
            leg_blocked[target] = false;
            let path =
                shortest_path(mdp, grid, here, target, &leg_blocked, pref).ok_or_else(|| {
                    MdpError::Generator(format!(
                        "{name}: no path from {} to {}",
                        mdp.state_name(here),
                        mdp.state_name(target)
                    ))
                })?;
            for (a, s) in path {
                actions.push(a);
                states.push(StateId(s as u32));
            }
            here = target;
        }
        let traj = Trajectory { name, states, actions };
        traj.validate(mdp)?;
        Ok(traj)
    }

    /// `n` demonstrations of the *randomised* expert, drawn with ChaCha8 from `seed`: for
    /// each one, the order of the waypoints is a uniform permutation, the tie-break
    /// preference a uniform permutation of the four moves, and the start cell the start
    /// label's cell with probability ½, otherwise a uniform cell of S_I that is neither
    /// blocked (avoided label, forbidden cell) nor a waypoint nor the goal. The paths are
    /// as in [`Expert::demonstrations`]; draws may repeat (an expert may show the same
    /// path twice). Named `s{seed}-{k}`, k = 1…n. The first `m` of the `n` are the draws
    /// with `n = m`, so sets of increasing size from one seed are nested.
    pub fn randomised<L>(
        &self,
        task: &LoadedTask<L>,
        n: usize,
        seed: u64,
    ) -> Result<Vec<Trajectory>, MdpError> {
        use rand::seq::SliceRandom;
        use rand::{Rng, SeedableRng};
        let mdp = &task.mdp;
        let start = Self::cell_with(mdp, &self.start)?;
        let goal = Self::cell_with(mdp, &self.goal)?;
        let blocked = self.blocked(task)?;
        let mut waypoints: Vec<String> =
            self.variants.first().map(|(o, _)| o.clone()).unwrap_or_default();
        waypoints.sort();
        let special: Vec<usize> =
            waypoints.iter().map(|l| Self::cell_with(mdp, l)).collect::<Result<_, _>>()?;
        let starts: Vec<usize> = task
            .initial
            .iter()
            .map(|s| s.idx())
            .filter(|&s| !blocked[s] && s != goal && !special.contains(&s))
            .collect();
        if starts.is_empty() {
            return Err(MdpError::Generator(
                "the randomised expert has no start cell: every cell of S_I is blocked".into(),
            ));
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut out = Vec::with_capacity(n);
        for k in 0..n {
            let mut order = waypoints.clone();
            order.shuffle(&mut rng);
            let mut pref = [0u32, 1, 2, 3];
            pref.shuffle(&mut rng);
            let from = if rng.random_bool(0.5) {
                start
            } else {
                starts[rng.random_range(0..starts.len())]
            };
            out.push(self.path_through(task, from, &order, &pref, format!("s{seed}-{}", k + 1))?);
        }
        Ok(out)
    }
}

impl Expert {
    /// Every path the randomised expert ([`Expert::randomised`]) may walk from `start`:
    /// one per order of the waypoints × tie-break preference (every permutation of each,
    /// in lexicographic order), `None` where that choice has no path (a start inside a
    /// blocked region, which the randomised expert never draws). On a grid whose moves
    /// are deterministic the expert's satisfaction from `start` is the fraction of these
    /// paths the product accepts, each choice having the same probability.
    pub fn paths_from<L>(
        &self,
        task: &LoadedTask<L>,
        start: usize,
    ) -> Result<Vec<Option<Trajectory>>, MdpError> {
        let mut waypoints: Vec<String> =
            self.variants.first().map(|(o, _)| o.clone()).unwrap_or_default();
        waypoints.sort();
        // What every path needs (the grid, the cells of the labels): an error here is the
        // task's, not one choice's.
        self.blocked(task)?;
        for l in waypoints.iter().chain([&self.goal]) {
            Self::cell_with(&task.mdp, l)?;
        }
        let mut out = Vec::new();
        for order in permutations(&waypoints) {
            for pref in permutations(&[0u32, 1, 2, 3]) {
                let pref = [pref[0], pref[1], pref[2], pref[3]];
                let name = format!("from-{}", task.mdp.state_name(start));
                out.push(self.path_through(task, start, &order, &pref, name).ok());
            }
        }
        Ok(out)
    }
}

/// Every permutation of `v`, in lexicographic order of positions (|v|! of them).
pub fn permutations<T: Clone>(v: &[T]) -> Vec<Vec<T>> {
    if v.len() <= 1 {
        return vec![v.to_vec()];
    }
    let mut out = Vec::new();
    for i in 0..v.len() {
        let mut rest = v.to_vec();
        let first = rest.remove(i);
        for mut tail in permutations(&rest) {
            tail.insert(0, first.clone());
            out.push(tail);
        }
    }
    out
}

/// Shortest path (actions and the states they lead to) from `from` to `to` over the
/// support of deterministic rows, avoiding `blocked` cells; ties broken by `pref`.
fn shortest_path(
    mdp: &Mdp,
    grid: &Grid,
    from: usize,
    to: usize,
    blocked: &[bool],
    pref: &[u32; 4],
) -> Option<Vec<(ActionId, usize)>> {
    let n = mdp.n_states();
    // Distance to `to` by backward BFS: predecessors of v are the u with a move u → v.
    let mut dist = vec![usize::MAX; n];
    dist[to] = 0;
    let mut queue = VecDeque::from([to]);
    while let Some(v) = queue.pop_front() {
        let (r, c) = grid.row_col(v);
        // Neighbours in the grid are the only possible predecessors.
        let mut cand = vec![v];
        if r > 1 {
            cand.push(grid.state_idx(r - 1, c));
        }
        if r < grid.n_rows() {
            cand.push(grid.state_idx(r + 1, c));
        }
        if c > 1 {
            cand.push(grid.state_idx(r, c - 1));
        }
        if c < grid.n_cols() {
            cand.push(grid.state_idx(r, c + 1));
        }
        for u in cand {
            if dist[u] != usize::MAX || blocked[u] {
                continue;
            }
            let moves_to_v =
                mdp.rows(u).any(|row| mdp.deterministic_target(row) == Some(v) && u != v);
            if moves_to_v {
                dist[u] = dist[v] + 1;
                queue.push_back(u);
            }
        }
    }
    if dist[from] == usize::MAX {
        return None;
    }
    let mut path = Vec::with_capacity(dist[from]);
    let mut s = from;
    while s != to {
        let step = pref.iter().find_map(|&a| {
            let row = mdp.row_of(s, ActionId(a))?;
            let t = mdp.deterministic_target(row)?;
            (!blocked[t] && dist[t] != usize::MAX && dist[t] + 1 == dist[s])
                .then_some((ActionId(a), t))
        })?;
        path.push(step);
        s = step.1;
    }
    Some(path)
}

/// The text of `fixtures/paper/demos.ron`: [`Expert::paper`]'s demonstrations on the
/// paper's task, with a header saying how they were made.
pub fn paper_demos_ron<L>(task: &LoadedTask<L>) -> Result<String, MdpError> {
    let demos = Expert::paper().demonstrations(task)?;
    let mut out = String::from(
        "// Generated by `cargo xtask gen-demos` (mdp::expert::Expert::paper); do not edit.\n\
         // Shortest paths from the blue cell: d1, d2 visit g1 then g2; d3, d4 g2 then g1;\n\
         // d1, d3 break ties vertical first, d2, d4 horizontal first. All avoid red and\n\
         // rows 1-3 x columns 8-10, and end at yellow.\n",
    );
    out.push_str(&crate::demo::demonstrations_to_ron(&demos, &task.mdp));
    Ok(out)
}
