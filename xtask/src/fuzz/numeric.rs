//! `cargo xtask fuzz --target numeric`: the answers themselves checked, not only that
//! the library does not panic. Two kinds of input, one in four of the second:
//!
//! * **model**: a random MDP of 3 to 6 states (state 0 initial; a `goal` and a `sink`,
//!   both terminal) written as Storm DRN, whose rows mix a large stay written in full
//!   (`0.99999999999999999997`, which rounds to 1 in double precision) with exits down
//!   to 10⁻³⁰, fractions `a/b`, and deterministic choices; with a policy π from logits of
//!   up to ±300 per action. Checked against an exact rational reference that reads every
//!   probability from its decimal text (no rounding anywhere): ȳ_π (Eq. 5) within
//!   [`Y_TOL`] of the exact value; P_max and P_min (`solvers::reach`) with bounds that
//!   contain the exact value, a value within ε of it, and an attaining policy whose exact
//!   ȳ is within [`POLICY_TOL`] of it; and ȳ_π between the computed P_min and P_max.
//! * **theta**: the paper's task, a case 1–3 and θ with |θ_i| ≤ 50: ȳ on the judging
//!   product by the direct and by the iterative solvers, each in [0, 1], within
//!   [`METHODS_TOL`] of each other where both answer, and between P_min and P_max of that
//!   product; J and ∇J finite.
//!
//! An error (the CLI's exit 1) is an allowed answer, counted as `rejected`; a wrong
//! number is a violation, written as a finding. A valid model refused on load is a
//! violation too.

use num_bigint::BigInt;
use num_rational::BigRational as Q;
use num_traits::{One, Signed, ToPrimitive, Zero};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use solvers::reach::{Extremum, ReachOptions, Reachability, reach_probability};
use std::path::Path;

/// How far ȳ_π may be from its exact value.
pub(super) const Y_TOL: f64 = 1e-9;
/// How far an attaining policy's exact ȳ may be from P_max (P_min).
pub(super) const POLICY_TOL: f64 = 1e-6;
/// Rounding allowed to the bounds of P_max and P_min beyond the exact value.
const BOUND_SLACK: f64 = 1e-12;
/// How far the direct and the iterative ȳ may be apart.
pub(super) const METHODS_TOL: f64 = 1e-6;
/// The largest |θ_i| of the theta inputs.
const THETA_MAX: f64 = 50.0;

/// The files of one input.
pub(super) fn generate(rng: &mut ChaCha8Rng) -> Vec<(String, String)> {
    if rng.random_range(0..4) == 0 { theta_input(rng) } else { model_input(rng) }
}

/// Checks one input: `Ok(true)` answered correctly, `Ok(false)` refused with an error,
/// `Err(what)` a violation.
pub(super) fn execute(files: &[(String, String)], paper: &irl::LoadedTask) -> Result<bool, String> {
    match files[0].0.as_str() {
        "model.drn" => {
            let policy = files.get(1).map_or("", |f| f.1.as_str());
            check_model(&files[0].1, policy)
        }
        _ => check_theta(&files[0].1, paper),
    }
}

// ---------------------------------------------------------------------------------------
// model inputs

fn model_input(rng: &mut ChaCha8Rng) -> Vec<(String, String)> {
    let inner = rng.random_range(1..=4usize);
    let (goal, sink) = (inner, inner + 1);
    let n = inner + 2;
    let mut body = String::new();
    let mut policy = String::new();
    let mut n_choices = 0;
    for s in 0..inner {
        let k = match rng.random_range(0..10) {
            0 => 3,
            1..=4 => 2,
            _ => 1,
        };
        body += &format!("state {s}{}\n", if s == 0 { " init" } else { "" });
        let scale = [0.0, 1.0, 10.0, 50.0, 300.0][rng.random_range(0..5)];
        let logits: Vec<f64> = (0..k).map(|_| rng.random_range(-1.0..=1.0) * scale).collect();
        let m = logits.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
        let w: Vec<f64> = logits.iter().map(|l| (l - m).exp()).collect();
        let z: f64 = w.iter().sum();
        for (a, wa) in w.iter().enumerate() {
            body += &format!("\taction {a}\n");
            for (t, p) in random_row(rng, s, n) {
                body += &format!("\t\t{t} : {p}\n");
            }
            policy += &format!("{:e}\n", wa / z);
            n_choices += 1;
        }
    }
    for (s, label) in [(goal, "goal"), (sink, "sink")] {
        body += &format!("state {s} {label}\n\taction 0\n\t\t{s} : 1\n");
        n_choices += 1;
    }
    let drn = format!(
        "@type: MDP\n@parameters\n\n@reward_models\n\n@nr_states\n{n}\n@nr_choices\n\
         {n_choices}\n@model\n{body}"
    );
    vec![("model.drn".into(), drn), ("policy.txt".into(), policy)]
}

/// One choice of state `s` among `n` states: its targets and their probabilities as
/// written (exact decimals or fractions summing to 1).
fn random_row(rng: &mut ChaCha8Rng, s: usize, n: usize) -> Vec<(usize, String)> {
    match rng.random_range(0..10) {
        0 | 1 => vec![(rng.random_range(0..n), "1".into())],
        2..=6 => {
            // A large stay (on s itself, mostly) beside exits of d·10⁻ᵉ.
            let heavy = if rng.random_bool(0.6) { s } else { rng.random_range(0..n) };
            let m = rng.random_range(1..=3usize);
            let others = distinct_targets(rng, n, m, heavy);
            const K: u32 = 30;
            let mut rest = BigInt::from(10u32).pow(K);
            let mut row = Vec::new();
            for t in others {
                let (d, e) = (rng.random_range(1..=9u32), rng.random_range(2..=K));
                rest -= BigInt::from(d) * BigInt::from(10u32).pow(K - e);
                row.push((t, format!("{d}e-{e}")));
            }
            row.push((heavy, exact_decimal(&rest, K)));
            row
        }
        _ => {
            let k = rng.random_range(1..=3usize);
            let targets = distinct_targets(rng, n, k, usize::MAX);
            let top = 10u64.pow(rng.random_range(1..=9));
            let w: Vec<u64> = targets.iter().map(|_| rng.random_range(1..=top)).collect();
            let total: u64 = w.iter().sum();
            targets.into_iter().zip(w).map(|(t, w)| (t, format!("{w}/{total}"))).collect()
        }
    }
}

/// Up to `m` distinct states of `0..n`, none `except`.
fn distinct_targets(rng: &mut ChaCha8Rng, n: usize, m: usize, except: usize) -> Vec<usize> {
    let mut all: Vec<usize> = (0..n).filter(|&t| t != except).collect();
    let mut out = Vec::new();
    while out.len() < m && !all.is_empty() {
        out.push(all.swap_remove(rng.random_range(0..all.len())));
    }
    out
}

/// `units`·10⁻ᵏ written out in full (`0.99999999999999999997`).
fn exact_decimal(units: &BigInt, k: u32) -> String {
    let digits = format!("{:0>width$}", units.to_string(), width = k as usize + 1);
    let (int, frac) = digits.split_at(digits.len() - k as usize);
    let frac = frac.trim_end_matches('0');
    if frac.is_empty() { int.to_string() } else { format!("{int}.{frac}") }
}

/// The model as written, exactly: per choice its state and (target, probability), the
/// rows of terminal states left out as the importer leaves them out.
struct ExactModel {
    n: usize,
    rows: Vec<(usize, Vec<(usize, Q)>)>,
    goal: Vec<bool>,
    terminal: Vec<bool>,
}

/// A probability as the text writes it: `a/b`, a decimal, or `d…e−k`.
fn parse_exact(text: &str) -> Option<Q> {
    if let Some((a, b)) = text.split_once('/') {
        return Some(Q::new(a.trim().parse().ok()?, b.trim().parse().ok()?));
    }
    let (mantissa, exp) = match text.split_once(['e', 'E']) {
        Some((m, e)) => (m, e.parse::<i32>().ok()?),
        None => (text, 0),
    };
    let (int, frac) = mantissa.split_once('.').unwrap_or((mantissa, ""));
    let digits: BigInt = format!("{int}{frac}").parse().ok()?;
    let scale = exp - frac.len() as i32;
    let ten = BigInt::from(10u32);
    Some(if scale >= 0 {
        Q::from_integer(digits * ten.pow(scale as u32))
    } else {
        Q::new(digits, ten.pow((-scale) as u32))
    })
}

fn exact_model(drn: &str) -> Result<ExactModel, String> {
    let n: usize = drn
        .lines()
        .skip_while(|l| l.trim() != "@nr_states")
        .nth(1)
        .and_then(|l| l.trim().parse().ok())
        .ok_or("the reference found no @nr_states")?;
    let mut m = ExactModel { n, rows: Vec::new(), goal: vec![false; n], terminal: vec![false; n] };
    let mut state = None;
    for line in drn.lines().skip_while(|l| l.trim() != "@model").skip(1) {
        let t = line.trim();
        if let Some(rest) = t.strip_prefix("state ") {
            let mut words = rest.split_whitespace();
            let s: usize = words.next().and_then(|w| w.parse().ok()).ok_or("a bad state line")?;
            for w in words {
                m.goal[s] |= w == "goal";
                m.terminal[s] |= w == "goal" || w == "sink";
            }
            state = Some(s);
        } else if t.starts_with("action") {
            let s = state.ok_or("an action before any state")?;
            m.rows.push((s, Vec::new()));
        } else if let Some((target, p)) = t.split_once(':') {
            let target: usize = target.trim().parse().map_err(|_| "a bad target")?;
            let p = parse_exact(p.trim()).ok_or("a bad probability")?;
            m.rows.last_mut().ok_or("a transition outside an action")?.1.push((target, p));
        }
    }
    m.rows.retain(|(s, _)| !m.terminal[*s]);
    // The rows as the distributions they are meant to be.
    for (_, row) in &mut m.rows {
        let sum: Q = row.iter().map(|(_, p)| p.clone()).sum();
        row.iter_mut().for_each(|(_, p)| *p = &*p / &sum);
    }
    Ok(m)
}

impl ExactModel {
    /// The chain of per-row weights `w` (one per row, summing to 1 over each state's
    /// rows): P(s, ·) = Σ_r w_r T_r(s, ·).
    fn chain(&self, w: &[Q]) -> Vec<Vec<Q>> {
        let mut p = vec![vec![Q::zero(); self.n]; self.n];
        for ((s, row), wr) in self.rows.iter().zip(w) {
            for (t, pr) in row {
                p[*s][*t] += wr * pr;
            }
        }
        p
    }

    /// The exact probability of reaching `goal` in the chain `p` from every state: 1 on
    /// goal, 0 where no path reaches it, and (I − P) y = P·1_goal on the rest.
    fn reach(&self, p: &[Vec<Q>]) -> Vec<Q> {
        let n = self.n;
        let mut can = self.goal.clone();
        let mut changed = true;
        while changed {
            changed = false;
            for s in 0..n {
                if !can[s] && !self.terminal[s] && (0..n).any(|t| can[t] && p[s][t].is_positive()) {
                    can[s] = true;
                    changed = true;
                }
            }
        }
        let unknown: Vec<usize> = (0..n).filter(|&s| can[s] && !self.goal[s]).collect();
        let k = unknown.len();
        let mut a = vec![vec![Q::zero(); k + 1]; k];
        for (i, &s) in unknown.iter().enumerate() {
            for (j, &t) in unknown.iter().enumerate() {
                a[i][j] = if i == j { Q::one() } else { Q::zero() } - &p[s][t];
            }
            a[i][k] = (0..n).filter(|&t| self.goal[t]).map(|t| p[s][t].clone()).sum();
        }
        let x = solve_exact(a);
        let mut y: Vec<Q> =
            (0..n).map(|s| if self.goal[s] { Q::one() } else { Q::zero() }).collect();
        for (i, &s) in unknown.iter().enumerate() {
            y[s] = x[i].clone();
        }
        y
    }

    /// P_max and P_min exactly: the best and worst over the deterministic policies (one
    /// attains each for reachability).
    fn extremes(&self) -> (Vec<Q>, Vec<Q>) {
        let of_state: Vec<Vec<usize>> = (0..self.n)
            .map(|s| (0..self.rows.len()).filter(|&r| self.rows[r].0 == s).collect())
            .collect();
        let free: Vec<usize> = (0..self.n).filter(|&s| !of_state[s].is_empty()).collect();
        let mut choice = vec![0usize; free.len()];
        let (mut best, mut worst): (Option<Vec<Q>>, Option<Vec<Q>>) = (None, None);
        loop {
            let mut w = vec![Q::zero(); self.rows.len()];
            for (i, &s) in free.iter().enumerate() {
                w[of_state[s][choice[i]]] = Q::one();
            }
            let y = self.reach(&self.chain(&w));
            best = Some(match best {
                None => y.clone(),
                Some(b) => {
                    b.into_iter().zip(&y).map(|(b, y)| if *y > b { y.clone() } else { b }).collect()
                }
            });
            worst = Some(match worst {
                None => y,
                Some(b) => b.into_iter().zip(y).map(|(b, y)| if y < b { y } else { b }).collect(),
            });
            // The next policy, as a mixed-radix counter.
            let mut i = 0;
            while i < free.len() {
                choice[i] += 1;
                if choice[i] < of_state[free[i]].len() {
                    break;
                }
                choice[i] = 0;
                i += 1;
            }
            if i == free.len() {
                break;
            }
        }
        let zero = || vec![Q::zero(); self.n];
        (best.unwrap_or_else(zero), worst.unwrap_or_else(zero))
    }
}

/// The solution of the regular system [A | b] (`k` rows of `k + 1`) by Gaussian
/// elimination in rationals.
fn solve_exact(mut a: Vec<Vec<Q>>) -> Vec<Q> {
    let k = a.len();
    for c in 0..k {
        let Some(p) = (c..k).find(|&r| !a[r][c].is_zero()) else {
            // Not reached: every unknown reaches the goal, so I − P is regular there.
            continue;
        };
        a.swap(c, p);
        let pivot = a[c][c].clone();
        let row_c: Vec<Q> = a[c].iter().map(|v| v / &pivot).collect();
        for r in 0..k {
            if r != c && !a[r][c].is_zero() {
                let f = a[r][c].clone();
                for j in c..=k {
                    let d = &f * &row_c[j];
                    a[r][j] -= d;
                }
            }
        }
        a[c] = row_c;
    }
    a.into_iter().map(|row| row[k].clone()).collect()
}

fn f(q: &Q) -> f64 {
    q.to_f64().unwrap_or(f64::NAN)
}

fn check_model(drn: &str, policy: &str) -> Result<bool, String> {
    let imported = mdp::import::drn::parse_drn(drn, Path::new("model.drn"))
        .map_err(|e| format!("a valid model was refused: {e}"))?;
    let terminal = |labels: &[String]| labels.iter().any(|l| l == "goal" || l == "sink");
    let opts = mdp::import::ImportOptions {
        keep_init: false,
        terminal: Some(&terminal),
        terminal_source: "goal | sink".into(),
    };
    let mdp = imported.to_mdp(&opts).map_err(|e| format!("a valid model was refused: {e}"))?;
    let pi: Vec<f64> = policy.lines().filter_map(|l| l.trim().parse().ok()).collect();
    let exact = exact_model(drn)?;
    if pi.len() != mdp.n_rows() || exact.rows.len() != mdp.n_rows() {
        return Err(format!(
            "{} policy entries, {} exact rows, {} rows loaded",
            pi.len(),
            exact.rows.len(),
            mdp.n_rows()
        ));
    }
    let n = mdp.n_states();
    let accepting: Vec<bool> = (0..n).map(|s| mdp.has_label(s, "goal")).collect();
    let reach = can_reach(&mdp, &accepting);
    // The reference: the policy's f64 values exactly, normalised per state.
    let mut w: Vec<Q> = pi.iter().map(|&p| Q::from_float(p).unwrap_or_else(Q::zero)).collect();
    for s in 0..n {
        let rows = mdp.rows(s);
        let sum: Q = w[rows.clone()].iter().cloned().sum();
        if sum.is_positive() {
            w[rows].iter_mut().for_each(|x| *x = &*x / &sum);
        }
    }
    let y_ref = exact.reach(&exact.chain(&w));
    let (p_max_ref, p_min_ref) = exact.extremes();
    let mut answered = true;
    let target = solvers::Target::new(&accepting, &reach);
    let y = solvers::YBarSolver::new(&mdp, target, &solvers::EvalOptions::default())
        .and_then(|mut ev| ev.y_bar(&pi));
    let y = match y {
        Ok(y) => {
            for s in 0..n {
                let want = f(&y_ref[s]);
                if (y.y[s] - want).abs() > Y_TOL || y.y[s].is_nan() {
                    return Err(format!("ȳ({s}) = {:e}, exactly {want:e}", y.y[s]));
                }
            }
            Some(y.y)
        }
        Err(e) => {
            refused("ȳ", &e);
            answered = false;
            None
        }
    };
    let ropts = ReachOptions::default();
    let mut bounds = Vec::new();
    for (extremum, want) in [(Extremum::Max, &p_max_ref), (Extremum::Min, &p_min_ref)] {
        match reach_probability(&mdp, &accepting, extremum, &ropts) {
            Ok(rp) => {
                check_reach(&rp, want, &exact, ropts.precision)?;
                bounds.push(rp);
            }
            Err(e) => {
                refused(extremum.symbol(), &e);
                if std::env::var_os("LTL_IRL_FUZZ_DUMP").is_some() {
                    eprintln!("{drn}");
                }
                answered = false;
            }
        }
    }
    if let (Some(y), [hi, lo]) = (&y, bounds.as_slice()) {
        for s in 0..n {
            if y[s] > hi.upper[s] + Y_TOL || y[s] < lo.lower[s] - Y_TOL {
                return Err(format!(
                    "ȳ({s}) = {:e} outside [P_min, P_max] = [{:e}, {:e}]",
                    y[s], lo.lower[s], hi.upper[s]
                ));
            }
        }
    }
    Ok(answered)
}

/// The bounds of `rp` contain the exact value `want`, its value is within ε, and its
/// policy attains it within [`POLICY_TOL`].
fn check_reach(rp: &Reachability, want: &[Q], exact: &ExactModel, eps: f64) -> Result<(), String> {
    let what = rp.extremum.symbol();
    for (s, want) in want.iter().map(f).enumerate() {
        if rp.lower[s] > want + BOUND_SLACK || rp.upper[s] < want - BOUND_SLACK {
            return Err(format!(
                "{what}({s}): bounds [{:e}, {:e}] miss the exact {want:e}",
                rp.lower[s], rp.upper[s]
            ));
        }
        if (rp.value[s] - want).abs() > eps + BOUND_SLACK {
            return Err(format!("{what}({s}) = {:e}, exactly {want:e}", rp.value[s]));
        }
    }
    let w: Vec<Q> = rp.policy.iter().map(|&p| if p > 0.0 { Q::one() } else { Q::zero() }).collect();
    let attained = exact.reach(&exact.chain(&w));
    for (s, (got, want)) in attained.iter().zip(want).enumerate() {
        if exact.terminal[s] {
            continue;
        }
        let (got, want) = (f(got), f(want));
        if (got - want).abs() > POLICY_TOL {
            return Err(format!("{what}({s}) = {want:e}, but the attaining policy gets {got:e}"));
        }
    }
    Ok(())
}

/// The states with a path to an `accepting` one (Reach(S̄_F)).
fn can_reach(mdp: &mdp::Mdp, accepting: &[bool]) -> Vec<bool> {
    let mut can = accepting.to_vec();
    let mut changed = true;
    while changed {
        changed = false;
        for r in 0..mdp.n_rows() {
            let s = mdp.row_state(r);
            if !can[s] && mdp.transitions(r).0.iter().any(|&t| can[t as usize]) {
                can[s] = true;
                changed = true;
            }
        }
    }
    can
}

// ---------------------------------------------------------------------------------------
// theta inputs

fn theta_input(rng: &mut ChaCha8Rng) -> Vec<(String, String)> {
    let case = rng.random_range(1..=3u8);
    let theta: Vec<String> =
        (0..8).map(|_| format!("{:e}", rng.random_range(-THETA_MAX..=THETA_MAX))).collect();
    vec![("theta.txt".into(), format!("case {case}\ntheta {}\n", theta.join(",")))]
}

fn check_theta(text: &str, paper: &irl::LoadedTask) -> Result<bool, String> {
    let field = |key: &str| {
        text.lines().find_map(|l| l.strip_prefix(key)).map(str::trim).unwrap_or_default()
    };
    let case = field("case ").parse::<u8>().ok().and_then(|n| irl::Case::from_number(n).ok());
    let Some(case) = case else {
        return Ok(false);
    };
    let Ok(learner) = irl::Learner::new(paper, case, None, None, None) else {
        return Err(format!("the paper task's learner for {case:?} could not be made"));
    };
    let k = learner.features().names().len();
    let theta: Vec<f64> =
        field("theta ").split(',').filter_map(|x| x.parse().ok()).take(k).collect();
    if theta.len() != k {
        return Ok(false);
    }
    let mut opts = irl::FitOptions::new(paper.settings.clone());
    opts.eval.linear.time_limit = 2.0;
    let pi = match learner.policy(&theta, &opts) {
        Ok(pi) => pi,
        Err(e) => {
            refused("π (theta)", &e);
            return Ok(false);
        }
    };
    let ep = learner.eval_product();
    let lifted = learner.lift_policy(&pi);
    let mut answers = Vec::new();
    for method in [solvers::LinearMethod::Direct, solvers::LinearMethod::Iterative] {
        let mut eval = opts.eval.clone();
        eval.linear.method = method;
        match irl::evaluate_policy(ep, &lifted, &eval) {
            Ok(e) => {
                if let Some((s, v)) =
                    e.y_bar.iter().enumerate().find(|(_, v)| !(0.0..=1.0).contains(*v))
                {
                    return Err(format!("{method:?}: ȳ({s}) = {v:e} at θ {theta:?}"));
                }
                answers.push(e.y_bar);
            }
            Err(e) => {
                refused(&format!("ȳ (theta, {method:?})"), &e);
                answers.push(Vec::new());
            }
        }
    }
    if let [a, b] = answers.as_slice()
        && !a.is_empty()
        && !b.is_empty()
        && let Some(s) = (0..a.len()).find(|&s| (a[s] - b[s]).abs() > METHODS_TOL)
    {
        return Err(format!("ȳ({s}): direct {:e}, iterative {:e} at θ {theta:?}", a[s], b[s]));
    }
    let ropts = ReachOptions::default();
    let (pm, acc) = (ep.mdp(), ep.accepting());
    if let (Ok(hi), Ok(lo)) = (
        reach_probability(pm, acc, Extremum::Max, &ropts),
        reach_probability(pm, acc, Extremum::Min, &ropts),
    ) {
        for y in answers.iter().filter(|y| !y.is_empty()) {
            if let Some(s) =
                (0..y.len()).find(|&s| y[s] > hi.upper[s] + Y_TOL || y[s] < lo.lower[s] - Y_TOL)
            {
                return Err(format!(
                    "ȳ({s}) = {:e} outside [P_min, P_max] = [{:e}, {:e}] at θ {theta:?}",
                    y[s], lo.lower[s], hi.upper[s]
                ));
            }
        }
    }
    let answered = answers.iter().all(|y| !y.is_empty());
    let Ok(mut problem) = learner.problem(&opts) else {
        return Ok(false);
    };
    // Case 1 learns on the MDP, where there is no ȳ to ask for.
    let wanted = if case == irl::Case::One { irl::Wanted::GRADIENT } else { irl::Wanted::ALL };
    match problem.evaluate(&theta, wanted) {
        Ok(e) => {
            let grad_ok = e.gradient.as_ref().is_some_and(|g| g.iter().all(|x| x.is_finite()));
            if !e.j.is_finite() || !grad_ok {
                return Err(format!("J = {:e}, ∇J = {:?} at θ {theta:?}", e.j, e.gradient));
            }
            Ok(answered)
        }
        Err(e) => {
            refused("J (theta)", &e);
            Ok(false)
        }
    }
}

/// With `LTL_IRL_FUZZ_WHY` set, says on stderr why an answer was refused (for the
/// breakdown in `docs/results/fuzz.md`).
fn refused(what: &str, e: &dyn std::fmt::Display) {
    if std::env::var_os("LTL_IRL_FUZZ_WHY").is_some() {
        let text = e.to_string();
        let short: String = text.chars().take(400).collect();
        eprintln!("refused {what}: {short}");
    }
}
