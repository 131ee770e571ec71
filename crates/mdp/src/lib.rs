//! Sparse labelled MDPs for `ltl-irl`: the checked builder, grid worlds, general MDPs read
//! from RON, the product M × A_φ with a DFA, demonstrations and their image h(τ) in the
//! product, and task files.
//!
//! Architecture invariants: no dense |S|×|A|×|S| array anywhere (memory grows with the
//! number of transitions); this crate does not depend on faer and does no numerics beyond
//! checking that rows are distributions.

mod model;

pub use model::{ActionId, Mdp, StateId};
