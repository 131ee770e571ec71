//! Tests of the iterative block methods: kernels, ILU(k) in level order, and the
//! Krylov methods and Jacobi on grids, forward and transposed.

use super::*;
use crate::SolverError;
use crate::budget::Deadline;
use crate::linalg::jacobi::jacobi;
use crate::linalg::kernels::{Goal, Stop, Workspace, axpy_dot, dot, norm_inf};
use crate::linalg::krylov::{Solver, bicgstab, gmres};

/// The chunked reductions agree with left-to-right loops on lengths around the lane
/// count, and `norm_inf` keeps a NaN anywhere (the solvers' finiteness checks rely on
/// it).
#[test]
fn chunked_reductions_match_plain_loops_and_propagate_nan() {
    for n in [0usize, 1, 7, 8, 9, 16, 23, 100] {
        let a: Vec<f64> = (0..n).map(|i| ((i * 37 % 11) as f64 - 5.0) * 0.3).collect();
        let b: Vec<f64> = (0..n).map(|i| ((i * 13 % 7) as f64 - 3.0) * 0.7).collect();
        let u: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
        let plain_dot: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
        assert!((dot(&a, &b) - plain_dot).abs() < 1e-12, "dot, n = {n}");
        let plain_max = a.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
        assert_eq!(norm_inf(&a), plain_max, "norm, n = {n}");
        let h = 0.37;
        let updated: Vec<f64> = a.iter().zip(&b).map(|(w, v)| w - h * v).collect();
        for with in [Some(&u[..]), None] {
            let mut w = a.clone();
            let got = axpy_dot(&mut w, h, &b, with);
            assert_eq!(w, updated, "axpy, n = {n}");
            let other = with.unwrap_or(&updated);
            let want: f64 = updated.iter().zip(other).map(|(x, y)| x * y).sum();
            assert!((got - want).abs() < 1e-12, "axpy_dot, n = {n}");
        }
        for at in [0, n / 2, n.saturating_sub(1)] {
            if n > 0 {
                let mut c = a.clone();
                c[at] = f64::NAN;
                assert!(norm_inf(&c).is_nan(), "NaN at {at} of {n}");
            }
        }
    }
}

/// A random sparse CSR P on an m×m grid (5-point pattern, diagonal explicit), rows
/// summing to 1; some entries negative when `signed`.
fn grid_p(m: usize, signed: bool, seed: u64) -> (Vec<usize>, Vec<u32>, Vec<f64>, Vec<usize>) {
    let n = m * m;
    let mut rnd = crate::test_grid::uniform(seed);
    let (mut row_ptr, mut col, mut p, mut diag) = (vec![0], Vec::new(), Vec::new(), Vec::new());
    for i in 0..n {
        let mut cols = crate::test_grid::neighbours(m, i);
        cols.sort_unstable();
        // Positive weights π; with `signed`, w = π(1 + c) with Σπc = 0, like the
        // weights w = π(1 + Q − V) of the exact derivative: rows still sum to 1.
        let pi: Vec<f64> = cols.iter().map(|_| 0.1 + rnd()).collect();
        let z: f64 = pi.iter().sum();
        let pi: Vec<f64> = pi.iter().map(|x| x / z).collect();
        let u: Vec<f64> = cols.iter().map(|_| rnd()).collect();
        let mean: f64 = pi.iter().zip(&u).map(|(a, b)| a * b).sum();
        let w: Vec<f64> = pi
            .iter()
            .zip(&u)
            .map(|(p, x)| if signed { p * (1.0 + 1.5 * (x - mean)) } else { *p })
            .collect();
        let total = 1.0;
        for (&j, &x) in cols.iter().zip(&w) {
            if j == i {
                diag.push(col.len());
            }
            col.push(j as u32);
            p.push(x / total);
        }
        row_ptr.push(col.len());
    }
    (row_ptr, col, p, diag)
}

/// The block matrix of the whole pattern with values `p` (and preconditioner values
/// `prec`), refreshed and prepared both ways.
fn ready(
    n: usize,
    (row_ptr, col): (&[usize], &[u32]),
    p: &[f64],
    prec: Option<&[f64]>,
    alpha: f64,
) -> BlockMatrix {
    ready_filled(n, (row_ptr, col), p, prec, alpha, 0)
}

/// The diagonal of A = I − αP, 1 − αP_ii (0 where row i has no diagonal entry).
fn diagonal_of_a(n: usize, (row_ptr, col): (&[usize], &[u32]), p: &[f64], alpha: f64) -> Vec<f64> {
    (0..n)
        .map(|i| {
            (row_ptr[i]..row_ptr[i + 1])
                .find(|&e| col[e] as usize == i)
                .map_or(0.0, |e| 1.0 - alpha * p[e])
        })
        .collect()
}

/// [`ready`] with the preconditioner ILU(`fill`).
fn ready_filled(
    n: usize,
    (row_ptr, col): (&[usize], &[u32]),
    p: &[f64],
    prec: Option<&[f64]>,
    alpha: f64,
    fill: usize,
) -> BlockMatrix {
    let mut m = BlockMatrix::new(0..n, row_ptr, col, fill, IluOrder::ReverseCuthillMckee);
    let a_diag = diagonal_of_a(n, (row_ptr, col), p, alpha);
    m.refresh(Values { p, a_diag: &a_diag }, prec, alpha);
    m.prepare(false, Stop::Rhs);
    m.prepare(true, Stop::Backward);
    m
}

fn dense_residual(m: &BlockMatrix, x: &[f64], b: &[f64], transpose: bool) -> f64 {
    let mut ax = vec![0.0; b.len()];
    m.apply(x, &mut ax, transpose);
    ax.iter().zip(b).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)
}

/// ILU(0) in the order of the rows of `a`, written out densely: the reference for the
/// level-ordered, fixed-width factors.
fn reference_ilu0(n: usize, pattern: &[Vec<usize>], a: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let mut lu = a.to_vec();
    for i in 0..n {
        for k in 0..i {
            if !pattern[i].contains(&k) {
                continue;
            }
            lu[i][k] /= lu[k][k];
            for j in k + 1..n {
                if pattern[i].contains(&j) && pattern[k].contains(&j) {
                    lu[i][j] -= lu[i][k] * lu[k][j];
                }
            }
        }
    }
    lu
}

/// The level order and the fixed-width rows change nothing but the speed: A x agrees
/// with the dense matrix, the stored factors with a dense ILU(0) in the base order
/// (to their `f32` precision), and the ILU(0) solves, forward and transposed, with dense
/// substitution by the stored factors (to `f64` rounding), on a signed matrix of the given
/// pattern.
fn check_level_order_against_reference(mut pattern: Vec<Vec<usize>>, overflow: bool) {
    let n = pattern.len();
    let mut rnd = crate::test_grid::uniform(5);
    let (mut row_ptr, mut col, mut p) = (vec![0], Vec::new(), Vec::new());
    let mut dense = vec![vec![0.0; n]; n];
    for (i, cols) in pattern.iter_mut().enumerate() {
        cols.sort_unstable();
        let w: Vec<f64> = cols.iter().map(|_| rnd() - 0.25).collect();
        let total: f64 = w.iter().map(|x| x.abs()).sum();
        for (&j, x) in cols.iter().zip(&w) {
            col.push(j as u32);
            p.push(x / total);
            dense[i][j] = f64::from(u8::from(i == j)) - 0.9 * x / total;
        }
        row_ptr.push(col.len());
    }
    let mut m = BlockMatrix::new(0..n, &row_ptr, &col, 0, IluOrder::ReverseCuthillMckee);
    assert!(m.order.iter().enumerate().any(|(p, &i)| p != i as usize), "order unchanged");
    let a_diag = diagonal_of_a(n, (&row_ptr, &col), &p, 0.9);
    m.refresh(Values { p: &p, a_diag: &a_diag }, None, 0.9);
    m.prepare(false, Stop::Rhs);
    m.prepare(true, Stop::Backward);
    let view = m.views.as_ref().expect("prepared");
    // The overflow of both factors' rows is read by the sweeps both ways (the transposed
    // sweeps scatter by the same rows).
    assert_eq!(!view.l.ov_col.is_empty() && !view.u.ov_col.is_empty(), overflow);
    // Everything below in the base order (reverse Cuthill–McKee), where the ILU is made:
    // k-th of the base order = block-local index base[k].
    let base = super::base_order(&(0..n), &row_ptr, &col);
    let mut rank = vec![0usize; n];
    for (k, &i) in base.iter().enumerate() {
        rank[i as usize] = k;
    }
    let permuted: Vec<Vec<usize>> =
        base.iter().map(|&i| pattern[i as usize].iter().map(|&j| rank[j]).collect()).collect();
    let dense: Vec<Vec<f64>> = base
        .iter()
        .map(|&i| base.iter().map(|&j| dense[i as usize][j as usize]).collect())
        .collect();
    let reference = reference_ilu0(n, &permuted, &dense);
    // The stored factors, in the base order.
    let mut lu = vec![vec![0.0; n]; n];
    for (p, c, v) in m.factors() {
        lu[rank[m.order[p] as usize]][rank[m.order[c] as usize]] = v;
    }
    for i in 0..n {
        for &j in &permuted[i] {
            let (got, want) = (lu[i][j], reference[i][j]);
            // Rounded to f32 once, after an elimination in f64 from earlier rows' f32
            // values: a few units of f32's last place.
            assert!(
                (got - want).abs() <= 1e-6 * want.abs().max(1.0),
                "factor ({i}, {j}): {got} against {want}"
            );
        }
    }
    // b in the base order, and in the block's own order for the matrix.
    let b: Vec<f64> = (0..n).map(|i| ((i * 7919) % 13) as f64 - 6.0).collect();
    let to_block = |x: &[f64]| -> Vec<f64> {
        let mut y = vec![0.0; n];
        for (k, &i) in base.iter().enumerate() {
            y[i as usize] = x[k];
        }
        y
    };
    for transpose in [false, true] {
        // The reference: A x, and (L̃Ũ)⁻¹ b or (L̃Ũ)⁻ᵀ b by dense substitution.
        let at = |i: usize, j: usize| if transpose { dense[j][i] } else { dense[i][j] };
        let want_ax: Vec<f64> = (0..n).map(|i| (0..n).map(|j| at(i, j) * b[j]).sum()).collect();
        let (l, u) = (
            |i: usize, j: usize| {
                if i == j {
                    1.0
                } else if j < i {
                    lu[i][j]
                } else {
                    0.0
                }
            },
            |i: usize, j: usize| if j >= i { lu[i][j] } else { 0.0 },
        );
        let mut want = b.clone();
        if transpose {
            // Ũᵀ y = b, then L̃ᵀ x = y.
            for i in 0..n {
                want[i] = (want[i] - (0..i).map(|k| u(k, i) * want[k]).sum::<f64>()) / u(i, i);
            }
            for i in (0..n).rev() {
                want[i] -= (i + 1..n).map(|k| l(k, i) * want[k]).sum::<f64>();
            }
        } else {
            for i in 0..n {
                want[i] -= (0..i).map(|k| l(i, k) * want[k]).sum::<f64>();
            }
            for i in (0..n).rev() {
                want[i] = (want[i] - (i + 1..n).map(|k| u(i, k) * want[k]).sum::<f64>()) / u(i, i);
            }
        }
        let (want_ax, want) = (to_block(&want_ax), to_block(&want));
        let mut b_int = vec![0.0; n];
        m.to_level_order(&to_block(&b), &mut b_int);
        let (mut out, mut got) = (vec![0.0; n], vec![0.0; n]);
        m.apply(&b_int, &mut out, transpose);
        m.to_block_order(&out, &mut got);
        let err = got.iter().zip(&want_ax).map(|(g, w)| (g - w).abs()).fold(0.0, f64::max);
        assert!(err < 1e-13, "A x, transpose {transpose}: {err}");
        m.precondition(&b_int, &mut out, transpose);
        m.to_block_order(&out, &mut got);
        let scale = want.iter().fold(1.0, |s: f64, w| s.max(w.abs()));
        let err = got.iter().zip(&want).map(|(g, w)| (g - w).abs()).fold(0.0, f64::max);
        assert!(err < 1e-12 * scale, "ILU solve, transpose {transpose}: {err}");
    }
}

/// A signed grid numbered column by column in two interleaved halves (so that the
/// levels are not the block's order), with a hub state that every tenth state leads
/// to and that leads to every seventh, and a first state that leads to every fifth (their
/// rows overflow the fixed width of L̃ and of Ũ);
/// and a random digraph, whose pattern is not symmetric (a state that another leads
/// to but not back must stay after it, though its own row may put it on an earlier
/// level).
#[test]
fn level_ordered_fixed_width_ilu_matches_the_ilu_of_the_base_order() {
    let m_side = 9;
    let cells = m_side * m_side;
    // Cell g gets index perm[g]: odd columns first, then even ones.
    let mut by_col: Vec<usize> = (0..cells).collect();
    by_col.sort_by_key(|&g| ((g % m_side) % 2 == 0, g % m_side, g / m_side));
    let mut perm = vec![0; cells];
    for (idx, &g) in by_col.iter().enumerate() {
        perm[g] = idx;
    }
    let hub = cells;
    let mut pattern: Vec<Vec<usize>> = vec![vec![hub]; cells + 1];
    for g in 0..cells {
        pattern[perm[g]] =
            crate::test_grid::neighbours(m_side, g).iter().map(|&h| perm[h]).collect();
        if g % 10 == 0 {
            pattern[perm[g]].push(hub);
        }
        if g % 7 == 0 {
            pattern[hub].push(perm[g]);
        }
    }
    // And the first state leads to every fifth: a long row of Ũ (the hub's is of L̃).
    for g in (5..cells).step_by(5) {
        if !pattern[0].contains(&perm[g]) {
            pattern[0].push(perm[g]);
        }
    }
    check_level_order_against_reference(pattern, true);
    let mut rnd = crate::test_grid::uniform(17);
    let random: Vec<Vec<usize>> = (0..60)
        .map(|i| {
            let mut cols = vec![i];
            cols.extend((0..3).map(|_| (rnd() * 60.0) as usize).filter(|&j| j != i));
            cols.sort_unstable();
            cols.dedup();
            cols
        })
        .collect();
    check_level_order_against_reference(random, false);
}

#[test]
fn ilu0_of_a_tridiagonal_matrix_is_its_exact_lu() {
    // No fill for a tridiagonal pattern, so ILU(0) = LU and one preconditioner
    // application solves the system, forward and transposed.
    let n: usize = 6;
    let (mut row_ptr, mut col, mut p) = (vec![0], Vec::new(), Vec::new());
    for i in 0..n {
        for j in i.saturating_sub(1)..(i + 2).min(n) {
            col.push(j as u32);
            p.push(if j == i { 0.2 } else { 0.3 + 0.05 * i as f64 });
        }
        row_ptr.push(col.len());
    }
    let m = ready(n, (&row_ptr, &col), &p, None, 0.9);
    let b: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
    for transpose in [false, true] {
        let mut x = vec![0.0; n];
        m.precondition(&b, &mut x, transpose);
        // To the precision of the factors, stored in f32 (‖b‖∞ = 6).
        let r = dense_residual(&m, &x, &b, transpose);
        assert!(r < 6.0 * 1e-6, "transpose {transpose}: {r}");
    }
}

/// GMRES on signed grids, preconditioned by the ILU(0) of the signed matrix itself
/// and by that of the nonnegative matrix with the same π (the Newton set-up), forward
/// and transposed, from a zero and from a nonzero start.
#[test]
fn ilu_gmres_solves_signed_grids_with_either_preconditioner_both_ways() {
    let mut work = Workspace::default();
    let m_side = 30;
    let n = m_side * m_side;
    let (row_ptr, col, p_signed, _) = grid_p(m_side, true, 11);
    let (_, _, p_pi, _) = grid_p(m_side, false, 11);
    assert_ne!(p_signed, p_pi);
    for prec in [None, Some(p_pi.as_slice())] {
        let m = ready(n, (&row_ptr, &col), &p_signed, prec, 0.95);
        let b: Vec<f64> = (0..n).map(|i| ((i * 7919) % 13) as f64 - 6.0).collect();
        for transpose in [false, true] {
            for start in [0.0, 3.0] {
                let mut x = vec![start; n];
                let st = gmres(
                    &m,
                    &b,
                    &mut x,
                    Goal {
                        transpose,
                        tol: 1e-11,
                        max_iters: 2000,
                        stop: Stop::Rhs,
                        deadline: Deadline::NONE,
                    },
                    &mut work,
                )
                .unwrap();
                let res = dense_residual(&m, &x, &b, transpose) / 6.0;
                assert!(res <= 1e-11, "prec {} transpose {transpose}: {res}", prec.is_some());
                assert!(st.residual <= 1e-11 && st.iterations < 300, "{st:?}");
            }
        }
    }
    // An iteration limit that cannot be met is an error with the residual reached.
    let m = ready(n, (&row_ptr, &col), &p_signed, Some(&p_pi), 0.95);
    let b = vec![1.0; n];
    let mut x = vec![0.0; n];
    match gmres(
        &m,
        &b,
        &mut x,
        Goal {
            transpose: false,
            tol: 1e-14,
            max_iters: 2,
            stop: Stop::Rhs,
            deadline: Deadline::NONE,
        },
        &mut work,
    ) {
        Err(SolverError::NotConverged { iterations, residual, .. }) => {
            assert_eq!(iterations, 2);
            assert!(residual > 1e-14 && residual.is_finite(), "{residual}");
        }
        other => panic!("expected NotConverged, got {other:?}"),
    }
}

/// A deadline that has passed stops each iterative method at its first check with
/// `OverTime` (iterations made and a finite residual), before its iteration limit.
#[test]
fn a_passed_deadline_stops_every_iterative_method() {
    let m_side = 20;
    let n = m_side * m_side;
    let (row_ptr, col, p, _) = grid_p(m_side, false, 3);
    let m = ready(n, (&row_ptr, &col), &p, None, 0.999);
    let mut work = Workspace::default();
    let methods: [(&str, Solver); 3] =
        [("bicgstab", bicgstab), ("gmres", gmres), ("jacobi", jacobi)];
    for (name, method) in methods {
        let b = vec![1.0; n];
        let mut x = vec![0.0; n];
        let goal = Goal {
            transpose: false,
            tol: 1e-14,
            max_iters: 1_000_000,
            stop: Stop::Rhs,
            deadline: Deadline::after(0.0),
        };
        match method(&m, &b, &mut x, goal, &mut work) {
            Err(SolverError::OverTime { iterations, residual, what, .. }) => {
                assert!(iterations < 1_000_000, "{name}: {iterations}");
                assert!(residual.is_finite() && residual > 1e-14, "{name}: {residual}");
                assert!(what.contains(&format!("block of {n} states")), "{name}: {what}");
            }
            other => panic!("{name}: expected OverTime, got {other:?}"),
        }
    }
}

/// After `refresh_keeping_preconditioner`, A is the new matrix and the ILU(0)
/// factors are the old one's, both ways; GMRES then solves the new system.
#[test]
fn a_kept_preconditioner_is_the_old_matrix_s_and_the_operator_the_new() {
    let m_side = 20;
    let n = m_side * m_side;
    let (row_ptr, col, p_old, _) = grid_p(m_side, false, 1);
    let (_, _, p_new, _) = grid_p(m_side, true, 2);
    let old = ready(n, (&row_ptr, &col), &p_old, None, 0.9);
    let new = ready(n, (&row_ptr, &col), &p_new, None, 0.9);
    let mut kept = ready(n, (&row_ptr, &col), &p_old, None, 0.9);
    let a_diag = diagonal_of_a(n, (&row_ptr, &col), &p_new, 0.9);
    kept.refresh_keeping_preconditioner(Values { p: &p_new, a_diag: &a_diag }, 0.9);
    kept.prepare(false, Stop::Rhs);
    kept.prepare(true, Stop::Backward);
    let b: Vec<f64> = (0..n).map(|i| ((i * 7919) % 13) as f64 - 6.0).collect();
    let mut work = Workspace::default();
    for transpose in [false, true] {
        let (mut got, mut want) = (vec![0.0; n], vec![0.0; n]);
        kept.apply(&b, &mut got, transpose);
        new.apply(&b, &mut want, transpose);
        assert_eq!(got, want, "A, transpose {transpose}");
        kept.precondition(&b, &mut got, transpose);
        old.precondition(&b, &mut want, transpose);
        assert_eq!(got, want, "factors, transpose {transpose}");
        let mut x = vec![0.0; n];
        gmres(
            &kept,
            &b,
            &mut x,
            Goal {
                transpose,
                tol: 1e-11,
                max_iters: 2000,
                stop: Stop::Rhs,
                deadline: Deadline::NONE,
            },
            &mut work,
        )
        .unwrap();
        let res = dense_residual(&new, &x, &b, transpose) / 6.0;
        assert!(res <= 1e-11, "transpose {transpose}: {res}");
    }
}

#[test]
fn ilu_bicgstab_solves_discounted_undiscounted_and_signed_grids_both_ways() {
    let mut work = Workspace::default();
    let m_side = 30;
    let n = m_side * m_side;
    for (alpha, signed) in [(0.9, false), (0.9, true), (0.999, false)] {
        let (row_ptr, col, p, _) = grid_p(m_side, signed, 7);
        let m = ready(n, (&row_ptr, &col), &p, None, alpha);
        let b: Vec<f64> = (0..n).map(|i| ((i * 7919) % 13) as f64 - 6.0).collect();
        for transpose in [false, true] {
            let mut x = b.clone();
            let st = bicgstab(
                &m,
                &b,
                &mut x,
                Goal {
                    transpose,
                    tol: 1e-11,
                    max_iters: 2000,
                    stop: Stop::Rhs,
                    deadline: Deadline::NONE,
                },
                &mut work,
            )
            .unwrap();
            let res = dense_residual(&m, &x, &b, transpose) / 6.0;
            assert!(res <= 1e-11, "α {alpha} signed {signed} transpose {transpose}: {res}");
            assert!(st.iterations < 200, "ILU(0) should make this quick: {}", st.iterations);
        }
    }
}

/// ILU(k): with k ≥ n the fill is complete and the factors are A's exact LU (these
/// rows are diagonally dominant, so no pivoting is needed): the preconditioner inverts
/// A, both ways, to the precision of its f32 factors. With k = 1 the pattern grows, A x is the same bit for bit (the fill
/// holds explicit zeros of A), and on a grid whose chain escapes slowly (α = 0.999)
/// BiCGSTAB and GMRES need fewer iterations than with ILU(0).
#[test]
fn ilu_k_tends_to_the_exact_lu_and_ilu1_needs_fewer_iterations_than_ilu0() {
    let m_side = 16;
    let n = m_side * m_side;
    let (row_ptr, col, p, _) = grid_p(m_side, false, 5);
    let make = |fill: usize, alpha: f64| ready_filled(n, (&row_ptr, &col), &p, None, alpha, fill);
    let b: Vec<f64> = (0..n).map(|i| ((i * 7919) % 13) as f64 - 6.0).collect();
    let full = make(n, 0.95);
    for transpose in [false, true] {
        let (mut ab, mut back) = (vec![0.0; n], vec![0.0; n]);
        full.apply(&b, &mut ab, transpose);
        full.precondition(&ab, &mut back, transpose);
        // To the precision of the factors, stored in f32 (|b_i| ≤ 6).
        for (x, y) in back.iter().zip(&b) {
            assert!((x - y).abs() < 1e-5, "complete fill, transpose {transpose}: {x} vs {y}");
        }
    }
    let (zero, one) = (make(0, 0.999), make(1, 0.999));
    assert!(one.col.len() > zero.col.len() && full.col.len() > one.col.len());
    let mut work = Workspace::default();
    for transpose in [false, true] {
        let (mut a0, mut a1) = (vec![0.0; n], vec![0.0; n]);
        zero.apply(&b, &mut a0, transpose);
        one.apply(&b, &mut a1, transpose);
        assert_eq!(a0, a1, "A x, transpose {transpose}");
        let mut iterations = |m: &BlockMatrix, krylov: Solver| {
            let mut x = b.clone();
            let st = krylov(
                m,
                &b,
                &mut x,
                Goal {
                    transpose,
                    tol: 1e-10,
                    max_iters: 5000,
                    stop: Stop::Rhs,
                    deadline: Deadline::NONE,
                },
                &mut work,
            );
            assert!(dense_residual(m, &x, &b, transpose) / 6.0 <= 1e-10);
            st.unwrap().iterations
        };
        for (krylov, name) in [(bicgstab as Solver, "BiCGSTAB"), (gmres as Solver, "GMRES")] {
            let (i0, i1) = (iterations(&zero, krylov), iterations(&one, krylov));
            assert!(i1 < i0, "{name}, transpose {transpose}: ILU(1) {i1} against ILU(0) {i0}");
        }
    }
}

#[test]
fn jacobi_solves_discounted_and_signed_grids_both_ways() {
    let mut work = Workspace::default();
    let m_side = 20;
    let n = m_side * m_side;
    for (alpha, signed) in [(0.9, false), (0.9, true)] {
        let (row_ptr, col, p, _) = grid_p(m_side, signed, 3);
        let m = ready(n, (&row_ptr, &col), &p, None, alpha);
        let b: Vec<f64> = (0..n).map(|i| ((i * 7919) % 13) as f64 - 6.0).collect();
        for transpose in [false, true] {
            let mut x = b.clone();
            jacobi(
                &m,
                &b,
                &mut x,
                Goal {
                    transpose,
                    tol: 1e-11,
                    max_iters: 5000,
                    stop: Stop::Rhs,
                    deadline: Deadline::NONE,
                },
                &mut work,
            )
            .unwrap();
            let res = dense_residual(&m, &x, &b, transpose) / 6.0;
            assert!(res <= 1e-11, "α {alpha} signed {signed} transpose {transpose}: {res}");
        }
    }
    // Undiscounted with no escape is singular: Jacobi must say it did not converge.
    let (row_ptr, col, p, _) = grid_p(m_side, false, 3);
    let m = ready(n, (&row_ptr, &col), &p, None, 1.0);
    let b = vec![1.0; n];
    let mut x = b.clone();
    assert!(matches!(
        jacobi(
            &m,
            &b,
            &mut x,
            Goal {
                transpose: false,
                tol: 1e-11,
                max_iters: 50,
                stop: Stop::Rhs,
                deadline: Deadline::NONE
            },
            &mut work
        ),
        Err(SolverError::NotConverged { .. })
    ));
}

/// Where a row of P has 255 entries or more, the entries' sources are kept as slots, not
/// as byte offsets into their rows: A x, forward and transposed, is the dense matrix's
/// either way (a tridiagonal matrix with a hub row).
#[test]
fn a_row_of_255_entries_keeps_its_sources_as_slots() {
    for n in [200usize, 300] {
        let (mut row_ptr, mut col, mut p) = (vec![0], Vec::new(), Vec::new());
        let mut dense = vec![vec![0.0; n]; n];
        for i in 0..n {
            // State 0 leads to every state; the others to their neighbours and to 0.
            let cols: Vec<usize> = if i == 0 {
                (0..n).collect()
            } else {
                let mut c = vec![0, i - 1, i];
                if i + 1 < n {
                    c.push(i + 1);
                }
                c.dedup();
                c
            };
            for &j in &cols {
                col.push(j as u32);
                p.push(1.0 / cols.len() as f64);
                dense[i][j] = f64::from(u8::from(i == j)) - 0.9 / cols.len() as f64;
            }
            row_ptr.push(col.len());
        }
        let m = ready(n, (&row_ptr, &col), &p, None, 0.9);
        assert_eq!(matches!(m.src, Sources::Slot(_)), n >= 255, "n = {n}");
        let b: Vec<f64> = (0..n).map(|i| ((i * 7919) % 13) as f64 - 6.0).collect();
        for transpose in [false, true] {
            let at = |i: usize, j: usize| if transpose { dense[j][i] } else { dense[i][j] };
            let want: Vec<f64> = (0..n).map(|i| (0..n).map(|j| at(i, j) * b[j]).sum()).collect();
            let (mut b_int, mut out, mut got) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            m.to_level_order(&b, &mut b_int);
            m.apply(&b_int, &mut out, transpose);
            m.to_block_order(&out, &mut got);
            let err = got.iter().zip(&want).map(|(g, w)| (g - w).abs()).fold(0.0, f64::max);
            assert!(err < 1e-13, "n = {n}, transpose {transpose}: {err}");
        }
    }
}

/// In reverse Cuthill–McKee order, a block's numbering does not decide how good a
/// preconditioner its ILU is: a 40×40 grid takes about as many ILU(0)-BiCGSTAB
/// iterations, forward and transposed, numbered in row order as numbered at random (54
/// and 56 against 59 and 55), where in the block's own order the random numbering takes
/// at least a fifth more (81 forward, against 57 in row order).
#[test]
fn a_scrambled_numbering_costs_no_iterations_in_rcm_order() {
    let mut work = Workspace::default();
    let m_side = 40;
    let n = m_side * m_side;
    let (row_ptr, col, p, _) = grid_p(m_side, false, 11);
    // A random permutation: new index of each state.
    let mut rnd = crate::test_grid::uniform(3);
    let mut new_of: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        new_of.swap(i, (rnd() * (i + 1) as f64) as usize % (i + 1));
    }
    let mut old_of = vec![0; n];
    for (i, &k) in new_of.iter().enumerate() {
        old_of[k] = i;
    }
    let (mut rp, mut cl, mut pv) = (vec![0], Vec::new(), Vec::new());
    for &i in &old_of {
        let mut row: Vec<(u32, f64)> =
            (row_ptr[i]..row_ptr[i + 1]).map(|e| (new_of[col[e] as usize] as u32, p[e])).collect();
        row.sort_unstable_by_key(|x| x.0);
        cl.extend(row.iter().map(|x| x.0));
        pv.extend(row.iter().map(|x| x.1));
        rp.push(cl.len());
    }
    let b: Vec<f64> = (0..n).map(|i| ((i * 7919) % 13) as f64 - 6.0).collect();
    let b_scrambled: Vec<f64> = old_of.iter().map(|&i| b[i]).collect();
    let mut iterations =
        |(row_ptr, col, p): (&[usize], &[u32], &[f64]), b: &[f64], order, transpose| {
            let mut m = BlockMatrix::new(0..n, row_ptr, col, 0, order);
            let a_diag = diagonal_of_a(n, (row_ptr, col), p, 0.999);
            m.refresh(Values { p, a_diag: &a_diag }, None, 0.999);
            m.prepare(transpose, Stop::Rhs);
            let mut x = vec![0.0; n];
            let goal = Goal {
                transpose,
                tol: 1e-10,
                max_iters: 5000,
                stop: Stop::Rhs,
                deadline: Deadline::NONE,
            };
            let st = bicgstab(&m, b, &mut x, goal, &mut work).unwrap();
            assert!(dense_residual(&m, &x, b, transpose) / 6.0 <= 1e-10);
            st.iterations
        };
    for transpose in [false, true] {
        let mut count = |order| {
            let natural = iterations((&row_ptr, &col, &p), &b, order, transpose);
            (natural, iterations((&rp, &cl, &pv), &b_scrambled, order, transpose))
        };
        let (natural, scrambled) = count(IluOrder::ReverseCuthillMckee);
        assert!(
            4 * scrambled <= 5 * natural,
            "RCM, transpose {transpose}: {scrambled} iterations numbered at random, {natural} in row order"
        );
        if !transpose {
            let (natural, scrambled) = count(IluOrder::Own);
            assert!(
                5 * scrambled >= 6 * natural,
                "own order: {scrambled} iterations numbered at random, {natural} in row order"
            );
        }
    }
}
