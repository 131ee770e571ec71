//! Shared pieces of the unit tests' grid problems.

/// The 5-point neighbourhood of cell `g` on an m×m grid, itself first.
pub(crate) fn neighbours(m: usize, g: usize) -> Vec<usize> {
    let (r, c) = (g / m, g % m);
    let mut nb = vec![g];
    if r > 0 {
        nb.push(g - m);
    }
    if r + 1 < m {
        nb.push(g + m);
    }
    if c > 0 {
        nb.push(g - 1);
    }
    if c + 1 < m {
        nb.push(g + 1);
    }
    nb
}

/// A linear congruential generator of uniform numbers in [0, 1) (Knuth's MMIX constants):
/// reproducible test data without a dependency.
pub(crate) fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((state >> 11) as f64) / ((1u64 << 53) as f64)
    }
}
