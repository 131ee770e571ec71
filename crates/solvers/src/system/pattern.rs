//! The structure of a system, made once per task: the active states, the strongly
//! connected components of their transition graph (Tarjan's algorithm) in reverse
//! topological order, and the compressed rows of P over the active indices renumbered
//! block by block, with the slot of every MDP transition.

use super::{NONE, StateSystem, SystemStats};
use crate::{SolverError, SolverOptions};
use mdp::Mdp;
use std::ops::Range;
use std::sync::Arc;

/// The compressed rows of P over the active indices: row pointers, sorted columns with
/// the diagonal explicit, the diagonal's slots, and the slot of each MDP transition
/// (`NONE` where its source or target is inactive).
struct Rows {
    row_ptr: Vec<usize>,
    col: Vec<u32>,
    diag: Vec<usize>,
    trans_slot: Vec<u32>,
}

impl StateSystem {
    /// Builds the structure for the states where `active` holds.
    pub(crate) fn new(
        mdp: &Mdp,
        active: &[bool],
        alpha: f64,
        opts: &SolverOptions,
    ) -> Result<Self, SolverError> {
        let n_states = mdp.n_states();
        let active_states: Vec<usize> = (0..n_states).filter(|&s| active[s]).collect();
        let n = active_states.len();
        let mut tmp_pos = vec![NONE; n_states];
        for (i, &s) in active_states.iter().enumerate() {
            tmp_pos[s] = i as u32;
        }
        let order = Self::components_in_solve_order(mdp, &active_states, &tmp_pos)?;
        let (block_of, ranges) = order;
        let mut state_of = vec![0u32; n];
        let mut pos_of = vec![NONE; n_states];
        let mut next: Vec<usize> = ranges.iter().map(|r| r.start).collect();
        // Within a block, keep the MDP's own order (good locality on grids).
        for (i, &s) in active_states.iter().enumerate() {
            let b = block_of[i];
            let p = next[b];
            next[b] += 1;
            state_of[p] = s as u32;
            pos_of[s] = p as u32;
        }
        let Rows { row_ptr, col, diag, trans_slot } =
            Self::compressed_rows(mdp, &state_of, &pos_of)?;
        let nnz = col.len();
        let mut sys = Self {
            alpha,
            opts: opts.clone(),
            state_of: Arc::new(state_of),
            row_ptr: Arc::new(row_ptr),
            col: Arc::new(col),
            p: vec![0.0; nnz],
            p_prec: None,
            diag: Arc::new(diag),
            trans_slot: Arc::new(trans_slot),
            blocks: Vec::new(),
            by_level: Default::default(),
            exact: false,
            nonneg: true,
            tol: opts.tol,
            max_iters: opts.max_iters,
            stop: crate::linalg::kernels::Stop::Backward,
            deadline: crate::budget::Deadline::NONE,
            stats: SystemStats { n, nnz, n_blocks: ranges.len(), ..Default::default() },
            scratch: Default::default(),
            scratch_t: Default::default(),
            spare: Default::default(),
        };
        for range in ranges {
            let block = sys.make_block(range);
            sys.blocks.push(block);
        }
        sys.exact = sys.blocks.iter().all(|b| b.solver.is_exact());
        sys.by_level = Arc::new(sys.group_levels());
        Ok(sys)
    }

    /// The strongly connected components of the active subgraph, numbered so that the
    /// blocks come sinks first (every transition leads to the same or an earlier block):
    /// each active index's block and each block's range of new indices. Tarjan's
    /// algorithm, iterative, on the active subgraph in compressed rows, finds them (no
    /// graph is built: that and Kosaraju's two passes were a large part of the set-up);
    /// they are then put in Kosaraju's order, reversed if need be.
    fn components_in_solve_order(
        mdp: &Mdp,
        active_states: &[usize],
        tmp_pos: &[u32],
    ) -> Result<(Vec<usize>, Vec<Range<usize>>), SolverError> {
        let n = active_states.len();
        // The active subgraph's successors, compressed (self-loops and repeats dropped).
        let mut adj_ptr = Vec::with_capacity(n + 1);
        adj_ptr.push(0usize);
        let mut adj: Vec<u32> = Vec::new();
        let mut mark = vec![NONE; n];
        for (i, &s) in active_states.iter().enumerate() {
            for r in mdp.rows(s) {
                for &t in mdp.transitions(r).0 {
                    let j = tmp_pos[t as usize];
                    if j != NONE && j as usize != i && mark[j as usize] != i as u32 {
                        mark[j as usize] = i as u32;
                        adj.push(j);
                    }
                }
            }
            adj_ptr.push(adj.len());
        }
        drop(mark);
        let (block_of, ranges) = Tarjan::new(n).components(&adj_ptr, &adj);
        // Number the blocks as petgraph's Kosaraju did before (the blocks' order changes
        // the order of additions in the sweeps, and so the last bits of every result).
        let order = Self::kosaraju_order(n, &adj_ptr, &adj, block_of, &ranges);
        if Self::is_lower(mdp, active_states, tmp_pos, &order) {
            return Ok(order);
        }
        let reversed = Self::reverse_blocks(order);
        if !Self::is_lower(mdp, active_states, tmp_pos, &reversed) {
            return Err(SolverError::Internal(
                "strongly connected components are not in topological order".into(),
            ));
        }
        Ok(reversed)
    }

    /// The components (`block_of`, their sizes in `ranges`) renumbered in the order in
    /// which `petgraph::algo::kosaraju_scc` on the graph of `adj` (built with its edges
    /// added source by source, in the order of `adj`) returns them: by decreasing latest
    /// finishing time, over a component's states, of its first pass, a depth-first
    /// post-order on the reversed graph from the states in increasing order, where a
    /// state's predecessors are pushed latest-added edge first (its linked lists).
    fn kosaraju_order(
        n: usize,
        adj_ptr: &[usize],
        adj: &[u32],
        block_of: Vec<usize>,
        ranges: &[Range<usize>],
    ) -> (Vec<usize>, Vec<Range<usize>>) {
        // Predecessors, compressed, each state's in increasing order of source (the order
        // their edges were added).
        let mut in_ptr = vec![0usize; n + 1];
        adj.iter().for_each(|&j| in_ptr[j as usize + 1] += 1);
        for j in 0..n {
            in_ptr[j + 1] += in_ptr[j];
        }
        let mut fill = in_ptr[..n].to_vec();
        let mut pred = vec![0u32; adj.len()];
        for i in 0..n {
            for &j in &adj[adj_ptr[i]..adj_ptr[i + 1]] {
                pred[fill[j as usize]] = i as u32;
                fill[j as usize] += 1;
            }
        }
        drop(fill);
        // petgraph's DfsPostOrder, step for step.
        let mut discovered = vec![false; n];
        let mut finished = vec![false; n];
        let mut latest = vec![0u32; ranges.len()];
        let mut time = 0u32;
        let mut stack: Vec<u32> = Vec::new();
        for root in 0..n {
            if discovered[root] {
                continue;
            }
            stack.clear();
            stack.push(root as u32);
            while let Some(&x) = stack.last() {
                let x = x as usize;
                if !discovered[x] {
                    discovered[x] = true;
                    for &p in pred[in_ptr[x]..in_ptr[x + 1]].iter().rev() {
                        if !discovered[p as usize] {
                            stack.push(p);
                        }
                    }
                } else {
                    stack.pop();
                    if !finished[x] {
                        finished[x] = true;
                        time += 1;
                        latest[block_of[x]] = latest[block_of[x]].max(time);
                    }
                }
            }
        }
        let mut blocks: Vec<usize> = (0..ranges.len()).collect();
        blocks.sort_unstable_by_key(|&b| std::cmp::Reverse(latest[b]));
        let mut new_of = vec![0usize; ranges.len()];
        let mut new_ranges = Vec::with_capacity(ranges.len());
        let mut start = 0;
        for (k, &b) in blocks.iter().enumerate() {
            new_of[b] = k;
            new_ranges.push(start..start + ranges[b].len());
            start += ranges[b].len();
        }
        (block_of.into_iter().map(|b| new_of[b]).collect(), new_ranges)
    }

    /// The same blocks in the reverse order.
    fn reverse_blocks(
        (block_of, ranges): (Vec<usize>, Vec<Range<usize>>),
    ) -> (Vec<usize>, Vec<Range<usize>>) {
        let nb = ranges.len();
        let mut new_ranges = Vec::with_capacity(nb);
        let mut start = 0;
        for r in ranges.iter().rev() {
            new_ranges.push(start..start + r.len());
            start += r.len();
        }
        (block_of.into_iter().map(|b| nb - 1 - b).collect(), new_ranges)
    }

    /// The compressed rows of P over the active indices (`state_of`, `pos_of`: the
    /// renumbering), columns sorted, diagonal explicit.
    fn compressed_rows(mdp: &Mdp, state_of: &[u32], pos_of: &[u32]) -> Result<Rows, SolverError> {
        let n = state_of.len();
        // Compressed rows of P over active indices, columns sorted, diagonal explicit.
        let mut row_ptr = Vec::with_capacity(n + 1);
        row_ptr.push(0);
        let mut col: Vec<u32> = Vec::new();
        let mut diag = Vec::with_capacity(n);
        let mut trans_slot = vec![NONE; mdp.n_transitions()];
        let mut slot_of = vec![NONE; n];
        // One row's columns, reused from row to row.
        let mut cols_here: Vec<u32> = Vec::new();
        for p in 0..n {
            let s = state_of[p] as usize;
            let start = col.len();
            cols_here.clear();
            cols_here.push(p as u32);
            for r in mdp.rows(s) {
                for &t in mdp.transitions(r).0 {
                    let j = pos_of[t as usize];
                    if j != NONE && j as usize != p {
                        cols_here.push(j);
                    }
                }
            }
            cols_here.sort_unstable();
            cols_here.dedup();
            for (k, &j) in cols_here.iter().enumerate() {
                slot_of[j as usize] = (start + k) as u32;
            }
            diag.push(
                start
                    + cols_here.binary_search(&(p as u32)).map_err(|_| {
                        SolverError::Internal("diagonal entry missing from the pattern".into())
                    })?,
            );
            col.extend_from_slice(&cols_here);
            let row_ptr_mdp = mdp.row_ptr();
            for r in mdp.rows(s) {
                for t in row_ptr_mdp[r]..row_ptr_mdp[r + 1] {
                    let j = pos_of[mdp.cols()[t] as usize];
                    if j != NONE {
                        trans_slot[t] = slot_of[j as usize];
                    }
                }
            }
            row_ptr.push(col.len());
        }
        col.shrink_to_fit();
        Ok(Rows { row_ptr, col, diag, trans_slot })
    }

    fn is_lower(
        mdp: &Mdp,
        active_states: &[usize],
        tmp_pos: &[u32],
        (block_of, _): &(Vec<usize>, Vec<Range<usize>>),
    ) -> bool {
        active_states.iter().enumerate().all(|(i, &s)| {
            mdp.rows(s).all(|r| {
                mdp.transitions(r).0.iter().all(|&t| {
                    let j = tmp_pos[t as usize];
                    j == NONE || block_of[j as usize] <= block_of[i]
                })
            })
        })
    }
}

/// The state of Tarjan's algorithm, iterative, over compressed successor rows.
struct Tarjan {
    /// Visit number of each node (`NONE`: not yet visited), and the lowest visit number
    /// it reaches among the nodes still open.
    index: Vec<u32>,
    low: Vec<u32>,
    on_stack: Vec<bool>,
    /// The open nodes, and the depth-first path with each node's next successor slot.
    stack: Vec<u32>,
    path: Vec<(u32, usize)>,
    next_index: u32,
}

impl Tarjan {
    fn new(n: usize) -> Self {
        Self {
            index: vec![NONE; n],
            low: vec![0; n],
            on_stack: vec![false; n],
            stack: Vec::new(),
            path: Vec::new(),
            next_index: 0,
        }
    }

    /// Enters node `x`, whose successors start at slot `first`.
    fn open(&mut self, x: usize, first: usize) {
        self.index[x] = self.next_index;
        self.low[x] = self.next_index;
        self.next_index += 1;
        self.stack.push(x as u32);
        self.on_stack[x] = true;
        self.path.push((x as u32, first));
    }

    /// The components of the graph (`adj_ptr`, `adj`): each node's, and each one's range
    /// of new indices, in the order closed, which puts a component after every one it
    /// reaches (sinks first).
    fn components(mut self, adj_ptr: &[usize], adj: &[u32]) -> (Vec<usize>, Vec<Range<usize>>) {
        let n = self.index.len();
        let mut block_of = vec![0usize; n];
        let mut ranges: Vec<Range<usize>> = Vec::new();
        for root in 0..n {
            if self.index[root] != NONE {
                continue;
            }
            self.open(root, adj_ptr[root]);
            while let Some(&mut (v, ref mut e)) = self.path.last_mut() {
                let v = v as usize;
                if *e < adj_ptr[v + 1] {
                    let w = adj[*e] as usize;
                    *e += 1;
                    if self.index[w] == NONE {
                        self.open(w, adj_ptr[w]);
                    } else if self.on_stack[w] {
                        self.low[v] = self.low[v].min(self.index[w]);
                    }
                    continue;
                }
                self.path.pop();
                if let Some(&(u, _)) = self.path.last() {
                    self.low[u as usize] = self.low[u as usize].min(self.low[v]);
                }
                if self.low[v] == self.index[v] {
                    // v roots a component: the stack down to v.
                    let (b, start) = (ranges.len(), ranges.last().map_or(0, |r| r.end));
                    let mut size = 0;
                    while let Some(w) = self.stack.pop() {
                        self.on_stack[w as usize] = false;
                        block_of[w as usize] = b;
                        size += 1;
                        if w as usize == v {
                            break;
                        }
                    }
                    ranges.push(start..start + size);
                }
            }
        }
        (block_of, ranges)
    }
}
