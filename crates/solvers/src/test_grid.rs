//! Shared pieces of the unit tests' grid problems.

use mdp::{ActionId, Mdp, MdpBuilder, StateId};

/// An m×m grid MDP: in every cell but the last, four moves that reach the neighbour (off
/// the grid: stay) with probability 1 − `stay` and stay with `stay`; the last cell
/// terminal, the first initial.
pub(crate) fn grid_mdp(m: usize, stay: f64) -> Mdp {
    let mut b = MdpBuilder::new(vec!["u".into(), "r".into(), "d".into(), "l".into()]);
    for i in 0..m * m {
        b.add_state(&format!("s{i}"), &[]);
    }
    for i in 0..m * m - 1 {
        let (r, c) = (i / m, i % m);
        let moves = [
            if r > 0 { i - m } else { i },
            if c + 1 < m { i + 1 } else { i },
            if r + 1 < m { i + m } else { i },
            if c > 0 { i - 1 } else { i },
        ];
        for (a, &t) in moves.iter().enumerate() {
            let (s, t) = (StateId(i as u32), StateId(t as u32));
            let to = if t == s || stay == 0.0 {
                vec![(t, 1.0)]
            } else {
                vec![(t, 1.0 - stay), (s, stay)]
            };
            b.add_row(s, ActionId(a as u32), &to);
        }
    }
    b.set_terminal(StateId((m * m - 1) as u32));
    b.set_initial(StateId(0));
    b.build().unwrap()
}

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

/// Uniform numbers in [0, 1) from a seeded ChaCha8 generator: reproducible test data.
pub(crate) fn uniform(seed: u64) -> impl FnMut() -> f64 {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    move || rng.random::<f64>()
}
