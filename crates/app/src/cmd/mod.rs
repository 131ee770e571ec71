//! One module per subcommand; each exposes `Args` (clap) and `run`.

pub mod dfa;
pub mod evaluate;
pub mod export_drn;
pub mod gen_grid;
pub mod product;

/// Marker for errors caused by bad input (exit code 2); anything else is a failed run (1).
#[derive(Debug)]
pub struct BadInput;

impl std::fmt::Display for BadInput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("bad input")
    }
}

impl std::error::Error for BadInput {}

/// Exit code for an error: 2 for bad input or usage, 1 for a failed run.
pub fn exit_code(err: &anyhow::Error) -> u8 {
    if err.chain().any(|e| e.is::<BadInput>()) { 2 } else { 1 }
}
