//! The block sweeps of a system: (I − αP_x) Z = B forward, block by block upwards
//! through the levels (each block's right-hand side first takes the solved lower
//! blocks), and transposed, downwards (each level's solution pushed into the lower
//! blocks); one forward and one transposed solve side by side on two threads; and
//! [`LevelHooks`] around each level, for a solve that trails another.

use super::block::BlockJob;
use super::{Passes, StateSystem};
use crate::SolverError;
use crate::budget::Deadline;
use crate::linalg::kernels::Workspace;
use std::ops::Range;

/// The vectors one iterative solve works in, kept from one solve to the next: the Krylov
/// solvers' own, and the block solve's right-hand side, scaled copy, start and iterate.
#[derive(Default)]
pub(crate) struct Scratch {
    pub work: Workspace,
    pub vecs: Workspace,
}

impl Scratch {
    /// Gives back whichever set of vectors holds more than `max_len` values.
    pub(crate) fn trim(&mut self, max_len: usize) {
        self.work.trim(max_len);
        self.vecs.trim(max_len);
    }
}

/// Calls a block sweep makes around each level of the condensation
/// ([`StateSystem::solve_transpose`], [`StateSystem::solve_both_then`]); `level`
/// lists the level's blocks, `z` is the sweep's vector (one column).
pub(crate) trait LevelHooks {
    /// Before the level's blocks are solved: may add to their right-hand sides.
    fn before(
        &mut self,
        _sys: &StateSystem,
        _level: &[usize],
        _z: &mut [f64],
    ) -> Result<(), SolverError> {
        Ok(())
    }

    /// After the level is solved (and, transposed, pushed into the lower blocks): its
    /// entries of `z` are final.
    fn after(&mut self, _sys: &StateSystem, _level: &[usize], _z: &[f64]) {}
}

pub(crate) struct NoHooks;

impl LevelHooks for NoHooks {}

/// A closure as the `after` hook.
struct Reporting<F>(F);

impl<F: FnMut(&StateSystem, &[usize], &[f64])> LevelHooks for Reporting<F> {
    fn after(&mut self, sys: &StateSystem, level: &[usize], z: &[f64]) {
        (self.0)(sys, level, z)
    }
}

/// How [`StateSystem::solve`] and [`StateSystem::solve_transpose`] solve: the number of
/// columns, and a start for the iterative blocks of the first (`n` values, the solution
/// of a nearby system: the last θ's), taken block by block where it leaves a smaller
/// residual than the right-hand side does.
#[derive(Clone, Copy)]
pub(crate) struct Solve<'g> {
    pub k: usize,
    pub guess: Option<&'g [f64]>,
}

impl<'g> Solve<'g> {
    /// One column, no start.
    pub(crate) const ONE: Solve<'static> = Solve { k: 1, guess: None };

    /// `k` columns, no start.
    pub(crate) fn columns(k: usize) -> Self {
        Solve { k, guess: None }
    }

    /// One column started from `guess` where given.
    pub(crate) fn from(guess: Option<&'g [f64]>) -> Self {
        Solve { k: 1, guess }
    }
}

/// What a solve adds to [`SystemStats`], counted apart where solves run side by side.
///
/// [`SystemStats`]: crate::SystemStats
#[derive(Default)]
pub(crate) struct Counts {
    pub iterations: usize,
    pub max_residual: f64,
    pub fallbacks: usize,
    pub factorizations: usize,
    /// Rows of the iterative blocks' products and of their preconditioner applications.
    pub passes: Passes,
}

impl Counts {
    pub(crate) fn merge(&mut self, c: Counts) {
        self.iterations += c.iterations;
        self.max_residual = self.max_residual.max(c.max_residual);
        self.fallbacks += c.fallbacks;
        self.factorizations += c.factorizations;
        self.passes += c.passes;
    }
}

impl StateSystem {
    /// Solves the diagonal block `bi` alone, (I − αP_x)_bb z_b = b_b, in place on the
    /// block's entries of `z` (length n).
    pub(crate) fn solve_diagonal_block(
        &mut self,
        bi: usize,
        z: &mut [f64],
    ) -> Result<(), SolverError> {
        self.solve_block(bi, z, 1, false, None)
    }

    /// Solves (I − αP_x) Z = B in place, as `how` says: `how.k` columns stored
    /// column-major in `z` (`z.len() == n·k`), the iterative blocks of the first column
    /// started from `how.guess` where given ([`Solve::from`]).
    pub(crate) fn solve(&mut self, z: &mut [f64], how: Solve) -> Result<(), SolverError> {
        self.ready(false);
        self.sweep_counted(z, how.k, false, how.guess, &mut NoHooks)
    }

    /// Solves (I − αP_x)ᵀ Z = B in place (the adjoint system), as `how` says, with
    /// `hooks` around each level ([`LevelHooks`]; `&mut NoHooks` for none): they may add
    /// to the right-hand side of each level's blocks just before they are solved (the
    /// contributions of the levels above are in `z` by then) and see each level's
    /// solution as it is done.
    pub(crate) fn solve_transpose(
        &mut self,
        z: &mut [f64],
        how: Solve,
        hooks: &mut impl LevelHooks,
    ) -> Result<(), SolverError> {
        self.ready(true);
        self.sweep_counted(z, how.k, true, how.guess, hooks)
    }

    /// [`StateSystem::sweep`] in the system's own scratch vectors, its counts added to
    /// the statistics.
    fn sweep_counted(
        &mut self,
        z: &mut [f64],
        k: usize,
        transpose: bool,
        guess: Option<&[f64]>,
        hooks: &mut impl LevelHooks,
    ) -> Result<(), SolverError> {
        let mut sc = std::mem::take(&mut self.scratch);
        let mut counts = Counts::default();
        let out = self.sweep(z, k, transpose, guess, &mut sc, &mut counts, hooks);
        self.scratch = sc;
        self.add(counts);
        out
    }

    /// Runs `f` on the ready system (both ways) with the forward and the transposed
    /// scratch sets and counts of their own, then puts the scratch back and adds the
    /// counts.
    fn two_sweeps<R>(
        &mut self,
        f: impl FnOnce(&Self, &mut Scratch, &mut Scratch, &mut Counts, &mut Counts) -> R,
    ) -> R {
        self.ready(false);
        self.ready(true);
        let (mut sc, mut sc_t) =
            (std::mem::take(&mut self.scratch), std::mem::take(&mut self.scratch_t));
        let (mut counts, mut counts_t) = (Counts::default(), Counts::default());
        let out = f(self, &mut sc, &mut sc_t, &mut counts, &mut counts_t);
        (self.scratch, self.scratch_t) = (sc, sc_t);
        self.add(counts);
        self.add(counts_t);
        out
    }

    /// One forward solve (`z`, from `guess`) and one transposed solve (`zt`, from
    /// `guess_t`) of the current system, one column each, where the transposed solve
    /// reports each level as it is done (`after_t`, on its thread: the level's entries of
    /// `zt` are then final) and the forward solve's thread goes on with `then(self, z)`
    /// once `z` is solved; `after_t` is dropped as soon as the transposed solve ends,
    /// whether or not it succeeded, so a `then` that waits on what it sends is not left
    /// waiting. Side by side on two threads when the system has at least
    /// [`SolverOptions::parallel_min_states`] states and rayon's pool has two (the forward
    /// solve and `then` on a second, scoped, thread outside the pool, so that `then` may
    /// block): the factors are shared, and each solve has its own scratch vectors.
    /// Otherwise the transposed solve first, then the forward one and `then`. The
    /// results are those of [`StateSystem::solve`] and [`StateSystem::solve_transpose`],
    /// bit for bit, and so are the statistics; `then` runs only where the forward solve
    /// succeeded.
    ///
    /// [`SolverOptions::parallel_min_states`]: crate::SolverOptions::parallel_min_states
    pub(crate) fn solve_both_then<T: Send>(
        &mut self,
        (z, guess): (&mut [f64], Option<&[f64]>),
        (zt, guess_t): (&mut [f64], Option<&[f64]>),
        after_t: impl FnMut(&StateSystem, &[usize], &[f64]) + Send,
        then: impl FnOnce(&StateSystem, &[f64]) -> T + Send,
    ) -> (Result<(), SolverError>, Result<(), SolverError>, Option<T>) {
        let parallel =
            self.n() >= self.opts.parallel_min_states && rayon::current_num_threads() >= 2;
        let (tr, (fwd, next)) = self.two_sweeps(|this, sc, sc_t, counts, counts_t| {
            let mut reporting = Reporting(after_t);
            // Each sweep gives back its large scratch vectors as it ends (in an
            // optimiser's evaluations the system's next solves follow a Q solve, which
            // gave them back before): at N = 1000 the forward sweep's were 87 MB held
            // idle through `then` (φ, on the other system).
            let transposed = move || {
                let out = this.sweep(zt, 1, true, guess_t, sc_t, counts_t, &mut reporting);
                drop(reporting);
                this.trim_if_large(sc_t);
                out
            };
            let forward = move || {
                let out = this.sweep(z, 1, false, guess, sc, counts, &mut NoHooks);
                this.trim_if_large(sc);
                let next = out.is_ok().then(|| then(this, z));
                (out, next)
            };
            if parallel {
                std::thread::scope(|scope| {
                    let other = scope.spawn(forward);
                    let tr = transposed();
                    (tr, other.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
                })
            } else {
                let tr = transposed();
                (tr, forward())
            }
        });
        (fwd, tr, next)
    }

    /// Adds what solves did to the statistics.
    pub(super) fn add(&mut self, c: Counts) {
        self.stats.iterations += c.iterations;
        self.stats.max_residual = self.stats.max_residual.max(c.max_residual);
        self.stats.n_fallbacks += c.fallbacks;
        self.stats.n_factorizations += c.factorizations;
        self.stats.product_rows += c.passes.product_rows;
        self.stats.precondition_rows += c.passes.precondition_rows;
    }

    /// The block sweep of a ready system, level by level of the condensation: upwards
    /// for a forward solve (each block's right-hand side first takes the solved lower
    /// blocks), downwards for a transposed one (each level's solutions then pushed into
    /// the lower blocks' right-hand sides, in a fixed order). The blocks of a level are
    /// independent; where [`StateSystem::split_level`] shares them out, two threads
    /// solve them (the second in a scratch set from `spare`). Whatever the threads, the
    /// same arithmetic; where blocks fail, the error of the first in solve order.
    /// `hooks` are called around each level ([`LevelHooks`]; [`NoHooks`] for none).
    #[allow(clippy::too_many_arguments)]
    fn sweep(
        &self,
        z: &mut [f64],
        k: usize,
        transpose: bool,
        guess: Option<&[f64]>,
        sc: &mut Scratch,
        counts: &mut Counts,
        hooks: &mut impl LevelHooks,
    ) -> Result<(), SolverError> {
        let n_levels = self.by_level.len();
        for step in 0..n_levels {
            let level = &self.by_level[if transpose { n_levels - 1 - step } else { step }];
            hooks.before(self, level, z)?;
            if !transpose {
                for &bi in level {
                    self.pull_lower(bi, z, k);
                }
            }
            let there = self.split_level(level);
            if there.is_empty() {
                for idx in 0..level.len() {
                    let bi = level[if transpose { level.len() - 1 - idx } else { idx }];
                    self.solve_block_at(bi, z, k, transpose, guess, sc, counts)?;
                }
            } else {
                self.solve_split(level, &there, z, k, transpose, guess, sc, counts)?;
            }
            if transpose {
                for &bi in level.iter().rev() {
                    self.push_lower(bi, z, k);
                }
            }
            hooks.after(self, level, z);
        }
        Ok(())
    }

    /// The blocks of `level` on two threads: those in `there` on the second, the others
    /// here, each thread's in solve order, on copies of their entries of `z`.
    #[allow(clippy::too_many_arguments)]
    fn solve_split(
        &self,
        level: &[usize],
        there: &[usize],
        z: &mut [f64],
        k: usize,
        transpose: bool,
        guess: Option<&[f64]>,
        sc: &mut Scratch,
        counts: &mut Counts,
    ) -> Result<(), SolverError> {
        let mut order: Vec<usize> = level.to_vec();
        if transpose {
            order.reverse();
        }
        let copies = |mine: bool| -> Vec<(usize, Vec<f64>)> {
            let z = &*z;
            order
                .iter()
                .filter(|b| there.contains(b) != mine)
                .map(|&bi| (bi, self.gather(&self.blocks[bi].range, z, k)))
                .collect()
        };
        let (mut here_z, mut there_z) = (copies(true), copies(false));
        let mut counts_b = Counts::default();
        let run = |blocks: &mut [(usize, Vec<f64>)], sc: &mut Scratch, counts: &mut Counts| {
            for (bi, zb) in blocks.iter_mut() {
                self.solve_block_in(*bi, zb, k, transpose, guess, sc, counts)
                    .map_err(|e| (*bi, e))?;
            }
            Ok::<(), (usize, SolverError)>(())
        };
        // The second share runs in a spare scratch set only where another thread took it
        // (rayon's `migrated`); otherwise this thread runs it after the first, in the
        // first's set. In `solve_both_then` both of rayon's workers are busy with a sweep
        // each, so that is the usual case there: at N = 1000 the spare sets, idle while
        // the first shares ran, had been 170 MB of the gradient's peak.
        let sc_here = std::sync::Mutex::new(sc);
        let lock = || sc_here.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        let (a, b) = rayon::join_context(
            |_| run(&mut here_z, &mut lock(), counts),
            |ctx| {
                if !ctx.migrated() {
                    return run(&mut there_z, &mut lock(), &mut counts_b);
                }
                let mut sc_b =
                    self.spare.lock().map(|mut v| v.pop()).ok().flatten().unwrap_or_default();
                let out = run(&mut there_z, &mut sc_b, &mut counts_b);
                if let Ok(mut spare) = self.spare.lock() {
                    spare.push(sc_b);
                }
                out
            },
        );
        counts.merge(counts_b);
        // The first failure in solve order, as one thread would have met it.
        let pos = |bi: usize| order.iter().position(|&b| b == bi).unwrap_or(usize::MAX);
        match (a, b) {
            (Err((x, e)), Err((y, _))) if pos(x) < pos(y) => return Err(e),
            (_, Err((_, e))) | (Err((_, e)), Ok(())) => return Err(e),
            (Ok(()), Ok(())) => {}
        }
        for (bi, zb) in here_z.iter().chain(&there_z) {
            self.scatter_block(&self.blocks[*bi].range, zb, z, k);
        }
        Ok(())
    }

    /// The `k` columns of `z` on the active indices `range`, block-local and
    /// column-major.
    fn gather(&self, range: &Range<usize>, z: &[f64], k: usize) -> Vec<f64> {
        let n = self.n();
        (0..k).flat_map(|c| z[c * n + range.start..c * n + range.end].iter().copied()).collect()
    }

    /// Puts back what [`StateSystem::gather`] took.
    fn scatter_block(&self, range: &Range<usize>, zb: &[f64], z: &mut [f64], k: usize) {
        let (n, nb) = (self.n(), range.len());
        for c in 0..k {
            z[c * n + range.start..c * n + range.end].copy_from_slice(&zb[c * nb..(c + 1) * nb]);
        }
    }

    /// One diagonal block in place (`z` of length n·k), made ready first.
    fn solve_block(
        &mut self,
        bi: usize,
        z: &mut [f64],
        k: usize,
        transpose: bool,
        guess: Option<&[f64]>,
    ) -> Result<(), SolverError> {
        self.deadline = Deadline::after(self.opts.time_limit);
        self.ready_block(bi, transpose);
        let mut sc = std::mem::take(&mut self.scratch);
        let mut counts = Counts::default();
        let out = self.solve_block_at(bi, z, k, transpose, guess, &mut sc, &mut counts);
        self.scratch = sc;
        self.add(counts);
        out
    }

    /// Brings every block up to date for solves with A (or Aᵀ): the refresh an
    /// iterative block's weights are due for, and the views it solves with.
    fn ready(&mut self, transpose: bool) {
        self.deadline = Deadline::after(self.opts.time_limit);
        for bi in 0..self.blocks.len() {
            self.ready_block(bi, transpose);
        }
    }

    /// [`StateSystem::ready`] for block `bi` alone.
    fn ready_block(&mut self, bi: usize, transpose: bool) {
        let mut blocks = std::mem::take(&mut self.blocks);
        let ctx = self.context(blocks[bi].range.clone());
        if blocks[bi].solver.ready(&ctx, transpose) {
            self.stats.n_factorizations += 1;
        }
        self.blocks = blocks;
    }

    /// Block `bi` of a ready system in place in the `k` columns of `z` (its own entries
    /// of a single column are contiguous; several are gathered and put back).
    #[allow(clippy::too_many_arguments)]
    fn solve_block_at(
        &self,
        bi: usize,
        z: &mut [f64],
        k: usize,
        transpose: bool,
        guess: Option<&[f64]>,
        sc: &mut Scratch,
        counts: &mut Counts,
    ) -> Result<(), SolverError> {
        let range = self.blocks[bi].range.clone();
        if k == 1 {
            return self.solve_block_in(bi, &mut z[range], 1, transpose, guess, sc, counts);
        }
        let mut zb = self.gather(&range, z, k);
        self.solve_block_in(bi, &mut zb, k, transpose, guess, sc, counts)?;
        self.scatter_block(&range, &zb, z, k);
        Ok(())
    }

    /// One diagonal block of a ready system in place in `zb`, its `k` columns
    /// (block-local, column-major), by shared reference (so that solves can run side by
    /// side), in `sc`, counting in `counts`; `guess` is over the whole system.
    #[allow(clippy::too_many_arguments)]
    fn solve_block_in(
        &self,
        bi: usize,
        zb: &mut [f64],
        k: usize,
        transpose: bool,
        guess: Option<&[f64]>,
        sc: &mut Scratch,
        counts: &mut Counts,
    ) -> Result<(), SolverError> {
        let range = self.blocks[bi].range.clone();
        let guess = guess.filter(|g| g.len() == self.n()).map(|g| &g[range.clone()]);
        let ctx = self.context(range);
        let job = BlockJob { zb, k, transpose, guess, scratch: sc, counts };
        self.blocks[bi].solver.solve(&ctx, job)
    }

    /// Row i's entries that reach lower blocks (columns left of `b0`, the start of its
    /// block): (column, P_x value), in column order.
    fn lower_entries(&self, i: usize, b0: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        (self.row_ptr[i]..self.row_ptr[i + 1]).filter_map(move |e| {
            let j = self.col[e] as usize;
            (j < b0).then(|| (j, self.p[e]))
        })
    }

    /// Forward solve: moves the already solved lower blocks to block `bi`'s right-hand
    /// side, b_i += α Σ_j P_ij z_j over the lower columns j.
    fn pull_lower(&self, bi: usize, z: &mut [f64], k: usize) {
        let n = self.n();
        let range = self.blocks[bi].range.clone();
        for c in 0..k {
            let zc = &mut z[c * n..(c + 1) * n];
            for i in range.clone() {
                let acc = self.lower_entries(i, range.start).fold(0.0, |a, (j, p)| a + p * zc[j]);
                zc[i] += self.alpha * acc;
            }
        }
    }

    /// Transposed solve: pushes block `bi`'s solution into the right-hand sides of the
    /// lower blocks, b_j += P_ij α z_i.
    fn push_lower(&self, bi: usize, z: &mut [f64], k: usize) {
        let n = self.n();
        let range = self.blocks[bi].range.clone();
        for c in 0..k {
            let zc = &mut z[c * n..(c + 1) * n];
            for i in range.clone() {
                let zi = self.alpha * zc[i];
                for (j, p) in self.lower_entries(i, range.start) {
                    zc[j] += p * zi;
                }
            }
        }
    }
}
