//! The levels of a system's condensation (a block's level is one more than the highest
//! level among the blocks its rows reach; blocks of one level are independent), and
//! sharing a level's large blocks with a second thread: which ones ([`StateSystem::split_level`]),
//! and a copy of the system that holds them ([`StateSystem::detach`], [`StateSystem::attach`]).

use super::block::Block;
use super::solve::Counts;
use super::{Passes, StateSystem, SystemStats};
use std::sync::Arc;

impl StateSystem {
    /// The blocks level by level (see `by_level`): the blocks come in solve order, so
    /// the blocks a row reaches outside its own are earlier ones, their levels known.
    pub(super) fn group_levels(&self) -> Vec<Vec<usize>> {
        let mut block_of = vec![0u32; self.n()];
        for (b, block) in self.blocks.iter().enumerate() {
            block_of[block.range.clone()].iter_mut().for_each(|x| *x = b as u32);
        }
        let mut level = vec![0u32; self.blocks.len()];
        for (b, block) in self.blocks.iter().enumerate() {
            let entries = self.row_ptr[block.range.start]..self.row_ptr[block.range.end];
            level[b] = entries
                .map(|e| block_of[self.col[e] as usize] as usize)
                .filter(|&b2| b2 != b)
                .map(|b2| level[b2] + 1)
                .max()
                .unwrap_or(0);
        }
        let n_levels = level.iter().max().map_or(0, |&l| l as usize + 1);
        let mut by_level = vec![Vec::new(); n_levels];
        for (b, &l) in level.iter().enumerate() {
            by_level[l as usize].push(b);
        }
        by_level
    }

    /// The blocks level by level (each level's in solve order): a solve may take the
    /// blocks of one level in any order, or at once.
    pub(crate) fn levels(&self) -> Arc<Vec<Vec<usize>>> {
        Arc::clone(&self.by_level)
    }

    /// The blocks of `level` (from [`StateSystem::levels`]) to solve on a second thread
    /// while this one solves the rest: none unless rayon has two threads and the level
    /// has at least two blocks of [`SolverOptions::parallel_min_states`] states; then the
    /// large blocks,
    /// largest first, each to the thread with less work so far (the small ones stay
    /// here), and the second thread's share.
    ///
    /// [`SolverOptions::parallel_min_states`]: crate::SolverOptions::parallel_min_states
    pub(crate) fn split_level(&self, level: &[usize]) -> Vec<usize> {
        let size = |b: usize| self.blocks[b].range.len();
        let min = self.opts.parallel_min_states;
        let mut large: Vec<usize> = level.iter().copied().filter(|&b| size(b) >= min).collect();
        if large.len() < 2 || rayon::current_num_threads() < 2 {
            return Vec::new();
        }
        large.sort_by_key(|&b| (std::cmp::Reverse(size(b)), b));
        let mut here: usize = level.iter().filter(|&&b| size(b) < min).map(|&b| size(b)).sum();
        let (mut there, mut there_load) = (Vec::new(), 0);
        for b in large {
            if there_load < here {
                there.push(b);
                there_load += size(b);
            } else {
                here += size(b);
            }
        }
        there.sort_unstable();
        there
    }

    /// A copy of the system for solving the diagonal blocks `blocks` (of one level) on
    /// another thread while this one solves others: the pattern is shared, the blocks'
    /// factors moved into the copy (this system keeps placeholders for them until
    /// [`StateSystem::attach`]), the statistics zero, and the copy works in the scratch
    /// vectors kept for it.
    ///
    /// The copy's values of P_x and P_x' and its diagonals are zero: every solve of a
    /// block sets the weights of its rows before it reads them (the Q solve's steps do,
    /// at every step), and the copy solves its own blocks only. Made zero, those arrays
    /// take memory only where the copy writes (its blocks' rows: untouched zero pages of
    /// a large allocation are not resident), where copies of the whole arrays were 441 MB
    /// of one full evaluation's peak at N = 1000. [`StateSystem::attach`] takes back the
    /// values of the copy's blocks.
    pub(crate) fn detach(&mut self, blocks: &[usize]) -> StateSystem {
        let mut moved: Vec<Block> = self.blocks.iter().map(Block::placeholder).collect();
        for &b in blocks {
            std::mem::swap(&mut moved[b], &mut self.blocks[b]);
        }
        StateSystem {
            alpha: self.alpha,
            opts: self.opts.clone(),
            state_of: Arc::clone(&self.state_of),
            row_ptr: Arc::clone(&self.row_ptr),
            col: Arc::clone(&self.col),
            p: vec![0.0; self.p.len()],
            a_diag: vec![0.0; self.a_diag.len()],
            a_out: vec![0.0; self.a_out.len()],
            // Made here, on the calling thread, where the copy would make it (the memory
            // a thread frees stays with its own arena of the allocator, which the other
            // threads do not reuse).
            p_prec: if self.p_prec.is_empty() && self.exact {
                Vec::new()
            } else {
                vec![0.0; self.p.len()]
            },
            prec_set: self.prec_set,
            diag: Arc::clone(&self.diag),
            trans_slot: Arc::clone(&self.trans_slot),
            blocks: moved,
            by_level: Arc::clone(&self.by_level),
            exact: self.exact,
            nonneg: self.nonneg,
            tol: self.tol,
            max_iters: self.max_iters,
            stop: self.stop,
            deadline: self.deadline,
            stats: SystemStats::default(),
            scratch: std::mem::take(&mut self.scratch_t),
            scratch_t: Default::default(),
            spare: Default::default(),
        }
    }

    /// Takes back from a copy made by [`StateSystem::detach`] the blocks `blocks`: their
    /// factors, the values of P_x and P_x' on their rows, and the statistics of their
    /// solves.
    pub(crate) fn attach(&mut self, mut copy: StateSystem, blocks: &[usize]) {
        for &b in blocks {
            std::mem::swap(&mut self.blocks[b], &mut copy.blocks[b]);
            let range = self.blocks[b].range.clone();
            let slots = self.row_ptr[range.start]..self.row_ptr[range.end];
            self.p[slots.clone()].copy_from_slice(&copy.p[slots.clone()]);
            self.a_diag[range.clone()].copy_from_slice(&copy.a_diag[range.clone()]);
            if !self.a_out.is_empty() {
                self.a_out[range.clone()].copy_from_slice(&copy.a_out[range.clone()]);
            }
            if self.prec_set && copy.prec_set {
                self.p_prec[slots.clone()].copy_from_slice(&copy.p_prec[slots]);
            }
        }
        let c = copy.stats;
        self.add(Counts {
            iterations: c.iterations,
            max_residual: c.max_residual,
            fallbacks: c.n_fallbacks,
            factorizations: c.n_factorizations,
            passes: Passes::of(&c),
        });
        self.scratch_t = copy.scratch;
    }
}
