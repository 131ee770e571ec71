//! Everything `ltl-irl objective` prints, recomputed from `ltl-irl export-problem`'s JSON
//! alone by dense linear algebra written here (not the solvers): Q of the maximum-entropy
//! model (`--policy-model maxent`) by soft value iteration, π, J_mle (Eq. 4), ȳ (Eq. 5),
//! J_side (Eq. 6) and the gradient by the chain rule through (I − γP_π) and (I − P_π),
//! on the paper's task (Cases 2 and 3) and the imported maze (PRISM), to 1e-9.

mod common;
use common::*;
use serde_json::Value;
use std::path::PathBuf;

/// The exported problem, as arrays.
struct Problem {
    n: usize,
    gamma: f64,
    mu: f64,
    lambda: f64,
    rows_of: Vec<Vec<usize>>,
    succ: Vec<Vec<(usize, f64)>>,
    /// F, row-major: rows × k.
    f: Vec<Vec<f64>>,
    demonstrated: Vec<(usize, f64)>,
    accepting: Vec<bool>,
    reach: Vec<bool>,
    initial: Vec<usize>,
}

fn idx(v: &Value) -> usize {
    v.as_u64().expect("an index") as usize
}

impl Problem {
    fn read(p: &Value) -> Problem {
        assert_eq!(p["g"], "sum", "the recomputation knows the paper's g only");
        let n = idx(&p["sizes"]["states"]);
        let nr = idx(&p["sizes"]["rows"]);
        let k = idx(&p["sizes"]["features"]);
        let mut rows_of = vec![Vec::new(); n];
        for r in p["rows"].as_array().unwrap() {
            rows_of[idx(&r["state"])].push(idx(&r["row"]));
        }
        let mut succ = vec![Vec::new(); nr];
        for t in p["transitions"].as_array().unwrap() {
            succ[idx(&t["row"])].push((idx(&t["next"]), t["probability"].as_f64().unwrap()));
        }
        let mut f = vec![vec![0.0; k]; nr];
        for e in p["features"]["entries"].as_array().unwrap() {
            f[idx(&e["row"])][idx(&e["feature"])] += e["value"].as_f64().unwrap();
        }
        let set = |key: &str| {
            let mut v = vec![false; n];
            p[key].as_array().unwrap().iter().for_each(|s| v[idx(s)] = true);
            v
        };
        Problem {
            n,
            gamma: p["gamma"].as_f64().unwrap(),
            mu: p["mu"].as_f64().unwrap(),
            lambda: p["lambda"].as_f64().unwrap(),
            rows_of,
            succ,
            f,
            demonstrated: p["demonstrated"]
                .as_array()
                .unwrap()
                .iter()
                .map(|d| (idx(&d["row"]), d["count"].as_f64().unwrap()))
                .collect(),
            accepting: set("accepting"),
            reach: set("reach_accepting"),
            initial: p["initial"].as_array().unwrap().iter().map(idx).collect(),
        }
    }

    fn expect(&self, row: usize, v: &[f64]) -> f64 {
        self.succ[row].iter().map(|&(s, p)| p * v[s]).sum()
    }
}

/// Solves A X = B (B with `m` columns, row-major) by Gaussian elimination with partial
/// pivoting.
fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
    let n = a.len();
    for c in 0..n {
        let p = (c..n).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs())).unwrap();
        a.swap(c, p);
        b.swap(c, p);
        for i in c + 1..n {
            let l = a[i][c] / a[c][c];
            if l == 0.0 {
                continue;
            }
            for j in c..n {
                a[i][j] -= l * a[c][j];
            }
            for j in 0..b[i].len() {
                b[i][j] -= l * b[c][j];
            }
        }
    }
    for c in (0..n).rev() {
        for j in 0..b[c].len() {
            let s: f64 = (c + 1..n).map(|i| a[c][i] * b[i][j]).sum();
            b[c][j] = (b[c][j] - s) / a[c][c];
        }
    }
    b
}

/// Solves x = P x + c for each column c of `cs` over a substochastic chain `p` (m × m,
/// self-loops included) whose rows send `lost` out of the chain (all of it: 1 − Σ_j P(i, j)
/// computed as a sum) by state reduction (Grassmann, Taksar and Heyman): each pivot 1 − P(k,k) is the sum of
/// what k sends elsewhere, never a subtraction, so the chain's conditioning costs no
/// digits of the matrix part.
fn gth(mut p: Vec<Vec<f64>>, lost: &[f64], mut cs: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
    let m = p.len();
    let mut lost = lost.to_vec();
    let mut pivot = vec![0.0; m];
    for k in (0..m).rev() {
        pivot[k] = (0..k).map(|j| p[k][j]).sum::<f64>() + lost[k];
        for i in 0..k {
            let w = p[i][k] / pivot[k];
            if w == 0.0 {
                continue;
            }
            for j in 0..k {
                p[i][j] += w * p[k][j];
            }
            lost[i] += w * lost[k];
            for c in cs.iter_mut() {
                c[i] += w * c[k];
            }
        }
    }
    for c in cs.iter_mut() {
        for k in 0..m {
            let within: f64 = (0..k).map(|j| p[k][j] * c[j]).sum();
            c[k] = (c[k] + within) / pivot[k];
        }
    }
    cs
}

/// J_mle, J_side, ∇J_side and ȳ at θ under the maximum-entropy model.
fn recompute(p: &Problem, theta: &[f64]) -> (f64, f64, Vec<f64>, Vec<f64>) {
    let (n, k, g) = (p.n, theta.len(), p.gamma);
    let r: Vec<f64> = p.f.iter().map(|f| f.iter().zip(theta).map(|(a, b)| a * b).sum()).collect();
    // Q: soft value iteration to the floor, V(s) = log Σ_a exp Q(s,a), 0 without rows.
    let mut v = vec![0.0; n];
    for _ in 0..100_000 {
        let next: Vec<f64> = (0..n)
            .map(|s| {
                let q: Vec<f64> =
                    p.rows_of[s].iter().map(|&a| r[a] + g * p.expect(a, &v)).collect();
                let m = q.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                if q.is_empty() {
                    0.0
                } else {
                    m + q.iter().map(|x| (x - m).exp()).sum::<f64>().ln()
                }
            })
            .collect();
        let done = next.iter().zip(&v).all(|(a, b)| (a - b).abs() <= 1e-15 * a.abs().max(1.0));
        v = next;
        if done {
            break;
        }
    }
    let q: Vec<f64> = (0..r.len()).map(|a| r[a] + g * p.expect(a, &v)).collect();
    let mut pi = vec![0.0; r.len()];
    for s in 0..n {
        for &a in &p.rows_of[s] {
            pi[a] = (q[a] - v[s]).exp();
        }
    }
    let j_mle: f64 = p.demonstrated.iter().map(|&(a, c)| -c * pi[a].ln()).sum();
    // dV/dθ: (I − γP_π) dV = Σ_a π F; dQ = F + γ T dV; d log π = dQ − Σ π dQ.
    let mut a = vec![vec![0.0; n]; n];
    let mut b = vec![vec![0.0; k]; n];
    for s in 0..n {
        a[s][s] += 1.0;
        for &row in &p.rows_of[s] {
            for &(s2, pr) in &p.succ[row] {
                a[s][s2] -= g * pi[row] * pr;
            }
            for j in 0..k {
                b[s][j] += pi[row] * p.f[row][j];
            }
        }
    }
    let dv = solve(a, b);
    let dq: Vec<Vec<f64>> = (0..r.len())
        .map(|row| {
            (0..k)
                .map(|j| {
                    p.f[row][j]
                        + g * p.succ[row].iter().map(|&(s2, pr)| pr * dv[s2][j]).sum::<f64>()
                })
                .collect()
        })
        .collect();
    let mut dlogpi = dq.clone();
    for s in 0..n {
        for j in 0..k {
            let mean: f64 = p.rows_of[s].iter().map(|&a| pi[a] * dq[a][j]).sum();
            p.rows_of[s].iter().for_each(|&a| dlogpi[a][j] -= mean);
        }
    }
    let mut grad = vec![0.0; k];
    for &(row, c) in &p.demonstrated {
        for j in 0..k {
            grad[j] -= c * dlogpi[row][j];
        }
    }
    // ȳ: 1 on S̄_F, 0 off Reach, y = P_π y + b on the transient states (b the probability
    // of entering S̄_F in one step); and dȳ/dθ from (I − P_π) dy = Σ_a dπ T y there. By the
    // state reduction of Grassmann, Taksar and Heyman (`gth`): the chain of a near-
    // deterministic policy can linger 10⁹ steps (the maze at these θ), where a pivoted LU
    // of I − P_π loses ȳ in the fifth digit.
    let transient: Vec<usize> = (0..n).filter(|&s| p.reach[s] && !p.accepting[s]).collect();
    let mut pos = vec![usize::MAX; n];
    transient.iter().enumerate().for_each(|(i, &s)| pos[s] = i);
    let nt = transient.len();
    let mut chain = vec![vec![0.0; nt]; nt];
    let (mut to_f, mut lost) = (vec![0.0; nt], vec![0.0; nt]);
    for (i, &s) in transient.iter().enumerate() {
        for &row in &p.rows_of[s] {
            for &(s2, pr) in &p.succ[row] {
                let m = pi[row] * pr;
                match (p.accepting[s2], pos[s2]) {
                    (true, _) => to_f[i] += m,
                    (false, usize::MAX) => lost[i] += m,
                    (false, j) => chain[i][j] += m,
                }
            }
        }
    }
    // What leaves the chain, to S̄_F or elsewhere: the pivots of the reduction.
    let exits: Vec<f64> = lost.iter().zip(&to_f).map(|(a, b)| a + b).collect();
    let z = gth(chain.clone(), &exits, vec![to_f.clone()]);
    let mut y: Vec<f64> = (0..n).map(|s| if p.accepting[s] { 1.0 } else { 0.0 }).collect();
    transient.iter().enumerate().for_each(|(i, &s)| y[s] = z[0][i]);
    let rhs: Vec<Vec<f64>> = (0..k)
        .map(|j| {
            transient
                .iter()
                .map(|&s| {
                    // Σ_a dπ (T y − y(s)): Σ_a dπ = 0, and the contrast keeps the digits
                    // that T y ≈ y(s) would cancel.
                    let contrast = |row: usize| p.expect(row, &y) - y[s];
                    p.rows_of[s].iter().map(|&row| pi[row] * dlogpi[row][j] * contrast(row)).sum()
                })
                .collect()
        })
        .collect();
    let dy_cols = gth(chain, &exits, rhs);
    let dy: Vec<Vec<f64>> = (0..nt).map(|i| (0..k).map(|j| dy_cols[j][i]).collect()).collect();
    let side: f64 = p.initial.iter().map(|&s| y[s]).sum();
    let l2: f64 = theta.iter().map(|t| t * t).sum();
    let j_side = j_mle - p.mu * side + p.lambda * l2;
    for j in 0..k {
        let dside: f64 =
            p.initial.iter().filter(|&&s| pos[s] != usize::MAX).map(|&s| dy[pos[s]][j]).sum();
        grad[j] += -p.mu * dside + 2.0 * p.lambda * theta[j];
    }
    (j_mle, j_side, grad, y)
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
}

/// One task, case and θ: the program's numbers against the recomputed ones.
fn check(task: &str, case: &str, theta: &[f64]) {
    check_with(task, case, theta, &[]);
}

/// [`check`] with more flags for both commands; returns the printed J_mle.
fn check_with(task: &str, case: &str, theta: &[f64], flags: &[&str]) -> f64 {
    let theta_s = theta.iter().map(|t| t.to_string()).collect::<Vec<_>>().join(",");
    let model = [&["--policy-model", "maxent"][..], flags].concat();
    let exported =
        json(&[&["export-problem", task, "--case", case, "--output", "-"][..], &model].concat());
    assert_eq!(exported["policy_model"], "maxent");
    let printed =
        json(&[&["objective", task, "--case", case, "--theta", &theta_s][..], &model].concat());
    assert_eq!(printed["policy_model"], "maxent");
    let p = Problem::read(&exported);
    let (j_mle, j_side, grad, y) = recompute(&p, theta);
    let what = format!("{task} case {case} θ {theta_s}");
    let got = |key: &str| printed[key].as_f64().unwrap();
    assert!(close(got("j_mle"), j_mle), "{what}: J_mle {} vs {j_mle}", got("j_mle"));
    assert!(close(got("j_side"), j_side), "{what}: J_side {} vs {j_side}", got("j_side"));
    let g = floats(&printed["gradient"]);
    assert_eq!(g.len(), grad.len());
    for (j, (a, b)) in g.iter().zip(&grad).enumerate() {
        assert!(close(*a, *b), "{what}: ∂J/∂θ_{j} {a} vs {b}");
    }
    let yb = floats(&printed["y_bar"]);
    assert_eq!(yb.len(), y.len(), "{what}: ȳ on the learning product");
    for (s, (a, b)) in yb.iter().zip(&y).enumerate() {
        assert!((a - b).abs() <= 1e-9, "{what}: ȳ({s}) {a} vs {b}");
    }
    got("j_mle")
}

#[test]
fn absorbing_failed_ends_recompute_and_change_j_mle() {
    let task = paper_task();
    let rows = |flags: &[&str]| {
        let e =
            json(&[&["export-problem", &task, "--case", "3", "--output", "-"][..], flags].concat());
        (e["sizes"]["rows"].as_u64().unwrap(), e)
    };
    let (stop_rows, _) = rows(&[]);
    let (absorb_rows, exported) = rows(&["--terminal", "absorb"]);
    assert_eq!(exported["terminal_model"], "absorb");
    // (yellow, trap) and the other failed ends gain one self-loop row each.
    assert!(absorb_rows > stop_rows, "{absorb_rows} rows vs {stop_rows}");
    let theta = [0.3, 0.2, 0.1, 0.4, 0.1];
    for case in ["2", "3"] {
        let stop = check_with(&task, case, &theta, &[]);
        let absorb = check_with(&task, case, &theta, &["--terminal", "absorb"]);
        // The step cost keeps being paid in the failed ends: another likelihood.
        assert!((stop - absorb).abs() > 1e-6, "case {case}: J_mle {stop} vs {absorb}");
    }
}

#[test]
fn maxent_objective_recomputes_from_the_exported_problem_on_the_paper_task() {
    let task = paper_task();
    for case in ["2", "3"] {
        for theta in [[0.3, 0.2, 0.1, 0.4, 0.1], [-0.5, 1.0, 2.0, 3.0, 0.1]] {
            check(&task, case, &theta);
        }
    }
}

#[test]
fn maxent_objective_recomputes_from_the_exported_problem_on_the_imported_maze() {
    let task =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/import/maze-task.ron");
    let task = task.to_str().unwrap();
    let k = json(&["export-problem", task, "--case", "2", "--output", "-"])["sizes"]["features"]
        .as_u64()
        .unwrap() as usize;
    // The first θ makes a policy whose chain lingers 7·10⁸ steps (π down to 2.5·10⁻⁸).
    for scale in [1.0, 0.1] {
        for case in ["2", "3"] {
            let theta: Vec<f64> = (0..k).map(|j| scale * (0.4 - 0.3 * j as f64)).collect();
            check(task, case, &theta);
        }
    }
}
