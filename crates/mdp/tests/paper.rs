//! The paper's task (`fixtures/paper`): initial states, product size, the committed
//! demonstrations and their image in the product.

use mdp::{LoadedTask, Product, StateId, Task};
use std::path::PathBuf;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/paper").join(name)
}

fn paper() -> LoadedTask {
    match Task::load(fixture("task.ron")) {
        Ok(t) => t,
        Err(e) => panic!("{e}"),
    }
}

fn product(task: &LoadedTask) -> Product {
    task.product(&ltl::BuildOptions::default()).expect("product")
}

#[test]
fn paper_task_has_86_initial_states_and_the_map_of_the_notes() {
    let task = paper();
    assert_eq!(task.mdp.n_states(), 100);
    assert_eq!(task.initial.len(), 86);
    assert_eq!(task.mdp.n_initial(), 86);
    let grid = task.grid.as_ref().expect("grid");
    assert_eq!(grid.cell(2, 1), Some('B'));
    assert_eq!(grid.cell(10, 5), Some('1'));
    assert_eq!(grid.cell(8, 9), Some('2'));
    assert_eq!(grid.cell(1, 2), Some('Y'));
    // Yellow is terminal: no rows; every other cell has the four moves.
    let y = grid.state_idx(1, 2);
    assert!(task.mdp.is_terminal(y));
    assert_eq!(task.mdp.n_rows(), 99 * 4);
    assert_eq!(task.mdp.state_name(grid.state_idx(10, 5)), "r10c5");
    assert_eq!(task.demonstrations.len(), 4);
}

#[test]
fn paper_product_size() {
    let task = paper();
    let p = product(&task);
    let dfa = p.dfa();
    let mut per_q = vec![0usize; dfa.n_states()];
    for i in 0..p.n_states() {
        per_q[p.origin(i).1.idx()] += 1;
    }
    // The numbers reported in the issue thread; a change here changes every export.
    assert_eq!(dfa.n_states(), 7, "per q {per_q:?}");
    // 441 states: q_I itself is never a product state (the first label is read), 84 cells
    // before any green (86 − the two greens), 85 after one green, 86 after both, the
    // accepting (yellow, true), and the trap on all 100 cells. Terminal: (yellow, true)
    // and (yellow, trap); the other 439 have 4 deterministic rows.
    assert_eq!(per_q, [0, 84, 85, 85, 1, 100, 86]);
    assert!(dfa.is_accepting(ltl::DfaState(4)) && dfa.is_trap(ltl::DfaState(5)));
    assert_eq!((p.n_states(), p.mdp().n_rows(), p.mdp().n_transitions()), (441, 1756, 1756));
    assert_eq!(p.mdp().n_initial(), 86);
    // Initial product states come first, in the order of S_I.
    for (k, s) in task.mdp.initial().enumerate() {
        assert_eq!(p.initial_of(StateId(s as u32)), Some(k));
    }
    // Reach(S̄_F): everything but the trap's 100 states.
    assert_eq!(p.reach().iter().filter(|&&r| r).count(), 341);
    for i in 0..p.n_states() {
        assert_eq!(p.can_reach_accepting(i), !p.dfa().is_trap(p.origin(i).1));
    }
}

#[test]
fn committed_demos_are_what_the_expert_generates() {
    let task = Task::load_with(&fixture("task.ron"), mdp::Demonstrations::Skip).expect("task");
    let text = mdp::expert::paper_demos_ron(&task).expect("expert");
    let committed = std::fs::read_to_string(fixture("demos.ron")).expect("demos.ron");
    assert_eq!(text, committed, "run `cargo xtask gen-demos` and commit");
}

#[test]
fn demos_visit_both_orders_avoid_red_and_the_corner_and_end_accepting() {
    let task = paper();
    let grid = task.grid.as_ref().expect("grid");
    let p = product(&task);
    let lifted = p.lift(&task.demonstrations).expect("lift");
    let mut orders = Vec::new();
    for (d, h) in task.demonstrations.iter().zip(&lifted) {
        assert_eq!(d.states[0].idx(), grid.state_idx(2, 1), "{} starts at blue", d.name);
        let last = *d.states.last().expect("nonempty");
        assert!(task.mdp.has_label(last.idx(), "y"), "{} ends at yellow", d.name);
        for s in &d.states {
            let (r, c) = grid.row_col(s.idx());
            assert!(!task.mdp.has_label(s.idx(), "r"), "{} enters red", d.name);
            assert!(!(r <= 3 && c >= 8), "{} enters the corner", d.name);
        }
        let g1 = d.states.iter().position(|s| task.mdp.has_label(s.idx(), "g1"));
        let g2 = d.states.iter().position(|s| task.mdp.has_label(s.idx(), "g2"));
        orders.push(g1 < g2);
        // h(τ): one row per action, ends in an accepting product state.
        assert_eq!(h.rows.len(), d.actions.len());
        assert_eq!(h.states.len(), d.states.len());
        assert!(p.is_accepting(*h.states.last().expect("nonempty")));
        for (&i, &s) in h.states.iter().zip(&d.states) {
            assert_eq!(p.origin(i).0, s);
        }
    }
    assert!(orders.contains(&true) && orders.contains(&false));
}

#[test]
fn literal_and_no_safe_variants_load() {
    for name in ["task-literal.ron", "task-no-safe.ron"] {
        let task = Task::load(fixture(name)).expect(name);
        assert_eq!(task.initial.len(), 86);
        let p = product(&task);
        assert!(p.n_states() >= 86);
        assert!(p.lift(&task.demonstrations).is_ok());
    }
}

/// Length of a shortest path between two cells of the grid avoiding `blocked` (BFS on
/// the 4-neighbourhood: an independent check of the expert's legs).
fn bfs(grid: &mdp::Grid, from: usize, to: usize, blocked: &dyn Fn(usize) -> bool) -> usize {
    let mut dist = vec![usize::MAX; grid.n_states()];
    dist[from] = 0;
    let mut queue = std::collections::VecDeque::from([from]);
    while let Some(u) = queue.pop_front() {
        let (r, c) = grid.row_col(u);
        let mut next = Vec::new();
        if r > 1 {
            next.push(grid.state_idx(r - 1, c));
        }
        if r < grid.n_rows() {
            next.push(grid.state_idx(r + 1, c));
        }
        if c > 1 {
            next.push(grid.state_idx(r, c - 1));
        }
        if c < grid.n_cols() {
            next.push(grid.state_idx(r, c + 1));
        }
        for v in next {
            if dist[v] == usize::MAX && (v == to || !blocked(v)) {
                dist[v] = dist[u] + 1;
                queue.push_back(v);
            }
        }
    }
    dist[to]
}

#[test]
fn randomised_expert_draws_shortest_paths_in_both_orders_from_varied_starts_reproducibly() {
    let task = Task::load_with(&fixture("task.ron"), mdp::Demonstrations::Skip).expect("task");
    let grid = task.grid.as_ref().expect("grid");
    let expert = mdp::expert::Expert::paper();
    let demos = expert.randomised(&task, 16, 7).expect("expert");
    assert_eq!(demos.len(), 16);
    let p = product(&task);
    let lifted = p.lift(&demos).expect("lift");
    let cell = |l: &str| (0..100).find(|&s| task.mdp.has_label(s, l)).expect(l);
    let (blue, g1, g2, yellow) = (cell("b"), cell("g1"), cell("g2"), cell("y"));
    let (mut from_blue, mut g1_first, mut firsts) = (0, 0, std::collections::BTreeSet::new());
    for (d, h) in demos.iter().zip(&lifted) {
        assert!(p.is_accepting(*h.states.last().expect("nonempty")), "{} satisfies φ", d.name);
        let start = d.states[0].idx();
        from_blue += usize::from(start == blue);
        assert!(task.initial.contains(&d.states[0]), "{} starts in S_I", d.name);
        firsts.insert(d.actions[0]);
        let red = |s: usize| task.mdp.has_label(s, "r");
        let corner = |s: usize| {
            let (r, c) = grid.row_col(s);
            r <= 3 && c >= 8
        };
        assert!(d.states.iter().all(|s| !red(s.idx()) && !corner(s.idx())), "{}", d.name);
        let at = |x: usize| d.states.iter().position(|s| s.idx() == x).expect("visits");
        let (first, second) = if at(g1) < at(g2) { (g1, g2) } else { (g2, g1) };
        g1_first += usize::from(first == g1);
        // Leg by leg a shortest path: the length is the sum of the BFS distances.
        let avoid = |extra: Vec<usize>| move |s: usize| red(s) || corner(s) || extra.contains(&s);
        let legs = bfs(grid, start, first, &avoid(vec![second, yellow]))
            + bfs(grid, first, second, &avoid(vec![yellow]))
            + bfs(grid, second, yellow, &avoid(vec![]));
        assert_eq!(d.actions.len(), legs, "{} is a shortest path leg by leg", d.name);
    }
    assert!((3..=13).contains(&from_blue), "about half start at blue: {from_blue}");
    assert!((3..=13).contains(&g1_first), "both orders: {g1_first}");
    assert!(firsts.len() >= 2, "the tie-break varies: {firsts:?}");
    // Seeded: the same seed gives the same draws, its first 4 are the set of size 4.
    assert_eq!(expert.randomised(&task, 16, 7).expect("again"), demos);
    assert_eq!(expert.randomised(&task, 4, 7).expect("prefix"), demos[..4].to_vec());
    assert_ne!(expert.randomised(&task, 16, 8).expect("other seed"), demos);
}
