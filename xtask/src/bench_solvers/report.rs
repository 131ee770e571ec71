//! The tables of `bench-solvers`: the timed phases, the one-off ȳ query beside Storm, the
//! issues' targets checked against the rows, and the committed document around them.

use super::*;
use std::fmt::Write as _;

pub(super) fn table(rows: &[Row]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| N | product states | transitions | largest ȳ block | (a) Q + dQ/dθ | (b) ȳ + dȳ/dθ | ȳ alone | (c) full J + ∇J | (c) on one thread | (d) full, warm start | mat-vec P_π x | (a) peak | (b) peak | (c) peak |"
    );
    let _ = writeln!(s, "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for r in rows {
        let name = r.name();
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            name,
            r.states,
            r.transitions,
            r.largest_block,
            secs(r.q_s, r.matvec_s),
            secs(r.y_s, r.matvec_s),
            secs(r.y_only_s, r.matvec_s),
            secs(r.full_s, r.matvec_s),
            secs(r.full_seq_s, r.matvec_s),
            secs(r.warm_s, r.matvec_s),
            fmt_s(r.matvec_s),
            mib(r.q_mem),
            mib(r.y_mem),
            mib(r.full_mem),
        );
    }
    s
}

/// Issue 4's targets, checked against the rows: at the largest N, ȳ alone under 3.4 s,
/// the full evaluation under 4 s, peak memory under 2 GB; on the paper's task one full
/// evaluation well under a millisecond.
pub(super) fn targets(rows: &[Row]) -> String {
    let verdict = |ok: bool| if ok { "met" } else { "not met" };
    let mut s = String::from("\nIssue 4 targets:\n\n");
    // The grid targets are the at N = 300; a run without it checks none.
    if !rows.iter().any(|r| r.n == 300) {
        s += "* N = 300 (the size the grid targets are set for) was not run.\n";
    }
    if let Some(r) = rows.iter().find(|r| r.n == 300) {
        let peak = r.q_mem.max(r.y_mem).max(r.full_mem);
        s += &format!(
            "* N = {}: ȳ alone {} (< 3.4 s: {}); full evaluation {} from a cold start (< 4 s: {}; {} on one thread), {} warm-started as in an optimiser (< 4 s: {}); peak {} (< 2 GB: {}).\n",
            r.n,
            fmt_s(r.y_only_s),
            verdict(r.y_only_s < 3.4),
            fmt_s(r.full_s),
            verdict(r.full_s < 4.0),
            fmt_s(r.full_seq_s),
            fmt_s(r.warm_s),
            verdict(r.warm_s < 4.0),
            mib(peak),
            verdict(peak < 2e9),
        );
    }
    if let Some(r) = rows.iter().find(|r| r.n == 0) {
        s += &format!(
            "* paper's task ({} product states): full evaluation {} from a cold start (< 1 ms: {}), {} warm-started (< 1 ms: {}).\n",
            r.states,
            fmt_s(r.full_s),
            verdict(r.full_s < 1e-3),
            fmt_s(r.warm_s),
            verdict(r.warm_s < 1e-3)
        );
    }
    s += "\nIssue 21 targets:\n\n";
    for n in [200, 300] {
        let Some(r) = rows.iter().find(|r| r.n == n) else {
            s += &format!("* N = {n} was not run.\n");
            continue;
        };
        let Some(q) = &r.query else { continue };
        let ours = q.setup_s + q.solve_s;
        s += &format!(
            "* N = {n}: one-off ȳ set-up {} against solve {} (set-up ≤ solve: {});",
            fmt_s(q.setup_s),
            fmt_s(q.solve_s),
            verdict(q.setup_s <= q.solve_s)
        );
        match &r.storm {
            Some(st) => {
                s += &format!(
                    " set-up + solve {} = {:.2} × Storm's check {} (≤ 0.5: {}); {:.0} bytes per state against Storm's {:.0} (< 2×: {}).\n",
                    fmt_s(ours),
                    ours / st.check_s,
                    fmt_s(st.check_s),
                    verdict(ours <= 0.5 * st.check_s),
                    q.mem / r.states as f64,
                    st.mem / r.states as f64,
                    verdict(q.mem < 2.0 * st.mem),
                );
            }
            None => s += " Storm was not run, so the comparisons with it are not checked.\n",
        }
    }
    match rows.iter().find(|r| r.n == 300) {
        Some(r) => {
            s += &format!(
                "* N = 300: full evaluation (c) peak {} (< 600 MiB: {}).\n",
                mib(r.full_mem),
                verdict(r.full_mem < 600.0 * 1024.0 * 1024.0)
            )
        }
        None => s += "* N = 300 was not run: the full evaluation's peak is not checked.\n",
    }
    match rows.iter().find(|r| r.n == 500) {
        Some(r) => {
            let q = r.query.as_ref();
            s += &format!(
                "* N = 500 ({} product states): ȳ alone {} (set-up + solve, peak {}), full evaluation {} cold and {} warm (peak {}).\n",
                r.states,
                q.map_or("–".into(), |q| fmt_s(q.setup_s + q.solve_s)),
                q.map_or("–".into(), |q| mib(q.mem)),
                fmt_s(r.full_s),
                fmt_s(r.warm_s),
                mib(r.full_mem),
            )
        }
        None => {
            s += "* N = 500 is not in this table: its ȳ query and one full evaluation, with their peaks, are in [bench-scale.md](bench-scale.md) (`--peaks-only`).\n"
        }
    }
    s += "\nIssue 32 targets:\n\n";
    match rows.iter().find(|r| r.n == 300) {
        Some(r) => {
            let (cold, warm) = (r.full_s / r.matvec_s, r.warm_s / r.matvec_s);
            s += &format!(
                "* N = 300: one full evaluation {} = {cold:.0} mat-vecs from a cold start (≤ 350: {}), {} = {warm:.0} warm-started (≤ 200: {}).\n",
                fmt_s(r.full_s),
                verdict(cold <= 350.0),
                fmt_s(r.warm_s),
                verdict(warm <= 200.0),
            );
            if let (Some(c), Some(w)) = (&r.cold_work, &r.warm_work) {
                s += &format!(
                    "* N = 300 by count (the table of work above; not the targets' measure, which is the seconds): the Krylov solves' products and ILU applications of one cold evaluation {:.0} mat-vecs ({:.0} of them the Q system's), of one warm {:.0} ({:.0} of them its Q solve's Newton steps).\n",
                    c.total(),
                    c.q_products + c.q_preconditions,
                    w.total(),
                    w.newton,
                );
            }
        }
        None => s += "* N = 300 was not run: the mat-vec targets are not checked.\n",
    }
    s += "* N = 500 and N = 1000 (the per-state cost, seconds and bytes per state of one full evaluation): [bench-scale.md](bench-scale.md).\n";
    s
}

/// One run of `--peaks-only`'s full-evaluation child: its seconds, its peak, the
/// mat-vec baseline it timed just before or just after its fastest evaluation, and the
/// work of its first timed evaluation by count.
pub(super) struct FullRun {
    pub full_s: f64,
    pub full_mem: f64,
    pub matvec_s: f64,
    pub work: Work,
}

/// One size of `--peaks-only`: its product states and the runs of its full evaluation,
/// with the medians of their seconds, of their multiples of their own mat-vec and of the
/// mat-vec, and the highest of their peaks.
pub(super) struct ScaleRow {
    pub n: usize,
    pub states: usize,
    pub full_s: f64,
    pub multiple: f64,
    pub full_mem: f64,
    pub matvec_s: f64,
    pub runs: Vec<FullRun>,
}

impl ScaleRow {
    pub(super) fn new(n: usize, states: usize, runs: Vec<FullRun>) -> Self {
        let median_of = |f: fn(&FullRun) -> f64| {
            crate::robustness::stats::median(&runs.iter().map(f).collect::<Vec<_>>())
        };
        ScaleRow {
            n,
            states,
            full_s: median_of(|r| r.full_s),
            multiple: median_of(|r| r.full_s / r.matvec_s),
            full_mem: runs.iter().map(|r| r.full_mem).fold(f64::NAN, f64::max),
            matvec_s: median_of(|r| r.matvec_s),
            runs,
        }
    }

    /// The runs' work by count, in mat-vecs: one figure where the runs agree (they make
    /// the same arithmetic), else each run's.
    pub(super) fn by_count(&self) -> String {
        let each: Vec<String> =
            self.runs.iter().map(|r| format!("{:.0}", r.work.total())).collect();
        match each.first() {
            Some(first) if each.iter().all(|e| e == first) => first.clone(),
            _ => each.join(", "),
        }
    }

    /// Each run's seconds and, in brackets, its multiple of its own mat-vec, in the order
    /// they ran.
    pub(super) fn each_run(&self) -> String {
        let each: Vec<String> = self.runs.iter().map(|r| secs(r.full_s, r.matvec_s)).collect();
        each.join(", ")
    }
}

/// Issue 32's targets on the `--peaks-only` sizes: at N = 500 the cost per product state
/// within 1.5× that at N = 300, at N = 1000 under 30 s (with its multiple of the mat-vec
/// beside) and under 1 kB a product state.
pub(super) fn scale_targets(full: &[ScaleRow]) -> String {
    let verdict = |ok: bool| if ok { "met" } else { "not met" };
    let find = |n: usize| full.iter().find(|f| f.n == n);
    let mut s = String::from("\nIssue 32 targets:\n\n");
    match (find(300), find(500)) {
        (Some(a), Some(b)) => {
            let ratio = (b.full_s / b.states as f64) / (a.full_s / a.states as f64);
            s += &format!(
                "* N = 500: one full evaluation {} (median) for {} product states, {:.2} µs a state, {ratio:.2} × N = 300's {:.2} µs (≤ 1.5×: {}).\n",
                fmt_s(b.full_s),
                b.states,
                1e6 * b.full_s / b.states as f64,
                1e6 * a.full_s / a.states as f64,
                verdict(ratio <= 1.5),
            );
        }
        _ => s += "* N = 300 and N = 500 were not both run: the per-state cost is not compared.\n",
    }
    match find(1000) {
        Some(c) => {
            let per = c.full_mem / c.states as f64;
            s += &format!(
                "* N = 1000: one full evaluation {} ({:.0} mat-vecs), the medians of {} runs (< 30 s: {}; {} of the runs under 30 s), peak {} = {per:.0} bytes a product state (< 1 kB: {}).\n",
                fmt_s(c.full_s),
                c.multiple,
                c.runs.len(),
                verdict(c.full_s < 30.0),
                c.runs.iter().filter(|r| r.full_s < 30.0).count(),
                mib(c.full_mem),
                verdict(per < 1000.0),
            );
        }
        None => s += "* N = 1000 was not run.\n",
    }
    let counted: Vec<String> =
        full.iter().map(|f| format!("N = {}: {}", f.n, f.by_count())).collect();
    if !counted.is_empty() {
        s += &format!(
            "* By count (not the targets' measure, which is the seconds): the Krylov solves' products and ILU applications of one full evaluation, in passes of the mat-vec's size (their rows over its transient states: work per state, so equal figures mean a cost that grows with the states alone; a pass is not a mat-vec's time), {}.\n",
            counted.join("; ")
        );
    }
    s
}

/// The one-off query table: ȳ under the uniform policy from a task's product, as
/// `ltl-irl evaluate --policy uniform` computes it, beside Storm on the same chain.
pub(super) fn query_table(rows: &[Row]) -> String {
    let mut s = String::from(
        "ȳ under the uniform policy as a one-off query (`ltl-irl evaluate --policy uniform`: only the ȳ system is built, `solvers::YBarSolver`), each phase the fastest of three fresh runs in one process; its peak is that process's (task, product and all). Storm on the same chain: loading the DRN, the model check (fastest of three), and the peak of its process, with in brackets the part above the interpreter and stormpy after import; bytes per state are whole-process peaks over product states; \"max |Δȳ|\" is the largest difference between the two ȳ over all states.\n\n",
    );
    let _ = writeln!(
        s,
        "| N | product states | product | ȳ set-up | ȳ solve | set-up + solve | peak | bytes / state | Storm load | Storm check | Storm peak | Storm bytes / state | (set-up + solve) / Storm check | max abs Δȳ |"
    );
    let _ = writeln!(s, "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for r in rows.iter().filter(|r| r.n > 0) {
        let Some(q) = &r.query else { continue };
        let ours = q.setup_s + q.solve_s;
        let per_state = |b: f64| format!("{:.0}", b / r.states as f64);
        let (load, check, peak, bps, ratio, diff) = match &r.storm {
            Some(st) => (
                fmt_s(st.build_s),
                fmt_s(st.check_s),
                format!("{} ({})", mib(st.mem), mib(st.mem - st.base_mem)),
                per_state(st.mem),
                format!("{:.2}", ours / st.check_s),
                format!("{:.1e}", st.max_diff),
            ),
            None => Default::default(),
        };
        let dash = |x: String| if x.is_empty() { "–".to_string() } else { x };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.n,
            r.states,
            fmt_s(q.product_s),
            fmt_s(q.setup_s),
            fmt_s(q.solve_s),
            fmt_s(ours),
            mib(q.mem),
            per_state(q.mem),
            dash(load),
            dash(check),
            dash(peak),
            dash(bps),
            dash(ratio),
            dash(diff),
        );
    }
    s
}

pub(super) fn fmt_s(t: f64) -> String {
    if t < 1e-3 {
        format!("{:.1} µs", t * 1e6)
    } else if t < 1.0 {
        format!("{:.2} ms", t * 1e3)
    } else {
        format!("{t:.2} s")
    }
}

pub(super) fn secs(t: f64, base: f64) -> String {
    with_multiple(t, t / base)
}

/// `t` with its multiple of the mat-vec in brackets.
pub(super) fn with_multiple(t: f64, multiple: f64) -> String {
    format!("{} ({multiple:.0}×)", fmt_s(t))
}

pub(super) fn mib(bytes: f64) -> String {
    format!("{:.0} MiB", bytes / (1024.0 * 1024.0))
}

/// θ as the `--theta` argument spells it.
pub(super) fn theta_flag(theta: [f64; 5]) -> String {
    theta.iter().map(|t| t.to_string()).collect::<Vec<_>>().join(",")
}

/// The work of one cold (c) and one warm (d) evaluation by count ([`Work`]), beside
/// their seconds' multiples of the mat-vec (empty when no row has them).
pub(super) fn work_table(rows: &[Row]) -> String {
    if rows.iter().all(|r| r.cold_work.is_none()) {
        return String::new();
    }
    let mut s = String::from(
        "The work of (c) and (d) by count, the same on every run: one more cold evaluation at \
         a θ of its own, and on a fresh warm-started evaluator the one at θ + 0.005 after one \
         at θ − 0.005. Each figure is products with iterative blocks' A or Aᵀ plus ILU \
         applications (a pair of triangular sweeps each), in products of the mat-vec's size \
         (their rows over its transient states): of the Q solve's quasi-Newton steps, of its \
         Newton steps, of φ (the Q system's adjoint), and of the ȳ system (ȳ and ψ). Not \
         counted: the Bellman map, the assembly and factorisations, GMRES's \
         orthogonalisation, and the direct and band blocks. Beside them, the Krylov \
         iterations and the seconds' multiples of the mat-vec from the table above. A pass \
         of the mat-vec's size is not a mat-vec's time: at N = 300 one took about half of it \
         (solver-notes, \"What a pass costs\").\n\n\
         | N | product states | evaluation | Q solve, quasi-Newton | Q solve, Newton | φ | ȳ and ψ | in all (products + applications) | Krylov iterations | seconds, in mat-vecs |\n\
         |---:|---:|---|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for r in rows {
        let (Some(c), Some(w)) = (&r.cold_work, &r.warm_work) else { continue };
        let name = r.name();
        for (kind, work, seconds) in [("(c) cold", c, r.full_s), ("(d) warm", w, r.warm_s)] {
            let _ = writeln!(
                s,
                "| {name} | {} | {kind} | {:.0} | {:.0} | {:.0} | {:.0} | {:.0} ({:.0} + {:.0}) | {} | {:.0} |",
                r.states,
                work.quasi_newton,
                work.newton,
                work.phi(),
                work.y_products + work.y_preconditions,
                work.total(),
                work.q_products + work.y_products,
                work.q_preconditions + work.y_preconditions,
                work.iterations,
                seconds / r.matvec_s,
            );
        }
    }
    s.push('\n');
    s
}

/// (c) and (d) under the maximum causal entropy model beside the paper model's (empty
/// when no row has them, `--no-maxent`).
pub(super) fn maxent_table(rows: &[Row]) -> String {
    if rows.iter().all(|r| r.maxent.is_none()) {
        return String::new();
    }
    let mut s = String::from(
        "(c) and (d) under the maximum causal entropy policy model (not the paper's: V = \
         log Σ exp Q, `Evaluator::with_policy_model(PolicyModel::MaxEnt)`), the same J, θ and \
         repetitions, each on a fresh evaluator in the same process as the paper model's \
         columns above, with the ratio MaxEnt / Eq. 3 and the steps of a cold Q solve at θ.\n\n\
         | N | product states | (c) full, Eq. 3 | (c) full, MaxEnt | MaxEnt / Eq. 3 | (d) warm, Eq. 3 | (d) warm, MaxEnt | MaxEnt / Eq. 3 | Q steps, Eq. 3 / MaxEnt |\n\
         |---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for r in rows {
        let Some(m) = &r.maxent else { continue };
        let name = r.name();
        let _ = writeln!(
            s,
            "| {name} | {} | {} | {} | {:.2} | {} | {} | {:.2} | {} / {} |",
            r.states,
            fmt_s(r.full_s),
            fmt_s(m.full_s),
            m.full_s / r.full_s,
            fmt_s(r.warm_s),
            fmt_s(m.warm_s),
            m.warm_s / r.warm_s,
            r.q_iterations,
            m.q_iterations,
        );
    }
    s.push('\n');
    s
}

pub(super) fn document(
    table: &str,
    sizes: &str,
    gradient: Gradient,
    theta: [f64; 5],
    extra_flags: &[String],
) -> String {
    let flag = gradient.flag();
    let mut flags =
        if theta == THETA { String::new() } else { format!(" --theta {}", theta_flag(theta)) };
    for f in extra_flags {
        flags += " ";
        flags += f;
    }
    format!(
        "# Solver benchmark\n\n\
         Produced by `cargo xtask bench-solvers --sizes {sizes} --gradient {flag}{flags} --write` \
         (derivatives in `{flag}` mode; release build, \
         faer sequential; the solvers share the independent large blocks of a level, and \
         in (c) and (d) ȳ and the adjoints ψ and φ (φ trailing ψ), between two threads, and the one-thread column \
         repeats (c) in a one-thread pool, the same arithmetic; on the project's 2-core \
         machine); see `xtask/src/bench_solvers/mod.rs` \
         for what each column measures. Grids from `GridTaskGen {{ seed: {SEED}, \
         obstacle_fraction: {OBSTACLES} }}`, product with the paper's φ_cs, γ = {GAMMA}, \
         k = 5 features, θ = {theta:?}, μ = {MU}.\n\n\
         Times are the fastest of several repetitions after a first call that makes the \
         θ-independent structures; in brackets, the multiple of one sparse mat-vec \
         P_π x over the transient states of the same chain. Peaks are the process's \
         resident high-water mark while the phase ran (task and product included), one \
         process per size and phase; (c)'s in a process that holds only the product, the \
         features and one evaluator. The Q solve's cost depends much on θ (how often its \
         quasi-Newton steps stall on a block); `--theta` measures at another, `--no-eliminate` \
         without the Q solve's nonlinear elimination, `--no-trail` with φ solved after \
         ψ instead of trailing it, `--no-ilu-fill` with ILU(0) for the undiscounted \
         systems, and `--own-ilu-order` with the discounted systems' ILU in the blocks' \
         own order instead of reverse Cuthill–McKee.\n\n{table}"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The row's seconds, multiple and mat-vec are medians over the runs, each multiple
    /// against its own run's mat-vec, and the peak the highest.
    #[test]
    fn a_scale_row_takes_medians_and_the_highest_peak() {
        let run = |full_s, full_mem, matvec_s| FullRun {
            full_s,
            full_mem,
            matvec_s,
            work: Work::default(),
        };
        let row = ScaleRow::new(
            1000,
            4,
            vec![run(40.0, 3.0e9, 0.02), run(30.0, 4.0e9, 0.05), run(50.0, 2.0e9, 0.1)],
        );
        assert_eq!((row.n, row.states), (1000, 4));
        assert_eq!(row.full_s, 40.0);
        assert_eq!(row.matvec_s, 0.05);
        // 2000, 600 and 500 mat-vecs: the median is the second run's 600, not the
        // median seconds over the median mat-vec (800).
        assert!((row.multiple - 600.0).abs() < 1e-9, "{}", row.multiple);
        assert_eq!(row.full_mem, 4.0e9);
        assert_eq!(row.each_run(), "40.00 s (2000×), 30.00 s (600×), 50.00 s (500×)");
    }
}
