//! The structure of a system, made once per task: the active states, the strongly
//! connected components of their transition graph (Kosaraju's algorithm) in reverse
//! topological order, and the compressed rows of P over the active indices renumbered
//! block by block, with the slot of every MDP transition.

use super::{NONE, StateSystem, SystemStats, TransSlots};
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
    trans_slot: TransSlots,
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
            a_diag: vec![1.0; n],
            // Read by the band blocks of a policy's chain only (α = 1).
            a_out: if alpha == 1.0 { vec![f64::NAN; n] } else { Vec::new() },
            p_prec: Vec::new(),
            prec_set: false,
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
    /// each active index's block and each block's range of new indices. Kosaraju's
    /// algorithm on the active subgraph in compressed rows (building a petgraph graph for
    /// it was a large part of the set-up), its order reversed if need be.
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
        // Numbered as petgraph's Kosaraju numbered them before (the blocks' order changes
        // the order of additions in the sweeps, and so the last bits of every result).
        let order = crate::scc::kosaraju(n, &adj_ptr, &adj);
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
        // Offsets into the rows where every row is short enough.
        let longest = row_ptr.windows(2).map(|w| w[1] - w[0]).max().unwrap_or(0);
        let trans_slot = if longest < usize::from(TransSlots::NO_OFFSET) {
            let mut off = vec![TransSlots::NO_OFFSET; trans_slot.len()];
            for (p, &s) in state_of.iter().enumerate() {
                // The transitions of s's rows, which are consecutive.
                let rows = mdp.rows(s as usize);
                for t in mdp.row_ptr()[rows.start]..mdp.row_ptr()[rows.end] {
                    if trans_slot[t] != NONE {
                        off[t] = (trans_slot[t] as usize - row_ptr[p]) as u8;
                    }
                }
            }
            TransSlots::Offset(off)
        } else {
            TransSlots::Slot(trans_slot)
        };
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
