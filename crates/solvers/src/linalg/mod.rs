//! The linear-algebra layer: what solves one diagonal block of a system
//! (I − αP_x)_bb z = b, knowing nothing of MDPs, policies or the paper's equations.
//!
//! | file | what |
//! |---|---|
//! | `band.rs` | band LU with partial pivoting after reverse Cuthill–McKee (small blocks) |
//! | `sparse_lu.rs` | faer's sparse LU of a block, symbolic analysis reused |
//! | `ilu.rs` | ILU(k): pattern with fill, update list, numeric elimination |
//! | `ellpack.rs` | fixed-width sparse rows for products and triangular sweeps |
//! | `block_matrix.rs` | an iterative block: A and its ILU factors in level order |
//! | `krylov.rs` | BiCGSTAB and restarted GMRES, right-preconditioned |
//! | `jacobi.rs` | Jacobi iteration, the last fallback |
//! | `dense.rs` | small dense solves (faer's LU and QR) |
//! | `kernels.rs` | reductions, stop rules, scratch vectors |

pub(crate) mod band;
pub(crate) mod block_matrix;
pub(crate) mod dense;
mod ellpack;
mod ilu;
pub(crate) mod jacobi;
pub(crate) mod kernels;
pub(crate) mod krylov;
pub(crate) mod sparse_lu;

/// The transpose of the pattern `ptr`/`col` (`n` rows and columns, compressed rows): row j
/// of the result holds the rows i that have column j, in increasing order of i (the order
/// they are met in). Used for the predecessors of Kosaraju's first pass
/// ([`crate::scc::kosaraju`]) and the symmetrised pattern of reverse Cuthill–McKee
/// ([`band::rcm_order`]).
pub(crate) fn transpose_pattern(n: usize, ptr: &[usize], col: &[u32]) -> (Vec<usize>, Vec<u32>) {
    let mut t_ptr = vec![0usize; n + 1];
    col[..ptr[n]].iter().for_each(|&j| t_ptr[j as usize + 1] += 1);
    for j in 0..n {
        t_ptr[j + 1] += t_ptr[j];
    }
    let mut at = t_ptr[..n].to_vec();
    let mut t = vec![0u32; ptr[n]];
    for i in 0..n {
        for &j in &col[ptr[i]..ptr[i + 1]] {
            t[at[j as usize]] = i as u32;
            at[j as usize] += 1;
        }
    }
    (t_ptr, t)
}
