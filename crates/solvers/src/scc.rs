//! Strongly connected components of a graph in compressed rows: Kosaraju's algorithm,
//! iterative (a recursive Tarjan overflowed the stack at 540 k nodes), replaying
//! `petgraph::algo::kosaraju_scc` step for step so that the components come in its order
//! (the order of the blocks decides the order of additions in the sweeps, and so the
//! last bits of every result), without building its graph (which was a large part of the
//! set-up of the ȳ system: docs/results/solver-notes.md). Used by the systems' blocks
//! ([`crate::system`]) and the end components of P_max/P_min ([`crate::reach`]).

use std::ops::Range;

/// The strongly connected components of the graph of `adj` (compressed successor
/// rows), in the order in which `petgraph::algo::kosaraju_scc` returns them for that
/// graph built with its edges added source by source in the order of `adj`: its
/// first pass replayed step for step (a depth-first post-order on the reversed graph
/// from the states in increasing order, a state's predecessors pushed latest-added
/// edge first, as its linked lists give them), then a search along the transitions
/// from each state in decreasing finishing time not yet in a component, which finds
/// exactly that state's component. Each state's component, and each component's
/// range of new indices.
pub(crate) fn kosaraju(
    n: usize,
    adj_ptr: &[usize],
    adj: &[u32],
) -> (Vec<usize>, Vec<Range<usize>>) {
    // Predecessors, compressed, each state's in increasing order of source (the order
    // their edges were added).
    let (in_ptr, pred) = crate::linalg::transpose_pattern(n, adj_ptr, adj);
    // First pass: petgraph's DfsPostOrder on the reversed graph.
    let mut discovered = vec![false; n];
    let mut finished = vec![false; n];
    let mut finish_order: Vec<u32> = Vec::with_capacity(n);
    let mut stack: Vec<u32> = Vec::new();
    for root in 0..n {
        if discovered[root] {
            continue;
        }
        stack.clear();
        stack.push(root as u32);
        while let Some(&x) = stack.last() {
            let x = x as usize;
            if !discovered[x] {
                discovered[x] = true;
                for &p in pred[in_ptr[x]..in_ptr[x + 1]].iter().rev() {
                    if !discovered[p as usize] {
                        stack.push(p);
                    }
                }
            } else {
                stack.pop();
                if !finished[x] {
                    finished[x] = true;
                    finish_order.push(x as u32);
                }
            }
        }
    }
    drop((pred, in_ptr, discovered, finished));
    // Second pass: the components, leaders in decreasing finishing time.
    let mut block_of = vec![usize::MAX; n];
    let mut ranges: Vec<Range<usize>> = Vec::new();
    for &leader in finish_order.iter().rev() {
        if block_of[leader as usize] != usize::MAX {
            continue;
        }
        let (b, start) = (ranges.len(), ranges.last().map_or(0, |r| r.end));
        block_of[leader as usize] = b;
        stack.push(leader);
        let mut size = 0;
        while let Some(x) = stack.pop() {
            size += 1;
            for &w in &adj[adj_ptr[x as usize]..adj_ptr[x as usize + 1]] {
                if block_of[w as usize] == usize::MAX {
                    block_of[w as usize] = b;
                    stack.push(w);
                }
            }
        }
        ranges.push(start..start + size);
    }
    (block_of, ranges)
}

#[cfg(test)]
mod tests {
    use super::kosaraju;
    use petgraph::graph::{DiGraph, NodeIndex};
    use rand::{Rng, SeedableRng};

    /// On random multigraphs (self-loops and repeated edges included), the components of
    /// petgraph's `kosaraju_scc` in its order, for the graph with the edges added source
    /// by source in the order of the compressed rows.
    #[test]
    fn components_are_petgraphs_in_its_order() {
        for seed in 0..300u64 {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let n = rng.random_range(1..40usize);
            let density = rng.random_range(0.0..3.0f64);
            let mut adj_ptr = vec![0usize];
            let mut adj: Vec<u32> = Vec::new();
            for _ in 0..n {
                let k = (density * rng.random::<f64>() * 2.0) as usize;
                for _ in 0..k {
                    adj.push(rng.random_range(0..n) as u32);
                }
                adj_ptr.push(adj.len());
            }
            let mut g: DiGraph<(), (), u32> = DiGraph::with_capacity(n, adj.len());
            (0..n).for_each(|_| {
                g.add_node(());
            });
            for i in 0..n {
                for &j in &adj[adj_ptr[i]..adj_ptr[i + 1]] {
                    g.add_edge(NodeIndex::new(i), NodeIndex::new(j as usize), ());
                }
            }
            let theirs: Vec<Vec<usize>> = petgraph::algo::kosaraju_scc(&g)
                .into_iter()
                .map(|c| {
                    let mut c: Vec<usize> = c.into_iter().map(|v| v.index()).collect();
                    c.sort_unstable();
                    c
                })
                .collect();
            let (block_of, ranges) = kosaraju(n, &adj_ptr, &adj);
            let mut ours: Vec<Vec<usize>> = vec![Vec::new(); ranges.len()];
            (0..n).for_each(|v| ours[block_of[v]].push(v));
            assert_eq!(ours, theirs, "seed {seed}");
            let sizes: Vec<usize> = ranges.iter().map(|r| r.len()).collect();
            let want: Vec<usize> = theirs.iter().map(|c| c.len()).collect();
            assert_eq!(sizes, want, "seed {seed}");
            assert!(ranges.windows(2).all(|w| w[0].end == w[1].start), "seed {seed}");
        }
    }
}
