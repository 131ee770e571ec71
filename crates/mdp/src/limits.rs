//! The limits on what a user can ask for, checked before the memory is spent: the
//! number of states of a model (a grid's cells, a generated grid, the state count an
//! imported model declares) and the size of an input file ([`crate::input`]).

/// Most states of a model: 2^20 = 1,048,576 (a 1024×1024 grid).
pub const MAX_STATES: usize = 1 << 20;

/// Peak memory per state of a grid task, measured (1.45 GB for the 10^6 cells of
/// `target/debug/ltl-irl gen-grid --size 1000`, with `/usr/bin/time -v`; 0.10 GB at
/// `--size 250`, 0.40 GB at 500): the estimate a refusal
/// quotes.
pub const BYTES_PER_STATE: u128 = 1_500;

/// `bytes` in a short human form (`1.5 GB`, `37.5 GB`, `2.1 TB`).
pub fn human_bytes(bytes: u128) -> String {
    let units = ["B", "kB", "MB", "GB", "TB", "PB", "EB"];
    let mut value = bytes as f64;
    let mut unit = 0;
    while value >= 1000.0 && unit + 1 < units.len() {
        value /= 1000.0;
        unit += 1;
    }
    if unit == 0 { format!("{bytes} B") } else { format!("{value:.1} {}", units[unit]) }
}

/// Checks that a model of `n` states is within [`MAX_STATES`]; the error (for the caller
/// to place: a file and line, a flag) states the limit and the memory `n` states would
/// take.
pub fn check_states(n: u128) -> Result<(), String> {
    if n <= MAX_STATES as u128 {
        return Ok(());
    }
    Err(format!(
        "{n} states, over the limit of {MAX_STATES} states: they would take about {} of \
         memory (about {} a state)",
        human_bytes(n.saturating_mul(BYTES_PER_STATE)),
        human_bytes(BYTES_PER_STATE),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_limit_passes_and_one_more_state_is_refused_with_its_memory() {
        assert!(check_states(MAX_STATES as u128).is_ok());
        let e = check_states(25_000_000).unwrap_err();
        assert!(e.starts_with("25000000 states, over the limit of 1048576 states"), "{e}");
        assert!(e.contains("about 37.5 GB of memory"), "{e}");
        assert!(check_states(u128::MAX).unwrap_err().contains("of memory"));
        assert_eq!(human_bytes(999), "999 B");
        assert_eq!(human_bytes(1_500), "1.5 kB");
    }
}
