//! The presentation layer shared by the `ltl-irl` binary and `xtask`: drawings of tasks
//! and results as SVG strings. Pure functions only: nothing here reads or writes files,
//! which stays with the callers.

pub mod render;
