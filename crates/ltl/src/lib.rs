//! Co-safe LTL for `ltl-irl`: a parser for Spot's syntax, the syntactic co-safety check,
//! the construction of the minimal complete DFA of a formula's good prefixes by
//! progression, and its export as HOA v1, DOT and JSON.
//!
//! Architecture invariant: this crate knows nothing of probabilities, MDPs or numerics.

mod dfa;

pub use dfa::{Dfa, DfaState, Letter};
