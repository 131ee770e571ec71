//! `ltl-irl dfa F --semantics ltlf --format json` against MONA (issue 30): on 120 seeded
//! random LTLf formulas over a, b, c with every operator, our DFA accepts exactly the
//! non-empty traces that MONA's automaton of ltlf2dfa's encoding accepts (product BFS,
//! a counterexample trace on failure), and it is minimal (its state count is the least
//! of any complete DFA with those non-empty traces, computed by Moore minimisation of
//! both automata).
//!
//! Needs `mona` on PATH and a Python with `ltlf2dfa` (2.0.0; `LTL_IRL_PYTHON`, default
//! `python3`); without either the test prints `skipped: …` and passes. The helper
//! `tests/ltlf_mona.py` writes ltlf2dfa's MONA program of each formula, runs `mona -q -u
//! -w` on it and prints the automaton as a table over the 8 letters. Results:
//! `docs/results/ltlf-mona.md`.
//!
//! Conventions. ltlf2dfa's `X` is strong and `WX` weak, as ours; it has no `W` or `M`,
//! which its side gets as `(φ U ψ) | G φ` and `ψ U (φ & ψ)`; its `U` binds tighter than
//! `&`, so both sides get fully parenthesised text. MONA's automaton reads a dummy letter
//! first: the state after it is the state of the empty trace, and the trace's letters
//! follow. Neither automaton's acceptance of the empty trace is compared (ours chooses
//! it to be smallest, `docs/ltlf.md`; MONA's follows ltlf2dfa's encoding at `max($)`
//! of an empty `$`).

use std::collections::VecDeque;
use std::collections::hash_map::Entry;
use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::Instant;

const PROPS: [&str; 3] = ["a", "b", "c"];
/// The count and this file's seed; `LTL_IRL_MONA_FORMULAS` and `LTL_IRL_MONA_SEED`
/// change them for a longer run.
const FORMULAS: usize = 120;
const SEED: u64 = 30;

fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    match std::env::var(name) {
        Ok(v) => v.parse().unwrap_or_else(|_| panic!("{name}={v} is not a number")),
        Err(_) => default,
    }
}

/// An LTLf formula over a, b, c.
#[derive(Clone, Debug)]
enum F {
    Ap(usize),
    True,
    False,
    Un(&'static str, Box<F>),
    Bin(&'static str, Box<F>, Box<F>),
}

/// SplitMix64: seeded and reproducible without a dependency.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// Picks by weight.
fn pick<T: Copy>(rng: &mut Rng, choices: &[(u32, T)]) -> T {
    let total: u32 = choices.iter().map(|c| c.0).sum();
    let mut r = rng.below(total as usize) as u32;
    for &(w, t) in choices {
        if r < w {
            return t;
        }
        r -= w;
    }
    unreachable!()
}

/// A random formula with `ops` operators.
fn random_formula(rng: &mut Rng, ops: usize) -> F {
    if ops == 0 {
        return match rng.below(20) {
            0 => F::True,
            1 => F::False,
            _ => F::Ap(rng.below(3)),
        };
    }
    // (weight, operator, arity)
    let choice = pick(
        rng,
        &[
            (3, ("!", 1)),
            (3, ("X", 1)),
            (3, ("WX", 1)),
            (2, ("F", 1)),
            (3, ("G", 1)),
            (3, ("&", 2)),
            (3, ("|", 2)),
            (1, ("->", 2)),
            (1, ("<->", 2)),
            (2, ("U", 2)),
            (3, ("R", 2)),
            (3, ("W", 2)),
            (2, ("M", 2)),
        ],
    );
    match choice {
        (op, 1) => F::Un(op, Box::new(random_formula(rng, ops - 1))),
        (op, _) => {
            let left = rng.below(ops);
            let l = random_formula(rng, left);
            let r = random_formula(rng, ops - 1 - left);
            F::Bin(op, Box::new(l), Box::new(r))
        }
    }
}

/// Occurrences of each operator in `f`, added to `ops`.
fn count_ops(f: &F, ops: &mut std::collections::BTreeMap<&'static str, usize>) {
    match f {
        F::Ap(_) | F::True | F::False => {}
        F::Un(op, x) => {
            *ops.entry(op).or_insert(0) += 1;
            count_ops(x, ops);
        }
        F::Bin(op, x, y) => {
            *ops.entry(op).or_insert(0) += 1;
            count_ops(x, ops);
            count_ops(y, ops);
        }
    }
}

/// `x` as an operand, in parentheses unless `x` is an atom.
fn operand(x: &F, show: fn(&F) -> String) -> String {
    match x {
        F::Ap(_) | F::True | F::False => show(x),
        _ => format!("({})", show(x)),
    }
}

/// Spot's syntax, as `ltl-irl` reads it.
fn spot(f: &F) -> String {
    match f {
        F::Ap(i) => PROPS[*i].to_string(),
        F::True => "true".into(),
        F::False => "false".into(),
        F::Un(op, x) => format!("{op} {}", operand(x, spot)),
        F::Bin(op, x, y) => format!("{} {op} {}", operand(x, spot), operand(y, spot)),
    }
}

/// ltlf2dfa 2.0.0's syntax: the same operators but `W` and `M`, by their definitions.
fn ltlf2dfa(f: &F) -> String {
    let o = |x: &F| operand(x, ltlf2dfa);
    match f {
        F::Ap(_) | F::True | F::False => spot(f),
        F::Un(op, x) => format!("{op} {}", o(x)),
        F::Bin("W", x, y) => format!("({} U {}) | (G {})", o(x), o(y), o(x)),
        F::Bin("M", x, y) => format!("{} U ({} & {})", o(y), o(x), o(y)),
        F::Bin(op, x, y) => format!("{} {op} {}", o(x), o(y)),
    }
}

/// A complete DFA over the 8 letters (letter l: a when l & 1, b when l & 2, c when l & 4).
#[derive(Debug)]
struct Table {
    initial: usize,
    accepting: Vec<bool>,
    delta: Vec<[usize; 8]>,
}

fn letter_holds(letter: usize, ap: &str) -> bool {
    let i = PROPS.iter().position(|p| *p == ap).unwrap_or_else(|| panic!("unknown AP {ap}"));
    letter >> i & 1 == 1
}

/// A JSON guard: cubes joined by ` | ` (each in parentheses when there are several),
/// literals by ` & `, `true`, `false`.
fn guard_holds(guard: &str, letter: usize) -> bool {
    match guard {
        "true" => true,
        "false" => false,
        _ => guard.split(" | ").any(|cube| {
            let cube = cube.strip_prefix('(').and_then(|c| c.strip_suffix(')')).unwrap_or(cube);
            cube.split(" & ").all(|lit| match lit.strip_prefix('!') {
                Some(ap) => !letter_holds(letter, ap),
                None => letter_holds(letter, lit),
            })
        }),
    }
}

/// Our DFA from the binary's JSON, checked deterministic and complete on every letter.
fn ours(formula: &str) -> Table {
    let out = Command::new(env!("CARGO_BIN_EXE_ltl-irl"))
        .args(["dfa", formula, "--semantics", "ltlf", "--format", "json"])
        .output()
        .expect("the binary runs");
    assert!(out.status.success(), "{formula}: {}", String::from_utf8_lossy(&out.stderr));
    let d: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(d["semantics"], "ltlf", "{formula}");
    let n = d["states"].as_u64().unwrap() as usize;
    let mut accepting = vec![false; n];
    for q in d["accepting"].as_array().unwrap() {
        accepting[q.as_u64().unwrap() as usize] = true;
    }
    let mut delta = vec![[usize::MAX; 8]; n];
    for e in d["edges"].as_array().unwrap() {
        let (from, to) = (e["from"].as_u64().unwrap() as usize, e["to"].as_u64().unwrap() as usize);
        let guard = e["guard"].as_str().unwrap();
        for (letter, slot) in delta[from].iter_mut().enumerate() {
            if guard_holds(guard, letter) {
                assert_eq!(
                    *slot,
                    usize::MAX,
                    "{formula}: state {from}, letter {letter}: two edges"
                );
                *slot = to;
            }
        }
    }
    for (q, row) in delta.iter().enumerate() {
        assert!(!row.contains(&usize::MAX), "{formula}: state {q} incomplete: {row:?}");
    }
    Table { initial: d["initial"].as_u64().unwrap() as usize, accepting, delta }
}

fn mona_table(v: &serde_json::Value, formula: &str) -> Table {
    if let Some(e) = v.get("error") {
        panic!("ltlf2dfa/MONA failed on {formula}: {e}");
    }
    let n = v["states"].as_u64().unwrap() as usize;
    let mut accepting = vec![false; n];
    for q in v["accepting"].as_array().unwrap() {
        accepting[q.as_u64().unwrap() as usize] = true;
    }
    let delta = v["delta"]
        .as_array()
        .unwrap()
        .iter()
        .map(|row| {
            let row: Vec<usize> =
                row.as_array().unwrap().iter().map(|t| t.as_u64().unwrap() as usize).collect();
            row.try_into().unwrap()
        })
        .collect();
    Table { initial: v["initial"].as_u64().unwrap() as usize, accepting, delta }
}

fn show_trace(trace: &[usize]) -> String {
    let letters: Vec<String> = trace
        .iter()
        .map(|&l| {
            let on: Vec<&str> = (0..3).filter(|i| l >> i & 1 == 1).map(|i| PROPS[i]).collect();
            format!("{{{}}}", on.join(","))
        })
        .collect();
    letters.join(" ")
}

/// A shortest non-empty trace on which the two automata disagree, if any.
fn difference(x: &Table, y: &Table) -> Option<Vec<usize>> {
    let mut parent = std::collections::HashMap::new();
    let mut queue = VecDeque::new();
    let start = (x.initial, y.initial);
    // Pairs reached after at least one letter.
    for l in 0..8 {
        let p = (x.delta[start.0][l], y.delta[start.1][l]);
        if let Entry::Vacant(e) = parent.entry(p) {
            e.insert((None, l));
            queue.push_back(p);
        }
    }
    while let Some(p) = queue.pop_front() {
        if x.accepting[p.0] != y.accepting[p.1] {
            let mut trace = vec![];
            let mut cur = Some(p);
            while let Some(c) = cur {
                let (prev, l) = parent[&c];
                trace.push(l);
                cur = prev;
            }
            trace.reverse();
            return Some(trace);
        }
        for l in 0..8 {
            let q = (x.delta[p.0][l], y.delta[p.1][l]);
            if let Entry::Vacant(e) = parent.entry(q) {
                e.insert((Some(p), l));
                queue.push_back(q);
            }
        }
    }
    None
}

/// States of the minimal complete DFA of `t`'s reachable part (Moore refinement).
fn minimal_size(t: &Table) -> usize {
    let n = t.delta.len();
    let mut reach = vec![false; n];
    let mut stack = vec![t.initial];
    reach[t.initial] = true;
    while let Some(q) = stack.pop() {
        for &r in &t.delta[q] {
            if !reach[r] {
                reach[r] = true;
                stack.push(r);
            }
        }
    }
    let states: Vec<usize> = (0..n).filter(|&q| reach[q]).collect();
    let mut class: Vec<usize> = (0..n).map(|q| t.accepting[q] as usize).collect();
    let mut count = 0;
    loop {
        let mut ids = std::collections::HashMap::new();
        let mut next = vec![0; n];
        for &q in &states {
            let sig = (class[q], t.delta[q].map(|r| class[r]));
            let len = ids.len();
            next[q] = *ids.entry(sig).or_insert(len);
        }
        if ids.len() == count {
            return count;
        }
        count = ids.len();
        class = next;
    }
}

/// The least number of states of a complete DFA accepting exactly `t`'s non-empty
/// traces: a fresh initial state with the initial state's successors, rejecting or
/// accepting (the empty trace's verdict is free), minimised, the smaller.
fn minimal_nonempty(t: &Table) -> usize {
    [false, true]
        .iter()
        .map(|&eps| {
            let mut delta = t.delta.clone();
            delta.push(t.delta[t.initial]);
            let mut accepting = t.accepting.clone();
            accepting.push(eps);
            minimal_size(&Table { initial: delta.len() - 1, accepting, delta })
        })
        .min()
        .unwrap()
}

/// The Python to run the helper with, or why the comparison is skipped.
fn tools() -> Result<String, String> {
    match Command::new("mona").arg("--version").output() {
        Ok(_) => {}
        Err(e) => {
            return Err(format!("`mona` not found on PATH ({e}); install MONA (Debian: mona)"));
        }
    }
    let python = std::env::var("LTL_IRL_PYTHON").unwrap_or_else(|_| "python3".into());
    match Command::new(&python).args(["-c", "import ltlf2dfa"]).output() {
        Ok(o) if o.status.success() => Ok(python),
        Ok(_) => Err(format!(
            "`{python}` cannot import ltlf2dfa; `pip install ltlf2dfa==2.0.0`, or set \
             LTL_IRL_PYTHON to a Python that has it"
        )),
        Err(e) => Err(format!("`{python}` does not run ({e}); set LTL_IRL_PYTHON")),
    }
}

#[test]
fn ltlf_dfas_accept_the_non_empty_traces_monas_accept_and_are_minimal() {
    let python = match tools() {
        Ok(p) => p,
        Err(why) => {
            eprintln!("skipped: the MONA comparison needs mona and ltlf2dfa: {why}");
            return;
        }
    };
    let (count, seed) =
        (env_or("LTL_IRL_MONA_FORMULAS", FORMULAS), env_or("LTL_IRL_MONA_SEED", SEED));
    let mut rng = Rng(seed);
    let formulas: Vec<F> = (0..count)
        .map(|_| {
            let ops = 2 + rng.below(9);
            random_formula(&mut rng, ops)
        })
        .collect();

    let clock = Instant::now();
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/ltlf_mona.py");
    let mut child = Command::new(&python)
        .arg(&script)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the helper starts");
    let input: String = formulas.iter().map(|f| ltlf2dfa(f) + "\n").collect();
    // Written from a thread: the helper answers while it reads, and a pipe holds 64 KiB.
    let mut stdin = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || stdin.write_all(input.as_bytes()));
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap().expect("the helper reads the formulas");
    assert!(out.status.success(), "helper: {}", String::from_utf8_lossy(&out.stderr));
    let lines: Vec<serde_json::Value> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON line"))
        .collect();
    assert_eq!(lines.len(), count + 1, "one header line and one line a formula");
    let mona_seconds = clock.elapsed().as_secs_f64();

    let clock = Instant::now();
    let mut failures = vec![];
    let (mut ours_min, mut ours_max, mut ours_sum) = (usize::MAX, 0, 0);
    let (mut mona_min, mut mona_max) = (usize::MAX, 0);
    // MONA's state count minus ours → formulas.
    let mut excess = std::collections::BTreeMap::new();
    // Our state count → formulas.
    let mut sizes = std::collections::BTreeMap::new();
    for (f, m) in formulas.iter().zip(&lines[1..]) {
        let (text, theirs) = (spot(f), ltlf2dfa(f));
        let ours = ours(&text);
        let mona = mona_table(m, &theirs);
        let n = ours.delta.len();
        (ours_min, ours_max, ours_sum) = (ours_min.min(n), ours_max.max(n), ours_sum + n);
        let mona_n = mona.delta.len();
        (mona_min, mona_max) = (mona_min.min(mona_n), mona_max.max(mona_n));
        let least = minimal_nonempty(&ours);
        let least_mona = minimal_nonempty(&mona);
        *excess.entry(mona_n as i64 - n as i64).or_insert(0) += 1;
        *sizes.entry(n).or_insert(0) += 1;
        if let Some(trace) = difference(&ours, &mona) {
            let mut q = ours.initial;
            let mut r = mona.initial;
            for &l in &trace {
                (q, r) = (ours.delta[q][l], mona.delta[r][l]);
            }
            failures.push(format!(
                "{text}  (ltlf2dfa: {theirs}): on the trace {} ours {} and MONA {}",
                show_trace(&trace),
                if ours.accepting[q] { "accepts" } else { "rejects" },
                if mona.accepting[r] { "accepts" } else { "rejects" },
            ));
        } else if n != least || least != least_mona {
            failures.push(format!(
                "{text}: {n} states, the least over non-empty traces is {least} \
                 (from MONA's automaton: {least_mona})"
            ));
        }
    }
    let ours_seconds = clock.elapsed().as_secs_f64();
    let mut ops = std::collections::BTreeMap::new();
    formulas.iter().for_each(|f| count_ops(f, &mut ops));
    eprintln!(
        "{}; {} formulas (seed {seed}), {} agree and are minimal; our DFAs {ours_min}–{ours_max} \
         states (mean {:.2}; states → formulas: {sizes:?}), MONA's automata {mona_min}–{mona_max} (its dummy initial state \
         included; MONA's − ours: {excess:?}); operators {ops:?}; ltlf2dfa + MONA {mona_seconds:.2} s, \
         ltl-irl and the checks {ours_seconds:.2} s",
        lines[0],
        count,
        count - failures.len(),
        ours_sum as f64 / count as f64,
    );
    for (f, _) in formulas.iter().zip(0..10) {
        eprintln!("  e.g. {}   |   {}", spot(f), ltlf2dfa(f));
    }
    assert!(failures.is_empty(), "{} of {count} differ:\n{}", failures.len(), failures.join("\n"));
}

/// The checks themselves, on hand-made automata (no MONA needed): a difference is found
/// with a shortest trace, a duplicated state is not minimal, and the empty trace's
/// verdict is free.
#[test]
fn the_checks_find_a_difference_and_a_state_too_many() {
    // Letter 1 is {a}; 0 is {}.
    let all = |t: usize| [t; 8];
    let on_a = |yes: usize, no: usize| std::array::from_fn(|l| if l & 1 == 1 { yes } else { no });
    // G a: 0 accepting (loops on a), 1 the trap.
    let g_a = Table { initial: 0, accepting: vec![true, false], delta: vec![on_a(0, 1), all(1)] };
    assert_eq!(minimal_nonempty(&g_a), 2);
    assert_eq!(difference(&g_a, &g_a), None);
    // G a with a copy of its accepting state: 3 states, 2 needed, same language.
    let copy = Table {
        initial: 0,
        accepting: vec![true, false, true],
        delta: vec![on_a(2, 1), all(1), on_a(0, 1)],
    };
    assert_eq!(minimal_nonempty(&copy), 2);
    assert_eq!(difference(&g_a, &copy), None);
    // G a whose initial state rejects (the empty trace): 3 states, 2 over non-empty traces.
    let eps = Table {
        initial: 0,
        accepting: vec![false, true, false],
        delta: vec![on_a(1, 2), on_a(1, 2), all(2)],
    };
    assert_eq!(minimal_size(&eps), 3);
    assert_eq!(minimal_nonempty(&eps), 2);
    assert_eq!(difference(&g_a, &eps), None);
    // F a: both reject {} and accept {a}; {} {a} is a shortest trace where they differ.
    let f_a = Table { initial: 0, accepting: vec![false, true], delta: vec![on_a(1, 0), all(1)] };
    let d = difference(&g_a, &f_a).expect("G a and F a differ");
    assert_eq!(show_trace(&d), "{} {a}");
    let holds = |t: &Table, trace: &[usize]| {
        t.accepting[trace.iter().fold(t.initial, |q, &l| t.delta[q][l])]
    };
    assert!(!holds(&g_a, &d) && holds(&f_a, &d));
}
