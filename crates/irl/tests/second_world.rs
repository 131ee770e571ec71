//! Issue 31's second world: the FrozenLake fixture against numbers read from gymnasium
//! (fixtures/frozenlake/generate.py prints them), the generated 20×20 sequence grid, the
//! shortest-path expert on the most likely transitions, and uniform starts of both
//! experts' demonstrations.

use irl::{Boltzmann, ShortestPath, evaluate_policy};
use mdp::{ActionId, Demonstrations, LoadedTask, Product, StateId};
use solvers::EvalOptions;
use solvers::reach::{Extremum, ReachOptions};
use std::path::{Path, PathBuf};

fn fixture(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures").join(rel)
}

fn load(rel: &str) -> LoadedTask {
    mdp::Task::load_with(&fixture(rel), Demonstrations::Skip).expect(rel)
}

/// A task from its text, resolved against the fixtures folder (inline grids only).
fn parse(text: &str) -> LoadedTask {
    let path = fixture("inline.ron");
    mdp::Task::parse(text, &path)
        .and_then(|t| t.resolve(&path, &fixture(""), text, Demonstrations::Skip))
        .expect("the inline task")
}

fn product(task: &LoadedTask) -> Product {
    task.product(&ltl::BuildOptions::default()).unwrap()
}

fn actions(task: &LoadedTask, names: &[&str]) -> Vec<ActionId> {
    names.iter().map(|n| task.mdp.action_by_name(n).expect(n)).collect()
}

/// min and mean over S̄_I of ȳ under `pi`, and of P_max.
fn judge(product: &Product, pi: &[f64]) -> ((f64, f64), (f64, f64)) {
    let e = evaluate_policy(product, pi, &EvalOptions::default()).unwrap();
    let best =
        irl::evaluate::reachability(product, Extremum::Max, &ReachOptions::default()).unwrap();
    let over = irl::OverInitial::of(&best.value, &e.initial);
    ((e.over_initial.min, e.over_initial.mean), (over.min, over.mean))
}

// gymnasium 1.4.0's FrozenLake-v1 8×8 slippery, `env.unwrapped.P[s][a]` with the outcomes
// into the same cell added up (generate.py's output): (s, action, [(s', p)]).
/// One row of gymnasium's P: the state, the action's name, and (s', p) per target.
type GymRow = (u32, &'static str, &'static [(u32, f64)]);

const GYM_ROWS: [GymRow; 5] = [
    (0, "left", &[(0, 0.6666666666666667), (8, 0.33333333333333337)]),
    (0, "down", &[(0, 0.33333333333333337), (1, 0.33333333333333337), (8, 0.3333333333333333)]),
    (9, "right", &[(1, 0.33333333333333337), (10, 0.3333333333333333), (17, 0.33333333333333337)]),
    (18, "down", &[(17, 0.33333333333333337), (19, 0.33333333333333337), (26, 0.3333333333333333)]),
    (
        62,
        "right",
        &[(54, 0.33333333333333337), (62, 0.33333333333333337), (63, 0.3333333333333333)],
    ),
];

#[test]
fn frozenlake_fixture_has_gymnasiums_sizes_and_transitions() {
    let task = load("frozenlake/task.ron");
    let m = &task.mdp;
    assert_eq!((m.n_states(), m.n_actions()), (64, 4));
    assert_eq!(m.action_names(), ["left", "down", "right", "up"]);
    let count = |l: &str| (0..64).filter(|&s| m.has_label(s, l)).count();
    // gymnasium's map: 1 start, 52 frozen, 10 holes, 1 goal.
    assert_eq!((count("s"), count("f"), count("h"), count("g")), (1, 52, 10, 1));
    let terminal: Vec<usize> = (0..64).filter(|&s| m.is_terminal(s)).collect();
    assert_eq!(terminal, [19, 29, 35, 41, 42, 46, 49, 52, 54, 59, 63]);
    // S_I: gymnasium's start cell; 4 rows at each frozen cell.
    assert_eq!(task.initial, [StateId(0)]);
    assert_eq!(m.n_rows(), 53 * 4);
    assert_eq!(m.state_name(10), "row=1,col=2");
    for (s, a, want) in GYM_ROWS {
        let row = m.row_of(s as usize, task.mdp.action_by_name(a).unwrap()).unwrap();
        let (t, p) = m.transitions(row);
        let got: Vec<(u32, f64)> = t.iter().copied().zip(p.iter().copied()).collect();
        assert_eq!(got.len(), want.len(), "P[{s}][{a}]");
        for ((t1, p1), (t2, p2)) in got.iter().zip(want) {
            assert_eq!(t1, t2, "P[{s}][{a}]");
            assert!((p1 - p2).abs() < 1e-15, "P[{s}][{a}][{t1}] = {p1}, gymnasium {p2}");
        }
    }
    // `!h U g`: the DFA has an initial, an accepting and a trap state.
    let p = product(&task);
    assert_eq!(p.dfa().n_states(), 3);
    assert!(p.n_states() <= 3 * 64);
}

/// A 3×3 deterministic grid, red in the middle, goal in the lower-right corner.
const TINY: &str = r#"(
    name: "tiny",
    model: Grid(rows: ["...", ".R.", "..G"], legend: {'.': ["w"], 'R': ["r"], 'G': ["g"]},
                terminal: ["g"], slip: 0.0),
    initial: "!r & !g",
    formula: "!r U g",
)"#;

#[test]
fn shortest_path_policy_on_a_tiny_grid_is_the_obvious_one() {
    let task = parse(TINY);
    let p = product(&task);
    let m = p.mdp();
    let cell = |r: u32, c: u32| p.initial_of(StateId(r * 3 + c)).unwrap();
    let plan = irl::shortest_path::Plan::of(&p);
    // Distances: the goal 0, its neighbours 1, …, the far corner 4.
    for ((r, c), d) in [((0, 0), 4), ((0, 1), 3), ((1, 0), 3), ((0, 2), 2), ((2, 1), 1)] {
        assert_eq!(plan.distance[cell(r, c)], Some(d), "d at ({r}, {c})");
    }
    // (cell, preference, the action chosen): ties at the corner go by the preference;
    // beside red the single shortest move is taken whatever the preference.
    let cases: [((u32, u32), [&str; 4], &str); 6] = [
        ((0, 0), ["right", "down", "left", "up"], "right"),
        ((0, 0), ["down", "right", "left", "up"], "down"),
        ((0, 0), ["up", "left", "down", "right"], "down"),
        ((1, 0), ["right", "up", "left", "down"], "down"),
        ((0, 1), ["down", "left", "up", "right"], "right"),
        ((2, 0), ["up", "left", "down", "right"], "right"),
    ];
    for ((r, c), pref, want) in cases {
        let pi = ShortestPath::default().policy(&p, &actions(&task, &pref)).unwrap();
        let i = cell(r, c);
        let chosen: Vec<&str> = m
            .rows(i)
            .filter(|&row| pi[row] == 1.0)
            .map(|row| m.action_names()[m.row_action(row).idx()].as_str())
            .collect();
        assert_eq!(chosen, [want], "at ({r}, {c}) with {pref:?}");
    }
    // Deterministic moves: every start satisfies φ surely, as P_max says.
    let pi = ShortestPath::default().policy(&p, &actions(&task, &["up", "down", "left", "right"]));
    let ((min, mean), (pmax_min, _)) = judge(&p, &pi.unwrap());
    assert_eq!((min, mean, pmax_min), (1.0, 1.0, 1.0));
    // A preference that is not an order of the actions is an error.
    let bad = ShortestPath::default().policy(&p, &actions(&task, &["up", "up", "left", "right"]));
    assert!(bad.unwrap_err().to_string().contains("not an order"));
}

#[test]
fn shortest_path_demonstrations_are_shortest_valid_seeded_and_nested() {
    let task = parse(TINY);
    let p = product(&task);
    let plan = irl::shortest_path::Plan::of(&p);
    let e = ShortestPath::default();
    let draws = e.draws(&task, 12, 7).unwrap();
    // Deterministic moves: nothing is rejected.
    assert_eq!((draws.kept(), draws.drawn, draws.acceptance_rate()), (12, 12, 1.0));
    let lifted = p.lift(&draws.demonstrations).unwrap();
    for (k, (d, h)) in draws.demonstrations.iter().zip(&lifted).enumerate() {
        assert_eq!(d.name, format!("sp7-{}", k + 1));
        d.validate(&task.mdp).unwrap();
        assert!(task.initial.contains(&d.states[0]));
        assert!(p.is_accepting(*h.states.last().unwrap()), "{} satisfies φ", d.name);
        assert!(d.states.iter().all(|s| !task.mdp.has_label(s.idx(), "r")));
        assert_eq!(Some(d.actions.len()), plan.distance[h.states[0]], "{} is shortest", d.name);
    }
    assert_eq!(e.demonstrations(&task, 5, 7).unwrap(), draws.demonstrations[..5].to_vec());
    assert_ne!(e.demonstrations(&task, 12, 8).unwrap(), draws.demonstrations);
}

#[test]
fn shortest_path_expert_on_frozenlake_is_safe_by_holes_and_below_p_max() {
    let task = load("frozenlake/task.ron");
    let p = product(&task);
    let m = p.mdp();
    let e = ShortestPath::default();
    // Cell 18 (row 2, col 2) has the hole 19 to its right: of gymnasium's slippery moves
    // only `left` (to 17, or 10 and 26 sideways) cannot enter it, so that is the move
    // whatever the preference; cell 0's best is `down` or `right`, both toward the goal.
    let orders = [["left", "down", "right", "up"], ["up", "right", "down", "left"]];
    let mut y = Vec::new();
    for pref in orders {
        let pi = e.policy(&p, &actions(&task, &pref)).unwrap();
        let at18 = p.initial_of(StateId(18)).unwrap();
        let left = m.row_of(at18, task.mdp.action_by_name("left").unwrap()).unwrap();
        assert_eq!(pi[left], 1.0, "{pref:?}");
        y.push(judge(&p, &pi));
    }
    let ((min, mean), (pmax_min, pmax_mean)) = y[0];
    eprintln!(
        "frozenlake: shortest-path ȳ min {min} mean {mean}; P_max min {pmax_min} mean {pmax_mean}; other order {:?}",
        y[1].0
    );
    // The uniform policy, for scale: the expert walks to the goal at least five times as
    // often.
    let uniform: Vec<f64> =
        (0..m.n_rows()).map(|r| 1.0 / m.rows(m.row_state(r)).len() as f64).collect();
    let ((_, uniform_mean), _) = judge(&p, &uniform);
    eprintln!("frozenlake: uniform ȳ mean {uniform_mean}");
    for ((min, mean), _) in &y {
        assert!(*mean < pmax_mean - 1e-3, "ȳ mean {mean} against P_max mean {pmax_mean}");
        assert!(*min <= pmax_min + 1e-9, "ȳ min {min} against P_max min {pmax_min}");
        assert!(*mean > 5.0 * uniform_mean, "ȳ mean {mean} against uniform {uniform_mean}");
    }
    let draws = e.draws(&task, 20, 1).unwrap();
    assert_eq!(draws.kept(), 20);
    // From the start its ȳ is 0.09 to 0.69 by preference: 20 of 138 draws kept (seed 1).
    assert!(draws.drawn >= 20 && draws.acceptance_rate() > 0.1, "{}", draws.acceptance_rate());
    for d in &draws.demonstrations {
        d.validate(&task.mdp).unwrap();
        assert_eq!(d.states.last(), Some(&StateId(63)), "{} ends at the goal", d.name);
    }
}

#[test]
fn grid20_is_the_generators_map_with_a_modest_product_and_a_high_p_max() {
    let map = std::fs::read_to_string(fixture("grid20/map.txt")).unwrap();
    let generator =
        mdp::sequence_grid::SequenceGridGen { n: 20, n_goals: 3, red_fraction: 0.1, seed: 31 };
    assert_eq!(
        map,
        generator.generate().unwrap().rows.join("\n") + "\n",
        "run `cargo xtask gen-sequence-grid`"
    );
    let task = load("grid20/task.ron");
    assert_eq!(task.mdp.n_states(), 400);
    assert_eq!(task.formula, mdp::sequence_grid::sequence_formula(3));
    let p = product(&task);
    assert!(p.n_states() < 3000, "{} product states", p.n_states());
    let pi = ShortestPath::default().policy(&p, &actions(&task, &["up", "right", "down", "left"]));
    let ((min, mean), (pmax_min, pmax_mean)) = judge(&p, &pi.unwrap());
    eprintln!(
        "grid20: {} product states; shortest-path ȳ min {min} mean {mean}; P_max min {pmax_min} mean {pmax_mean}",
        p.n_states()
    );
    assert!(pmax_min > 0.9, "P_max min {pmax_min}");
    assert!(mean <= pmax_mean + 1e-9 && mean > 0.5, "ȳ mean {mean}");
}

/// The count of kept starts in each initial cell against uniform: Pearson's χ² over S_I
/// (|S_I| − 1 degrees of freedom) must stay under its mean plus five standard deviations.
fn assert_uniform_starts(task: &LoadedTask, demos: &[mdp::Trajectory]) -> f64 {
    let k = task.initial.len() as f64;
    let n = demos.len() as f64;
    let expected = n / k;
    let chi2: f64 = task
        .initial
        .iter()
        .map(|s| {
            let o = demos.iter().filter(|d| d.states[0] == *s).count() as f64;
            (o - expected).powi(2) / expected
        })
        .sum();
    let dof = k - 1.0;
    assert!(chi2 < dof + 5.0 * (2.0 * dof).sqrt(), "χ² = {chi2} over {dof} degrees of freedom");
    chi2
}

#[test]
fn boltzmann_starts_are_uniform_over_s_i_and_its_acceptance_rate_is_reported() {
    let task = load("paper/task.ron");
    let e = Boltzmann::default();
    let draws = e.draws(&task, 430, 11).unwrap();
    assert_eq!(draws.kept(), 430);
    // The default horizon (200 steps) keeps more than half of the draws.
    let rate = draws.acceptance_rate();
    eprintln!("paper: Boltzmann acceptance rate {rate} ({} of {})", draws.kept(), draws.drawn);
    assert!(rate > 0.5 && rate < 1.0, "acceptance rate {rate}");
    assert_uniform_starts(&task, &draws.demonstrations);
    // The issue's count: rows 1–4 × columns 1–6 (non-red cells), 3 of 320 before.
    let region = |s: StateId| {
        let (r, c) = (s.idx() / 10 + 1, s.idx() % 10 + 1);
        r <= 4 && c <= 6
    };
    let p = task.initial.iter().filter(|s| region(**s)).count() as f64 / task.initial.len() as f64;
    let got = draws.demonstrations.iter().filter(|d| region(d.states[0])).count() as f64;
    let (mu, sd) = (430.0 * p, (430.0 * p * (1.0 - p)).sqrt());
    assert!((got - mu).abs() < 4.0 * sd, "{got} starts in the region, {mu} expected");
}

#[test]
fn shortest_path_starts_are_uniform_over_s_i_on_grid20() {
    let task = load("grid20/task.ron");
    let draws = ShortestPath::default().draws(&task, 5 * task.initial.len(), 2).unwrap();
    assert_uniform_starts(&task, &draws.demonstrations);
}
