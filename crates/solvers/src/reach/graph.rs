//! The graph analysis of `reach`: the states of value 0 and of value 1 found exactly,
//! before any iteration (Baier & Katoen, *Principles of Model Checking*, Alg. 45–46).

use super::NONE;
use mdp::Mdp;

/// The states from which every policy reaches `target` with probability 1 (P_min = 1, the
/// targets included), by graph analysis alone: where every policy's ȳ must be 1.
pub fn surely_reached(mdp: &Mdp, target: &[bool]) -> Vec<bool> {
    let preds = predecessors(mdp);
    let (zero, _) = can_avoid(mdp, target, &preds);
    let one = surely_reach_every(mdp, target, &zero, &preds);
    (0..mdp.n_states()).map(|s| target[s] || one[s]).collect()
}

/// For every state, the rows that have it as a successor (CSR: `ptr`, `rows`).
pub(super) struct Preds {
    pub(super) ptr: Vec<usize>,
    pub(super) rows: Vec<u32>,
}

pub(super) fn predecessors(mdp: &Mdp) -> Preds {
    let n = mdp.n_states();
    let mut ptr = vec![0usize; n + 1];
    for r in 0..mdp.n_rows() {
        for &t in mdp.transitions(r).0 {
            ptr[t as usize + 1] += 1;
        }
    }
    for s in 0..n {
        ptr[s + 1] += ptr[s];
    }
    let mut fill = ptr.clone();
    let mut rows = vec![0u32; ptr[n]];
    for r in 0..mdp.n_rows() {
        for &t in mdp.transitions(r).0 {
            rows[fill[t as usize]] = r as u32;
            fill[t as usize] += 1;
        }
    }
    Preds { ptr, rows }
}

/// States from which no path reaches `target` (P_max = 0).
pub(super) fn cannot_reach(mdp: &Mdp, target: &[bool], preds: &Preds) -> Vec<bool> {
    backward(mdp, preds, target, |_| true).iter().map(|&r| !r).collect()
}

/// The states with a path to a state of `from` through states that `enter` lets in (a
/// backward search over `preds`; the states of `from` included).
pub(super) fn backward(
    mdp: &Mdp,
    preds: &Preds,
    from: &[bool],
    enter: impl Fn(usize) -> bool,
) -> Vec<bool> {
    let mut reach = from.to_vec();
    let mut stack: Vec<usize> = (0..mdp.n_states()).filter(|&s| from[s]).collect();
    while let Some(t) = stack.pop() {
        for &r in &preds.rows[preds.ptr[t]..preds.ptr[t + 1]] {
            let s = mdp.row_state(r as usize);
            if !reach[s] && enter(s) {
                reach[s] = true;
                stack.push(s);
            }
        }
    }
    reach
}

/// States where some policy avoids `target` for ever (P_min = 0), and for each of them
/// a row all of whose successors are such states (`NONE` elsewhere).
pub(super) fn can_avoid(mdp: &Mdp, target: &[bool], preds: &Preds) -> (Vec<bool>, Vec<u32>) {
    let n = mdp.n_states();
    // R: least fixed point of F ∪ {s with rows, every row having a successor in R}.
    let mut in_r = target.to_vec();
    let mut row_hits = vec![false; mdp.n_rows()];
    let mut open: Vec<usize> = (0..n).map(|s| mdp.rows(s).len()).collect();
    let mut stack: Vec<usize> = (0..n).filter(|&s| target[s]).collect();
    while let Some(t) = stack.pop() {
        for &r in &preds.rows[preds.ptr[t]..preds.ptr[t + 1]] {
            let r = r as usize;
            if row_hits[r] {
                continue;
            }
            row_hits[r] = true;
            let s = mdp.row_state(r);
            open[s] -= 1;
            if open[s] == 0 && !in_r[s] {
                in_r[s] = true;
                stack.push(s);
            }
        }
    }
    let zero: Vec<bool> = in_r.iter().map(|&r| !r).collect();
    let avoid = (0..n)
        .map(|s| {
            if !zero[s] {
                return NONE;
            }
            mdp.rows(s).find(|&r| !row_hits[r]).map_or(NONE, |r| r as u32)
        })
        .collect();
    (zero, avoid)
}

/// States outside `target` with P_max = 1 (Baier & Katoen, Alg. 46 in effect): the
/// greatest U ⊆ ¬`zero` such that every state of U reaches `target` inside U, i.e. the
/// least R = target ∪ {s ∈ U : some row of s has all its successors in U and one in R}
/// equals U; and for each of them the row that put it into R in the last round (a
/// policy that follows these rows moves towards `target` with every step and never
/// leaves U, so reaches it with probability 1).
pub(super) fn surely_reach_some(
    mdp: &Mdp,
    target: &[bool],
    zero: &[bool],
    preds: &Preds,
) -> (Vec<bool>, Vec<u32>) {
    let n = mdp.n_states();
    let mut in_u: Vec<bool> = (0..n).map(|s| !zero[s]).collect();
    loop {
        let row_in_u: Vec<bool> = (0..mdp.n_rows())
            .map(|r| mdp.transitions(r).0.iter().all(|&t| in_u[t as usize]))
            .collect();
        let mut in_r = target.to_vec();
        let mut via = vec![NONE; n];
        let mut stack: Vec<usize> = (0..n).filter(|&s| target[s]).collect();
        while let Some(t) = stack.pop() {
            for &r in &preds.rows[preds.ptr[t]..preds.ptr[t + 1]] {
                let s = mdp.row_state(r as usize);
                if in_u[s] && !in_r[s] && row_in_u[r as usize] {
                    in_r[s] = true;
                    via[s] = r;
                    stack.push(s);
                }
            }
        }
        if in_r == in_u {
            let one = (0..n).map(|s| in_u[s] && !target[s]).collect();
            return (one, via);
        }
        in_u = in_r;
    }
}

/// States outside `target` with P_min = 1: those from which no path avoiding `target`
/// reaches a state of `zero` (P_min = 0: a policy avoids `target` for ever there), the
/// complement of a backward search from `zero` that does not pass through `target`
/// (avoiding `target` with positive probability means ending in an end component, or a
/// terminal state, outside it, and such states are in `zero`).
pub(super) fn surely_reach_every(
    mdp: &Mdp,
    target: &[bool],
    zero: &[bool],
    preds: &Preds,
) -> Vec<bool> {
    let can_miss = backward(mdp, preds, zero, |s| !target[s]);
    (0..mdp.n_states()).map(|s| !can_miss[s] && !target[s]).collect()
}
