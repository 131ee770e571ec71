//! Export of the Markov chain a policy induces on the product in Storm's explicit DRN
//! format ([`InducedChain::write_drn`], [`to_drn`] in memory), and of the product itself
//! as an MDP ([`write_product_drn`]). Both write to an `io::Write` as they go, one state
//! at a time: a caller streaming to a file holds no whole text in memory.
//!
//! ```text
//! // comment
//! @type: DTMC
//! @parameters
//!
//! @reward_models
//!
//! @nr_states
//! 3
//! @nr_choices
//! 3
//! @model
//! state 0 init
//! \taction 0
//! \t\t1 : 0.5
//! \t\t2 : 0.5
//! state 1 accept
//! \taction 0
//! \t\t1 : 1
//! ```
//!
//! Probabilities are written in the shortest form that reads back as the same number
//! ([`crate::Short`]): `0.25`, and `1e-30` rather than 29 zeros (Storm reads both).
//!
//! States are the product's own numbering. P_π(i, j) = Σ_a π(i, a) T̄(i, a, j) with
//! targets ascending (Storm's builder wants them sorted); a terminal state gets a
//! self-loop with probability 1, because a DTMC state needs a distribution. Labels: `init`
//! on the initial product states, `accept` on the accepting ones.

use crate::{MdpError, Product};
use std::io::{self, Write};

/// The uniform policy: π(s̄, a) = 1 / |A(s̄)| on every product row.
pub fn uniform_policy(product: &Product) -> Vec<f64> {
    let mdp = product.mdp();
    let mut pi = vec![0.0; mdp.n_rows()];
    for s in 0..mdp.n_states() {
        let rows = mdp.rows(s);
        let n = rows.len() as f64;
        for r in rows {
            pi[r] = 1.0 / n;
        }
    }
    pi
}

/// The Markov chain a policy induces on a product, its policy checked by
/// [`crate::Mdp::check_policy`]. Written as DRN by [`InducedChain::write_drn`].
pub struct InducedChain<'p> {
    product: &'p Product,
    policy: &'p [f64],
}

impl<'p> InducedChain<'p> {
    /// Checks `policy` (π per product row) on `product` ([`crate::Mdp::check_policy`]).
    pub fn new(product: &'p Product, policy: &'p [f64]) -> Result<Self, MdpError> {
        product.mdp().check_policy(policy)?;
        Ok(Self { product, policy })
    }

    /// Writes the chain's DRN text to `out` as it goes, one state at a time (the module
    /// documentation shows the layout).
    pub fn write_drn(&self, mut out: impl Write) -> io::Result<()> {
        let (product, policy) = (self.product, self.policy);
        let mdp = product.mdp();
        let n = mdp.n_states();
        let is_init = initial_flags(mdp);
        write_header(
            &mut out,
            "Markov chain induced by a policy on the product M x A_phi",
            "DTMC",
            (n, n),
        )?;
        let mut acc: Vec<(u32, f64)> = Vec::new();
        for s in 0..n {
            write_state(&mut out, s, is_init[s], product.is_accepting(s))?;
            out.write_all(b"\n\taction 0\n")?;
            let rows = mdp.rows(s);
            if rows.is_empty() {
                writeln!(out, "\t\t{s} : 1")?;
                continue;
            }
            acc.clear();
            for r in rows {
                let pi = policy[r];
                if pi == 0.0 {
                    continue;
                }
                let (cols, probs) = mdp.transitions(r);
                acc.extend(cols.iter().zip(probs).map(|(&c, &p)| (c, pi * p)));
            }
            acc.sort_by_key(|&(c, _)| c);
            let mut k = 0;
            while k < acc.len() {
                let (c, mut p) = acc[k];
                k += 1;
                while k < acc.len() && acc[k].0 == c {
                    p += acc[k].1;
                    k += 1;
                }
                writeln!(out, "\t\t{c} : {}", crate::Short(p))?;
            }
        }
        Ok(())
    }
}

/// The DRN text of the chain induced by `policy` (π per product row), in memory: an
/// [`InducedChain`] written to a string. Errors as [`InducedChain::new`].
pub fn to_drn(product: &Product, policy: &[f64]) -> Result<String, MdpError> {
    let chain = InducedChain::new(product, policy)?;
    let mut out = Vec::with_capacity(64 * product.n_states());
    chain.write_drn(&mut out).expect("writing to memory cannot fail");
    Ok(String::from_utf8(out).expect("the DRN text is made of UTF-8 strings"))
}

/// Writes the DRN text of the product itself as an MDP to `out` as it goes, so that Storm
/// can check `Pmax=? [F "accept"]` on it: every row kept as a choice named by its base
/// action, a self-loop choice `end` at each terminal state (a DRN state needs a choice),
/// labels `init` on the initial product states, `accept` on the accepting ones and
/// `terminal` on the terminal ones (read back with the task option `terminal:
/// "terminal"`).
pub fn write_product_drn(product: &Product, mut out: impl Write) -> io::Result<()> {
    let mdp = product.mdp();
    let n = mdp.n_states();
    let is_init = initial_flags(mdp);
    let n_choices: usize = (0..n).map(|s| mdp.rows(s).len().max(1)).sum();
    write_header(&mut out, "The product M x A_phi as an MDP", "MDP", (n, n_choices))?;
    let mut row: Vec<(u32, f64)> = Vec::new();
    for s in 0..n {
        write_state(&mut out, s, is_init[s], product.is_accepting(s))?;
        let rows = mdp.rows(s);
        if rows.is_empty() {
            write!(out, " terminal\n\taction end\n\t\t{s} : 1\n")?;
            continue;
        }
        out.write_all(b"\n")?;
        for r in rows {
            writeln!(out, "\taction {}", mdp.action_names()[mdp.row_action(r).idx()])?;
            let (cols, probs) = mdp.transitions(r);
            row.clear();
            row.extend(cols.iter().copied().zip(probs.iter().copied()));
            row.sort_by_key(|&(c, _)| c);
            for &(c, p) in &row {
                writeln!(out, "\t\t{c} : {}", crate::Short(p))?;
            }
        }
    }
    Ok(())
}

/// Per state, whether it is one of `mdp`'s initial states.
fn initial_flags(mdp: &crate::Mdp) -> Vec<bool> {
    let mut is_init = vec![false; mdp.n_states()];
    for s in mdp.initial() {
        is_init[s] = true;
    }
    is_init
}

/// The DRN header: a comment saying `what` was exported, the model `kind` (`DTMC` or
/// `MDP`), no parameters or reward models, and the state and choice counts.
fn write_header(
    out: &mut impl Write,
    what: &str,
    kind: &str,
    (n_states, n_choices): (usize, usize),
) -> io::Result<()> {
    writeln!(out, "// {what}, exported by ltl-irl")?;
    out.write_all(b"// states are product states in the product's own order\n")?;
    write!(out, "@type: {kind}\n@parameters\n\n@reward_models\n\n")?;
    write!(out, "@nr_states\n{n_states}\n@nr_choices\n{n_choices}\n@model\n")
}

/// The `state <id>` line of state `s` with its `init` and `accept` labels (no newline).
fn write_state(out: &mut impl Write, s: usize, init: bool, accepting: bool) -> io::Result<()> {
    write!(out, "state {s}")?;
    if init {
        out.write_all(b" init")?;
    }
    if accepting {
        out.write_all(b" accept")?;
    }
    Ok(())
}
