//! Co-safe LTL for `ltl-irl`: a parser for Spot's syntax, the syntactic co-safety check,
//! the construction of the minimal complete DFA of a formula's good prefixes by
//! progression, and its export as HOA v1, DOT and JSON; and LTLf, the same formulas on
//! finite traces ([`Semantics::Finite`], [`Dfa::build_as`], `docs/ltlf.md`).
//!
//! ```
//! use ltl::{BuildOptions, Dfa};
//! let dfa = Dfa::build("(r | y) | ((!r U y) & (!y U g1) & (!y U g2))", &BuildOptions::default())?;
//! assert_eq!(dfa.n_states(), 7);
//! # Ok::<(), ltl::LtlError>(())
//! ```
//!
//! Pipeline: [`parse()`] (Spot syntax, byte spans in every [`LtlError`]) → simplification
//! and negation normal form over hash-consed subformulas → syntactic co-safety check →
//! Bacchus–Kabanza progression over canonical minimal-DNF states, symbolic over the
//! full alphabet (one decision diagram of distinct successors per state) → acceptance
//! made absorbing where unavoidable → Moore minimisation → [`Dfa`], exported with
//! [`Dfa::to_hoa`], [`Dfa::to_dot`], [`Dfa::to_json`] and [`Dfa::edges`], or streamed
//! ([`Dfa::write_to`], or [`Export::write_to`] after [`Dfa::prepare_export`] measured it
//! against a budget and kept its rows where they are small); guards come from the
//! diagrams, not from the letters.
//!
//! Architecture invariant: this crate knows nothing of probabilities, MDPs or numerics.

mod arena;
mod build;
mod compose;
mod dfa;
mod diagram;
mod error;
mod export;
mod finite;
mod formula;
mod guard;
mod minimise;
mod parse;
mod progress;

pub use dfa::{
    BuildOptions, Dfa, DfaState, Letter, STEPS_PER_STATE, STORE_BYTES_PER_STATE, Semantics,
};
pub use error::{ErrorKind, LtlError, MAX_ECHO};
pub use export::{DEFAULT_MAX_OUTPUT, Export, ExportFormat, ExportSize, GuardForm};
pub use formula::{Formula, operator_lookalikes};
pub use parse::{MAX_DEPTH, parse};
