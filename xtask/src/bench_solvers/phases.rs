//! What a child process measures ([`Phase`]): the timed phases (a)–(d) and the mat-vec
//! baseline, one full evaluation alone for its peak, and the one-off ȳ query.

use super::objective::{BenchObjective, Evaluation, QPasses};
use super::setup::{bench_features, bench_product, measure};
use super::*;
use solvers::{DQ, Evaluator, Features, Passes, PolicyModel, QSolution};
use std::time::Instant;

/// The baseline, z ← P_π x over the transient states of the ȳ system: the states and
/// vectors made once, timed as often as [`Baseline::time`] is called.
struct Baseline<'p> {
    pm: &'p mdp::Mdp,
    pi: &'p [f64],
    transient: Vec<usize>,
    x: Vec<f64>,
    z: Vec<f64>,
}

impl<'p> Baseline<'p> {
    fn new(product: &'p mdp::Product, pi: &'p [f64]) -> Self {
        let pm = product.mdp();
        let transient: Vec<usize> = (0..pm.n_states())
            .filter(|&s| {
                product.can_reach_accepting(s) && !product.is_accepting(s) && !pm.is_terminal(s)
            })
            .collect();
        let x: Vec<f64> = (0..pm.n_states()).map(|s| (s % 7) as f64 / 7.0).collect();
        Baseline { pm, pi, transient, x, z: vec![0.0; pm.n_states()] }
    }

    /// The time of one product (the fastest of several, [`measure`]).
    fn time(&mut self) -> anyhow::Result<f64> {
        let Baseline { pm, pi, transient, x, z } = self;
        let mat_reps = (20_000_000 / pm.n_transitions().max(1)).clamp(5, 2000);
        let (matvec_s, _) = measure(mat_reps, || {
            for &s in transient.iter() {
                let mut acc = 0.0;
                for row in pm.rows(s) {
                    let (t, p) = pm.transitions(row);
                    let ev: f64 = t.iter().zip(p).map(|(&s2, &pr)| pr * x[s2 as usize]).sum();
                    acc += pi[row] * ev;
                }
                z[s] = acc;
            }
            Ok(z[transient.first().copied().unwrap_or(0)])
        })?;
        Ok(matvec_s)
    }
}

/// [`Phase::Query`]: the product, then ȳ under the uniform policy by a fresh
/// [`solvers::YBarSolver`], three times; each phase's fastest, and the process's peak.
pub(super) fn query(n: usize) -> anyhow::Result<Query> {
    faer::set_global_parallelism(faer::Par::Seq);
    let mut best = Query {
        product_s: f64::INFINITY,
        setup_s: f64::INFINITY,
        solve_s: f64::INFINITY,
        mem: 0.0,
        y: Vec::new(),
    };
    for _ in 0..3 {
        let t = Instant::now();
        let product = bench_product(n)?;
        let product_s = t.elapsed().as_secs_f64();
        let pi = mdp::drn::uniform_policy(&product);
        let t = Instant::now();
        let target = solvers::Target::new(product.accepting(), product.reach());
        let mut y_solver =
            solvers::YBarSolver::new(product.mdp(), target, &EvalOptions::default())?;
        let setup_s = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let y = y_solver.y_bar(&pi)?;
        let solve_s = t.elapsed().as_secs_f64();
        best.product_s = best.product_s.min(product_s);
        best.setup_s = best.setup_s.min(setup_s);
        best.solve_s = best.solve_s.min(solve_s);
        best.y = y.y;
    }
    best.mem = crate::peak_rss();
    Ok(best)
}

/// The timed part of a [`Phase::Full`] child: the faster evaluation's seconds, the
/// mat-vec beside it, and the work of the first timed evaluation by count ([`Work`]).
pub(super) struct Timed {
    pub full_s: f64,
    pub matvec_s: f64,
    pub work: Work,
}

/// [`Phase::Peak`]: the peak of one full evaluation, as [`full_timed`] reads it, without
/// the timed evaluations after it.
pub(super) fn full_peak(
    n: usize,
    mode: GradientMode,
    theta: [f64; 5],
    variant: Variant,
) -> anyhow::Result<f64> {
    Ok(full_child(n, mode, theta, variant, |_, _, _, _| Ok(()))?.0)
}

/// [`Phase::Full`]: phase (c) in a process that holds only what it needs (product,
/// features, one evaluator). First the peak: a first evaluation (more where one takes
/// under [`measure`]'s warm-up) and one more, and the process's peak while they ran, the
/// memory of one full evaluation. Then the seconds: the faster of two more evaluations,
/// each timed between two timings of the mat-vec baseline over the same chain's
/// transient states (under the uniform policy: its cost does not depend on π's values),
/// and the faster of those two baselines beside it, so that the seconds are read against
/// the machine's speed of the same minutes; timed once after all the evaluations, the
/// baseline had met other phases of this shared machine than they did (solver-notes,
/// "The mat-vec beside each evaluation"). The baseline's vectors are not in the peak:
/// they are made after it is read. Returns the peak, and the seconds, the mat-vec beside
/// them and the work of the first timed evaluation by count (at the θ of
/// [`Phase::Main`]'s counted cold evaluation).
pub(super) fn full_timed(
    n: usize,
    mode: GradientMode,
    theta: [f64; 5],
    variant: Variant,
) -> anyhow::Result<(f64, Timed)> {
    full_child(n, mode, theta, variant, |product, ev, objective, next_theta| {
        let uniform = mdp::drn::uniform_policy(product);
        let mut baseline = Baseline::new(product, &uniform);
        let (mut full_s, mut matvec_s, mut work) = (f64::INFINITY, f64::NAN, Counted::default());
        let mut before = baseline.time()?;
        for i in 0..2 {
            // The first at the θ of the main table's counted evaluation, and its counts
            // kept.
            let th = if i == 0 { counted_theta(theta) } else { next_theta() };
            // The counts are read outside the time (two clones of the systems' statistics).
            let mut seconds = f64::INFINITY;
            let counts = counts_of(ev, |ev| {
                let t = Instant::now();
                let evaluation = std::hint::black_box(objective.full(ev, &th)?);
                seconds = t.elapsed().as_secs_f64();
                Ok(evaluation)
            })?;
            if i == 0 {
                work = counts;
            }
            let after = baseline.time()?;
            if seconds < full_s {
                (full_s, matvec_s) = (seconds, before.min(after));
            }
            before = after;
        }
        let work = work_in(work, baseline.transient.len());
        Ok(Timed { full_s, matvec_s, work })
    })
}

/// A [`Phase::Full`] or [`Phase::Peak`] child: the product of size `n`, its features and
/// one evaluator; the peak of the first evaluations ([`full_timed`]), then `after` with
/// the product, the evaluator, the objective and the next θ of the child's own (each
/// evaluation at a θ of its own: the evaluator starts every Q solve cold).
fn full_child<T>(
    n: usize,
    mode: GradientMode,
    theta: [f64; 5],
    variant: Variant,
    after: impl FnOnce(
        &mdp::Product,
        &mut Evaluator<'_>,
        &BenchObjective<'_>,
        &mut dyn FnMut() -> [f64; 5],
    ) -> anyhow::Result<T>,
) -> anyhow::Result<(f64, T)> {
    faer::set_global_parallelism(faer::Par::Seq);
    let product = bench_product(n)?;
    let features = bench_features(&product)?;
    let pm = product.mdp();
    let target = solvers::Target::new(product.accepting(), product.reach());
    let mut ev = Evaluator::new(pm, GAMMA, Some(target), variant.options(false))?;
    let objective = BenchObjective::new(pm, &features, mode, variant);
    let mut step = 0.0;
    let mut next_theta = || {
        step += 1e-9;
        let mut th = theta;
        th[4] += step;
        th
    };
    let (_, peak) = measure(1, || objective.full(&mut ev, &next_theta()))?;
    Ok((peak, after(&product, &mut ev, &objective, &mut next_theta)?))
}

/// [`Phase::Main`]: phases (a)–(d) and the baseline of size `n`, one evaluator built
/// once for (a)–(c) and another, warm-started, for (d).
pub(super) fn one(
    n: usize,
    mode: GradientMode,
    theta: [f64; 5],
    variant: Variant,
    maxent: bool,
) -> anyhow::Result<Row> {
    faer::set_global_parallelism(faer::Par::Seq);
    let t0 = Instant::now();
    let product = bench_product(n)?;
    let features = bench_features(&product)?;
    let build_s = t0.elapsed().as_secs_f64();
    let pm = product.mdp();
    let t1 = Instant::now();
    let mut ev = Evaluator::new(
        pm,
        GAMMA,
        Some(solvers::Target::new(product.accepting(), product.reach())),
        // Cold starts: every Q solve from V = 0, whatever was solved before.
        variant.options(false),
    )?;
    let setup_s = t1.elapsed().as_secs_f64();
    let reps = match n {
        // 400: a slow phase of the shared machine can last longer than 50 evaluations
        // of under a millisecond, and then spoiled a whole column of the paper's row.
        0..=10 => 400,
        11..=100 => 5,
        // Four: the fastest of two was often a slow phase of the shared machine.
        _ => 4,
    };
    let (a, sol, dq) = q_phase(&mut ev, &features, mode, theta, reps)?;
    let b = y_phase(&mut ev, &sol, &dq, reps)?;
    // (c) and (d) do not use dQ/dθ (k columns over the rows).
    drop(dq);
    let objective = BenchObjective::new(pm, &features, mode, variant);
    let (full_s, full_seq_s) = full_phase(&mut ev, &objective, theta, reps)?;
    let mut baseline = Baseline::new(&product, &sol.pi);
    let (matvec_s, n_transient) = (baseline.time()?, baseline.transient.len());
    drop(baseline);
    // One more cold evaluation, at a θ of its own, for its counts.
    let cold_work =
        work_in(counts_of(&mut ev, |ev| objective.full(ev, &counted_theta(theta)))?, n_transient);
    let (_, y_stats) = ev.stats();
    let largest_block = y_stats.map_or(0, |s| s.largest_block);
    // A fresh evaluator for (d), the first dropped.
    drop(ev);
    let warm_s = warm_phase(&product, &objective, theta, variant, reps, PolicyModel::Boltzmann)?;
    let warm_work = work_in(warm_counts(&product, &objective, theta, variant)?, n_transient);
    let maxent = if maxent {
        Some(model_phases(&product, &objective, theta, variant, reps, PolicyModel::MaxEnt)?)
    } else {
        None
    };
    Ok(Row {
        n,
        states: product.n_states(),
        transitions: pm.n_transitions(),
        transient: n_transient,
        largest_block,
        build_s,
        setup_s,
        q_s: a.seconds,
        q_mem: a.peak,
        y_only_s: b.y_only_s,
        y_s: b.seconds,
        y_mem: b.peak,
        full_s,
        full_seq_s,
        full_mem: 0.0,
        warm_s,
        matvec_s,
        q_iterations: a.iterations,
        q_eliminations: a.eliminations,
        query: None,
        storm: None,
        maxent,
        cold_work: Some(cold_work),
        warm_work: Some(warm_work),
    })
}

/// The counts of one or more evaluations: the Q system's Krylov passes (products and ILU
/// applications, in rows), the ȳ system's, and the Krylov iterations of both; and of the
/// Q system's, those of the Q solve's quasi-Newton and Newton steps (the rest are φ's).
#[derive(Copy, Clone, Default)]
struct Counted {
    q: Passes,
    y: Passes,
    iterations: u64,
    steps: QPasses,
}

/// `ev`'s counts so far (the ȳ system's zero where it has none); the steps' are the
/// evaluations' own ([`counts_of`]).
fn counted(ev: &Evaluator<'_>) -> Counted {
    let (q, y) = ev.stats();
    let y = y.unwrap_or_default();
    Counted {
        q: Passes::of(&q),
        y: Passes::of(&y),
        iterations: (q.iterations + y.iterations) as u64,
        ..Counted::default()
    }
}

/// The θ of the evaluations counted cold: below θ, where the timed ones, each a little
/// above the last, never come, so that no factorisation of theirs is reused.
fn counted_theta(theta: [f64; 5]) -> [f64; 5] {
    let mut th = theta;
    th[4] -= 1e-6;
    th
}

/// The counts of one evaluation of (d): on a fresh warm-started evaluator, one
/// evaluation at θ − 0.005 (cold), then the one counted at θ + 0.005, which starts from
/// its solutions. (Those of [`warm_phase`]'s timed calls depend on how many calls its
/// warm-up made.)
fn warm_counts(
    product: &mdp::Product,
    objective: &BenchObjective<'_>,
    theta: [f64; 5],
    variant: Variant,
) -> anyhow::Result<Counted> {
    let mut ev = evaluator(product, variant, true, PolicyModel::Boltzmann)?;
    let at = |d: f64| theta.map(|t| t + d);
    objective.full(&mut ev, &at(-0.005))?;
    counts_of(&mut ev, |ev| objective.full(ev, &at(0.005)))
}

/// What the evaluation `eval` adds to the counts of `ev`'s systems, with its Q solve's.
fn counts_of(
    ev: &mut Evaluator<'_>,
    eval: impl FnOnce(&mut Evaluator<'_>) -> anyhow::Result<Evaluation>,
) -> anyhow::Result<Counted> {
    let before = counted(ev);
    let (_, _, steps) = eval(ev)?;
    let after = counted(ev);
    Ok(Counted {
        q: after.q - before.q,
        y: after.y - before.y,
        iterations: after.iterations - before.iterations,
        steps,
    })
}

/// Counts as [`Work`], the rows in products over `rows` states.
fn work_in(c: Counted, rows: usize) -> Work {
    let per = |r: u64| r as f64 / rows.max(1) as f64;
    Work {
        q_products: per(c.q.product_rows),
        q_preconditions: per(c.q.precondition_rows),
        y_products: per(c.y.product_rows),
        y_preconditions: per(c.y.precondition_rows),
        iterations: c.iterations as usize,
        quasi_newton: per(c.steps.quasi_newton.rows()),
        newton: per(c.steps.newton.rows()),
    }
}

/// (c) and (d) under `model`, each on a fresh evaluator, and the steps of a cold Q solve
/// at θ.
fn model_phases(
    product: &mdp::Product,
    objective: &BenchObjective<'_>,
    theta: [f64; 5],
    variant: Variant,
    reps: usize,
    model: PolicyModel,
) -> anyhow::Result<ModelTimes> {
    let mut ev = evaluator(product, variant, false, model)?;
    let q_iterations = ev.solve_q(&objective.features().reward(&theta))?.iterations;
    let mut step = 0.0;
    let (full_s, _) = measure(reps, || {
        step += 1e-9;
        let mut th = theta;
        th[4] += step;
        objective.full(&mut ev, &th)
    })?;
    drop(ev);
    let warm_s = warm_phase(product, objective, theta, variant, reps, model)?;
    Ok(ModelTimes { full_s, warm_s, q_iterations })
}

/// An evaluator of the product's J under `model`, warm-started or cold.
fn evaluator(
    product: &mdp::Product,
    variant: Variant,
    warm_start: bool,
    model: PolicyModel,
) -> anyhow::Result<Evaluator<'_>> {
    Ok(Evaluator::new(
        product.mdp(),
        GAMMA,
        Some(solvers::Target::new(product.accepting(), product.reach())),
        variant.options(warm_start),
    )?
    .with_policy_model(model))
}

/// What phase (a) measured: the fastest time and the peak, and the steps and nonlinear
/// eliminations of a cold Q solve.
struct QPhase {
    seconds: f64,
    peak: f64,
    iterations: usize,
    eliminations: usize,
}

/// (a) Q and dQ/dθ at θ; with the solution and dQ/dθ for (b).
fn q_phase(
    ev: &mut Evaluator<'_>,
    features: &Features,
    mode: GradientMode,
    theta: [f64; 5],
    reps: usize,
) -> anyhow::Result<(QPhase, QSolution, DQ)> {
    let r = features.reward(&theta);
    let (mut iterations, mut eliminations) = (0, 0);
    let (seconds, peak) = measure(reps, || {
        let sol = ev.solve_q(&r)?;
        (iterations, eliminations) = (sol.iterations, sol.eliminations);
        let dq = ev.dq_dtheta(&sol, features, mode)?;
        Ok((sol, dq))
    })?;
    let sol = ev.solve_q(&r)?;
    let dq = ev.dq_dtheta(&sol, features, mode)?;
    Ok((QPhase { seconds, peak, iterations, eliminations }, sol, dq))
}

/// What phase (b) measured: ȳ with dȳ/dθ (fastest time and peak), and ȳ alone.
struct YPhase {
    seconds: f64,
    peak: f64,
    y_only_s: f64,
}

/// (b) ȳ and dȳ/dθ for the π and dQ/dθ of (a), then ȳ alone. A fresh copy of π every
/// time, so the factorisation is redone (a new θ gives a new π).
fn y_phase(
    ev: &mut Evaluator<'_>,
    sol: &QSolution,
    dq: &DQ,
    reps: usize,
) -> anyhow::Result<YPhase> {
    let pi_a = sol.pi.clone();
    let mut pi_b = sol.pi.clone();
    if let Some(p0) = pi_b.first_mut() {
        *p0 = f64::from_bits(p0.to_bits() + 1);
    }
    let mut flip = false;
    let mut next_pi = || {
        flip = !flip;
        if flip { pi_b.clone() } else { pi_a.clone() }
    };
    let (seconds, peak) = measure(reps, || {
        let pi = next_pi();
        let y = ev.y_bar(&pi)?;
        let dy = ev.dy_dtheta(&pi, &y, dq)?;
        Ok((y, dy))
    })?;
    let (y_only_s, _) = measure(reps, || Ok(ev.y_bar(&next_pi())?))?;
    Ok(YPhase { seconds, peak, y_only_s })
}

/// (c) J and ∇J by the adjoint method, θ moving a little every call so that no
/// factorisation is reused, cold Q starts; then again on one thread (rayon's join inside
/// a one-thread pool runs ȳ and ψ one after the other, the same arithmetic). Its peak is
/// measured apart ([`Phase::Full`]).
fn full_phase(
    ev: &mut Evaluator<'_>,
    objective: &BenchObjective<'_>,
    theta: [f64; 5],
    reps: usize,
) -> anyhow::Result<(f64, f64)> {
    let mut step = 0.0;
    let (full_s, _) = measure(reps, || {
        step += 1e-9;
        let mut th = theta;
        th[4] += step;
        objective.full(ev, &th)
    })?;
    let one_thread = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .context("making a one-thread pool")?;
    let (full_seq_s, _) = one_thread.install(|| {
        measure(reps, || {
            step += 1e-9;
            let mut th = theta;
            th[4] += step;
            objective.full(ev, &th)
        })
    })?;
    Ok((full_s, full_seq_s))
}

/// (d) As in an optimiser: a fresh evaluator under `model` with warm Q starts (the
/// default), θ moving by ±0.01 in every component between calls (a gradient step of 0.01
/// with gradient entries of order 1).
fn warm_phase(
    product: &mdp::Product,
    objective: &BenchObjective<'_>,
    theta: [f64; 5],
    variant: Variant,
    reps: usize,
    model: PolicyModel,
) -> anyhow::Result<f64> {
    let mut ev_warm = evaluator(product, variant, true, model)?;
    let mut sign = 1.0;
    let (warm_s, _) = measure(reps, || {
        sign = -sign;
        let th: Vec<f64> = theta.iter().map(|t| t + 0.005 * sign).collect();
        objective.full(&mut ev_warm, &th)
    })?;
    Ok(warm_s)
}
