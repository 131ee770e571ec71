//! The MEC quotient of `reach`: the maximal end components of the undecided states,
//! each collapsed into one node whose rows are its states' rows that leave it (Baier &
//! Katoen, Alg. 47), so that the iteration on the quotient has one fixed point.

use super::{NONE, Preds, Quotient};
use mdp::Mdp;

impl Quotient {
    /// Every state its own node, with all its rows.
    pub(super) fn identity(mdp: &Mdp, _maybe: &[bool]) -> Quotient {
        let n = mdp.n_states();
        let node_ptr = mdp.state_row_ptr().to_vec();
        Quotient {
            node_of: (0..n as u32).collect(),
            n_nodes: n,
            node_ptr,
            node_rows: (0..mdp.n_rows() as u32).collect(),
            mec_of_node: vec![NONE; n],
            mec_ptr: vec![0],
            mec_states: Vec::new(),
            internal: vec![false; mdp.n_rows()],
            n_mecs: 0,
            n_mec_states: 0,
        }
    }

    /// Collapse the maximal end components inside `region` (Baier–Katoen Alg. 47: strongly
    /// connected components of the graph of the rows that stay in the region, removing
    /// rows that leave their component, until nothing changes).
    pub(super) fn collapse_mecs(mdp: &Mdp, preds: &Preds, region: &[bool]) -> Quotient {
        let (alive, comp, allowed) = Self::end_components(mdp, preds, region);
        Self::by_end_components(mdp, &alive, comp, allowed)
    }

    /// The maximal end components inside `region`: which states are in one (`alive`),
    /// the component of each (`comp`, meaningful where alive) and the rows that stay
    /// inside their component (`allowed`).
    pub(super) fn end_components(
        mdp: &Mdp,
        preds: &Preds,
        region: &[bool],
    ) -> (Vec<bool>, Vec<u32>, Vec<bool>) {
        let n = mdp.n_states();
        let mut alive = region.to_vec();
        let mut allowed: Vec<bool> = (0..mdp.n_rows())
            .map(|r| {
                alive[mdp.row_state(r)] && mdp.transitions(r).0.iter().all(|&t| region[t as usize])
            })
            .collect();
        let mut n_allowed: Vec<usize> =
            (0..n).map(|s| mdp.rows(s).filter(|&r| allowed[r]).count()).collect();
        let mut comp = vec![NONE; n];
        let mut dead: Vec<usize> = Vec::new();
        for s in 0..n {
            if alive[s] && n_allowed[s] == 0 {
                alive[s] = false;
                dead.push(s);
            }
        }
        loop {
            // A state without allowed rows leaves the candidates, and with it every row
            // that can enter it (a worklist, so a cascade costs one pass, not one round).
            while let Some(t) = dead.pop() {
                for &r in &preds.rows[preds.ptr[t]..preds.ptr[t + 1]] {
                    let r = r as usize;
                    if allowed[r] {
                        allowed[r] = false;
                        let s = mdp.row_state(r);
                        n_allowed[s] -= 1;
                        if n_allowed[s] == 0 && alive[s] {
                            alive[s] = false;
                            dead.push(s);
                        }
                    }
                }
            }
            let (comp_now, states_of_id) = Self::components(mdp, &alive, &allowed);
            comp = comp_now;
            // Rows that leave their component go; then the cascade above, and again.
            let mut changed = false;
            for &s in &states_of_id {
                for r in mdp.rows(s) {
                    if allowed[r]
                        && !mdp.transitions(r).0.iter().all(|&t| comp[t as usize] == comp[s])
                    {
                        allowed[r] = false;
                        n_allowed[s] -= 1;
                        changed = true;
                    }
                }
                if n_allowed[s] == 0 && alive[s] {
                    alive[s] = false;
                    dead.push(s);
                }
            }
            if !changed {
                break;
            }
        }
        (alive, comp, allowed)
    }

    /// The strongly connected components of the alive states over the allowed rows: the
    /// component of each alive state, and the alive states in order.
    pub(super) fn components(
        mdp: &Mdp,
        alive: &[bool],
        allowed: &[bool],
    ) -> (Vec<u32>, Vec<usize>) {
        let n = mdp.n_states();
        let mut comp = vec![NONE; n];
        // SCCs of the alive states over the allowed rows.
        let mut ids = vec![NONE; n];
        let mut states_of_id = Vec::new();
        for s in 0..n {
            if alive[s] {
                ids[s] = states_of_id.len() as u32;
                states_of_id.push(s);
            }
        }
        // Every allowed transition between alive states, repeats and self-loops
        // included, in the order petgraph's graph had them (its components' order).
        let mut adj_ptr = Vec::with_capacity(states_of_id.len() + 1);
        adj_ptr.push(0usize);
        let mut adj: Vec<u32> = Vec::new();
        for &s in &states_of_id {
            for r in mdp.rows(s) {
                if !allowed[r] {
                    continue;
                }
                for &t in mdp.transitions(r).0 {
                    let j = ids[t as usize];
                    if j != NONE {
                        adj.push(j);
                    }
                }
            }
            adj_ptr.push(adj.len());
        }
        let (block_of, _) = crate::scc::kosaraju(states_of_id.len(), &adj_ptr, &adj);
        for (id, &s) in states_of_id.iter().enumerate() {
            comp[s] = block_of[id] as u32;
        }
        (comp, states_of_id)
    }

    /// The quotient of the MDP by the end components (`alive`, `comp`, `allowed` of
    /// [`Quotient::end_components`]): one node per component, the other states their own.
    pub(super) fn by_end_components(
        mdp: &Mdp,
        alive: &[bool],
        mut comp: Vec<u32>,
        allowed: Vec<bool>,
    ) -> Quotient {
        let n = mdp.n_states();
        for s in 0..n {
            if !alive[s] {
                comp[s] = NONE;
            }
        }
        // Every component of alive states is a MEC: one node each; other states their own.
        let mut node_of = vec![NONE; n];
        let mut mec_node: std::collections::HashMap<u32, u32> = std::collections::HashMap::new();
        let mut n_nodes = 0u32;
        let mut mec_members: Vec<Vec<u32>> = Vec::new();
        let mut mec_of_node = Vec::new();
        for s in 0..n {
            if alive[s] {
                let k = *mec_node.entry(comp[s]).or_insert_with(|| {
                    mec_members.push(Vec::new());
                    mec_of_node.push((mec_members.len() - 1) as u32);
                    n_nodes += 1;
                    n_nodes - 1
                });
                node_of[s] = k;
                mec_members[mec_of_node[k as usize] as usize].push(s as u32);
            } else {
                node_of[s] = n_nodes;
                mec_of_node.push(NONE);
                n_nodes += 1;
            }
        }
        let n_nodes = n_nodes as usize;
        // Rows of each node: all rows of a plain state, the leaving rows of a MEC.
        let mut count = vec![0usize; n_nodes + 1];
        for r in 0..mdp.n_rows() {
            if !allowed[r] {
                count[node_of[mdp.row_state(r)] as usize + 1] += 1;
            }
        }
        for k in 0..n_nodes {
            count[k + 1] += count[k];
        }
        let node_ptr = count.clone();
        let mut node_rows = vec![0u32; node_ptr[n_nodes]];
        for r in 0..mdp.n_rows() {
            if !allowed[r] {
                let k = node_of[mdp.row_state(r)] as usize;
                node_rows[count[k]] = r as u32;
                count[k] += 1;
            }
        }
        let mut mec_ptr = vec![0usize];
        let mut mec_states = Vec::new();
        for m in &mec_members {
            mec_states.extend_from_slice(m);
            mec_ptr.push(mec_states.len());
        }
        Quotient {
            node_of,
            n_nodes,
            node_ptr,
            node_rows,
            mec_of_node,
            n_mecs: mec_members.len(),
            n_mec_states: mec_states.len(),
            mec_ptr,
            mec_states,
            internal: allowed,
        }
    }
}
