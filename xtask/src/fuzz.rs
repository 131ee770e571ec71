//! `cargo xtask fuzz --target formula|task|demos|mdp|all --iterations N --seed S`: a
//! seeded fuzzer on stable Rust that stays with the project. Each input is generated from
//! (seed, target, index) alone, so any one can be regenerated; it runs in-process against
//! the library crates on a worker thread, under a per-input time budget.
//!
//! Generators, per target, in turn:
//! * **formula**: random trees over the full operator set, printed with every spelling
//!   (`&&`, `<>`, `[]`, `=>`, `^`, `1`, quoted names) and random spacing; random strings
//!   from the formula alphabet plus Unicode and control characters; byte-level mutations
//!   of known formulas; long flat runs and deep nestings. Each is parsed and its DFA built
//!   under a small state budget, and an error is rendered with its caret.
//! * **task**: mutations of the paper's task file and map (numbers replaced by edge
//!   values such as 0, -1, 1e308, NaN, 0.9999999; strings swapped; lines deleted or
//!   duplicated; bytes flipped), loaded by `irl::Task::load`; where it loads, the product
//!   is built and Case 3's objective and gradient evaluated at θ = 0 and at a random θ.
//! * **demos**: mutations of the paper's demonstrations (cell names, actions, structure,
//!   bytes), parsed against the paper's MDP.
//! * **mdp**: mutations of the fixtures' DRN, PRISM explicit (.tra/.lab/.sta) and RON MDP
//!   files, parsed and converted to an MDP.
//! * **numeric**: the answers checked (`fuzz/numeric.rs`): small models with extreme
//!   probabilities against an exact rational reference, and the paper's task at random
//!   θ against its invariants.
//!
//! Outcomes: `ok` (accepted), `rejected` (the library's error, as a user would see it),
//! `panic`, `over-budget` and `violation` (a wrong answer, numeric target). A panic, an
//! over-budget input or a violation is written to
//! `fuzz/findings/<target>-<seed>-<index>/` (the input files and a `replay` line) and
//! makes the run fail; `--replay DIR` runs one finding again.

mod numeric;

use anyhow::{Context, bail};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// Arguments of `fuzz`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// What to fuzz.
    #[arg(long, value_enum, default_value_t = Target::All)]
    pub target: Target,
    /// Inputs per target.
    #[arg(long, default_value_t = 10_000)]
    pub iterations: usize,
    /// Seed of the generators.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Time budget of one input, in milliseconds; an input that takes longer is a
    /// finding.
    #[arg(long, default_value_t = 5_000)]
    pub budget_ms: u64,
    /// Where findings are written.
    #[arg(long, default_value = "fuzz/findings")]
    pub findings: PathBuf,
    /// Run the finding in this directory again (its files and its `target` file).
    #[arg(long, value_name = "DIR")]
    pub replay: Option<PathBuf>,
}

/// A fuzz target.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Target {
    /// LTL formulas: parse, DFA, error rendering.
    Formula,
    /// Task files with their maps: load, product, objective.
    Task,
    /// Demonstration files against the paper's MDP.
    Demos,
    /// DRN, PRISM explicit and RON MDP files.
    Mdp,
    /// The answers: ȳ, P_max and P_min against an exact reference and invariants.
    Numeric,
    /// Every target in turn.
    All,
}

impl Target {
    /// The targets `all` runs, in turn.
    const EACH: [Target; 5] =
        [Target::Formula, Target::Task, Target::Demos, Target::Mdp, Target::Numeric];

    fn name(self) -> &'static str {
        match self {
            Target::Formula => "formula",
            Target::Task => "task",
            Target::Demos => "demos",
            Target::Mdp => "mdp",
            Target::Numeric => "numeric",
            Target::All => "all",
        }
    }

    fn from_name(s: &str) -> Option<Target> {
        Target::EACH.into_iter().find(|t| t.name() == s.trim())
    }
}

/// One input: named files (the first is the main one).
#[derive(Clone, Debug)]
struct Input {
    files: Vec<(String, String)>,
}

/// What running one input gave.
#[derive(Clone, Debug, PartialEq)]
enum Outcome {
    Ok,
    Rejected,
    Panic(String),
    OverBudget,
    /// A wrong answer (the numeric target), with what was wrong.
    Violation(String),
}

/// Counts of one target's run.
#[derive(Default, Debug)]
struct Tally {
    ok: usize,
    rejected: usize,
    panics: usize,
    over_budget: usize,
    violations: usize,
    slowest_ms: f64,
    seconds: f64,
}

/// Run `cargo xtask fuzz`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let root = crate::workspace_root();
    let fixtures = Fixtures::read(&root)?;
    std::panic::set_hook(Box::new(|_| {}));
    if let Some(dir) = &args.replay {
        return replay(dir, &fixtures, args.budget_ms);
    }
    let targets = match args.target {
        Target::All => Target::EACH.to_vec(),
        t => vec![t],
    };
    let findings = root.join(&args.findings);
    println!(
        "| target | inputs | ok | rejected | panics | over budget ({} ms) | violations | slowest \
         (ms) | seconds |",
        args.budget_ms
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let mut bad = 0;
    for target in targets {
        let t = fuzz_target(target, &args, &fixtures, &findings)?;
        println!(
            "| {} | {} | {} | {} | {} | {} | {} | {:.1} | {:.1} |",
            target.name(),
            args.iterations,
            t.ok,
            t.rejected,
            t.panics,
            t.over_budget,
            t.violations,
            t.slowest_ms,
            t.seconds
        );
        bad += t.panics + t.over_budget + t.violations;
    }
    if bad > 0 {
        bail!("{bad} findings written to {}", findings.display());
    }
    Ok(())
}

/// The inputs of `target` from `args.seed`, on two workers (one per core), each input
/// under the budget.
fn fuzz_target(
    target: Target,
    args: &Args,
    fixtures: &Fixtures,
    findings: &Path,
) -> anyhow::Result<Tally> {
    let start = Instant::now();
    let lanes = std::thread::available_parallelism().map_or(1, |n| n.get()).min(2);
    let tallies: Vec<anyhow::Result<Tally>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..lanes)
            .map(|lane| {
                scope.spawn(move || {
                    let mut t = Tally::default();
                    let mut worker = Worker::new(fixtures.clone());
                    for i in (lane..args.iterations).step_by(lanes) {
                        let input = generate(target, args.seed, i, fixtures);
                        let (outcome, ms) = worker.run(target, &input, args.budget_ms);
                        t.slowest_ms = t.slowest_ms.max(ms);
                        match &outcome {
                            Outcome::Ok => t.ok += 1,
                            Outcome::Rejected => t.rejected += 1,
                            Outcome::Panic(_) => t.panics += 1,
                            Outcome::OverBudget => t.over_budget += 1,
                            Outcome::Violation(_) => t.violations += 1,
                        }
                        if !matches!(outcome, Outcome::Ok | Outcome::Rejected) {
                            write_finding(findings, target, args.seed, i, &input, &outcome)?;
                        }
                        if matches!(outcome, Outcome::OverBudget) {
                            // The stuck thread is left behind; a fresh worker goes on.
                            worker = Worker::new(fixtures.clone());
                        }
                    }
                    Ok(t)
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap_or_else(|_| bail!("a lane panicked"))).collect()
    });
    let mut total = Tally::default();
    for t in tallies {
        let t = t?;
        total.ok += t.ok;
        total.rejected += t.rejected;
        total.panics += t.panics;
        total.over_budget += t.over_budget;
        total.violations += t.violations;
        total.slowest_ms = total.slowest_ms.max(t.slowest_ms);
    }
    total.seconds = start.elapsed().as_secs_f64();
    Ok(total)
}

/// A thread that runs inputs sent to it, so that one over its budget can be left behind.
struct Worker {
    send: mpsc::Sender<(Target, Input)>,
    recv: mpsc::Receiver<Outcome>,
}

impl Worker {
    fn new(fixtures: Fixtures) -> Worker {
        let (send, inputs) = mpsc::channel::<(Target, Input)>();
        let (results, recv) = mpsc::channel();
        std::thread::spawn(move || {
            let scratch = tempfile::tempdir().expect("a scratch directory");
            for (target, input) in inputs {
                let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    execute(target, &input, &fixtures, scratch.path())
                }));
                let outcome = match out {
                    Ok(Ok(true)) => Outcome::Ok,
                    Ok(Ok(false)) => Outcome::Rejected,
                    Ok(Err(what)) => Outcome::Violation(what),
                    Err(p) => Outcome::Panic(panic_message(&*p)),
                };
                if results.send(outcome).is_err() {
                    break;
                }
            }
        });
        Worker { send, recv }
    }

    /// The outcome of `input` and its milliseconds.
    fn run(&mut self, target: Target, input: &Input, budget_ms: u64) -> (Outcome, f64) {
        let t = Instant::now();
        if self.send.send((target, input.clone())).is_err() {
            return (Outcome::Panic("the worker thread is gone".into()), 0.0);
        }
        let outcome = match self.recv.recv_timeout(Duration::from_millis(budget_ms)) {
            Ok(o) => o,
            Err(mpsc::RecvTimeoutError::Timeout) => Outcome::OverBudget,
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                Outcome::Panic("the worker thread ended".into())
            }
        };
        (outcome, t.elapsed().as_secs_f64() * 1e3)
    }
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic without a message".into())
}

/// Writes a finding's input files, its target and how to replay it.
fn write_finding(
    findings: &Path,
    target: Target,
    seed: u64,
    i: usize,
    input: &Input,
    outcome: &Outcome,
) -> anyhow::Result<()> {
    let dir = findings.join(format!("{}-{seed}-{i}", target.name()));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    for (name, text) in &input.files {
        app::files::write_atomic(&dir.join(name), text)?;
    }
    app::files::write_atomic(&dir.join("target"), target.name())?;
    let what = match outcome {
        Outcome::Panic(m) => format!("panic: {m}"),
        Outcome::Violation(m) => format!("wrong answer: {m}"),
        _ => "over the time budget".into(),
    };
    app::files::write_atomic(
        &dir.join("finding.txt"),
        &format!(
            "{what}\nregenerate: cargo xtask fuzz --target {} --seed {seed} (input {i})\n\
             replay: cargo xtask fuzz --replay {}\n",
            target.name(),
            dir.display()
        ),
    )?;
    Ok(())
}

/// Runs one finding again and reports its outcome.
fn replay(dir: &Path, fixtures: &Fixtures, budget_ms: u64) -> anyhow::Result<()> {
    let target = mdp::input::read_text(&dir.join("target"))
        .ok()
        .and_then(|s| Target::from_name(&s))
        .with_context(|| format!("{} has no readable `target` file", dir.display()))?;
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir)? {
        let name = entry?.file_name().to_string_lossy().into_owned();
        if name != "target" && name != "finding.txt" {
            files.push((name.clone(), mdp::input::read_text(&dir.join(&name))?));
        }
    }
    // The main file first, as generated.
    files.sort_by_key(|(n, _)| !MAIN_FILES.contains(&n.as_str()));
    let (outcome, ms) = Worker::new(fixtures.clone()).run(target, &Input { files }, budget_ms);
    println!("{}: {outcome:?} in {ms:.1} ms", dir.display());
    if !matches!(outcome, Outcome::Ok | Outcome::Rejected) {
        bail!("the finding still fails");
    }
    Ok(())
}

/// The first file of each target's inputs.
const MAIN_FILES: &[&str] =
    &["formula.txt", "task.ron", "demos.ron", "model.drn", "model.tra", "model.ron", "theta.txt"];

/// The seed files the generators mutate, read once.
#[derive(Clone)]
struct Fixtures {
    task: String,
    map: String,
    demos: String,
    drn: Vec<String>,
    tra: String,
    lab: String,
    sta: String,
    ron_mdp: String,
    paper: std::sync::Arc<mdp::Mdp>,
    paper_task: std::sync::Arc<irl::LoadedTask>,
}

impl Fixtures {
    fn read(root: &Path) -> anyhow::Result<Fixtures> {
        let f =
            |p: &str| std::fs::read_to_string(root.join(p)).with_context(|| format!("reading {p}"));
        let task = irl::Task::load(root.join("fixtures/paper/task.ron"))
            .map_err(|e| anyhow::anyhow!("loading the paper task: {e}"))?;
        Ok(Fixtures {
            task: f("fixtures/paper/task.ron")?,
            map: f("fixtures/paper/map.txt")?,
            demos: f("fixtures/paper/demos.ron")?,
            drn: ["die.drn", "hand.drn", "maze.drn", "slipgrid.drn"]
                .iter()
                .map(|n| f(&format!("fixtures/import/{n}")))
                .collect::<anyhow::Result<_>>()?,
            tra: f("fixtures/import/maze.tra")?,
            lab: f("fixtures/import/maze.lab")?,
            sta: f("fixtures/import/maze.sta")?,
            ron_mdp: f("fixtures/small/chain.ron")?,
            paper: std::sync::Arc::new(task.mdp.clone()),
            paper_task: std::sync::Arc::new(task),
        })
    }
}

/// Runs `input` against the library; `Ok(true)` when accepted, `Ok(false)` when rejected
/// with an error (whose message must render), `Err` with what was wrong for a wrong
/// answer (the numeric target).
fn execute(target: Target, input: &Input, fx: &Fixtures, scratch: &Path) -> Result<bool, String> {
    if target == Target::Numeric {
        return numeric::execute(&input.files, &fx.paper_task);
    }
    let main = &input.files[0].1;
    Ok(match target {
        Target::Formula => {
            let opts = ltl::BuildOptions {
                max_states: 2_000,
                max_table_entries: 1 << 22,
                ..Default::default()
            };
            match ltl::Dfa::build(main, &opts) {
                Ok(dfa) => {
                    assert!(dfa.n_states() >= 1 && dfa.initial().0 < dfa.n_states() as u32);
                    true
                }
                Err(e) => {
                    let shown = e.render(main);
                    assert!(!shown.is_empty());
                    false
                }
            }
        }
        Target::Task => {
            for (name, text) in &input.files {
                app::files::write_atomic(&scratch.join(name), text)
                    .expect("writing a scratch file");
            }
            let Ok(task) = irl::Task::load(scratch.join("task.ron")) else {
                return Ok(false);
            };
            let Ok(product) = task.product(&ltl::BuildOptions::default()) else {
                return Ok(false);
            };
            assert_eq!(product.accepting().len(), product.n_states());
            objective_runs(&task)
        }
        Target::Demos => {
            mdp::demo::parse_demonstrations(main, Path::new("demos.ron"), &fx.paper).is_ok()
        }
        Target::Mdp => {
            let name = &input.files[0].0;
            let imported = if name.ends_with(".drn") {
                mdp::import::drn::parse_drn(main, Path::new(name))
            } else if name.ends_with(".tra") {
                let lab = &input.files[1].1;
                let sta = input.files.get(2).map(|(_, t)| (t.as_str(), Path::new("model.sta")));
                mdp::import::prism::parse_prism(
                    (main, Path::new(name)),
                    (lab, Path::new("model.lab")),
                    sta,
                )
            } else {
                return Ok(mdp::general::parse_mdp(main, Path::new(name)).is_ok());
            };
            let Ok(model) = imported else {
                return Ok(false);
            };
            let opts = mdp::import::ImportOptions {
                keep_init: true,
                terminal: None,
                terminal_source: String::new(),
            };
            model.to_mdp(&opts).is_ok()
        }
        Target::Numeric | Target::All => unreachable!("handled above, or split into targets"),
    })
}

/// Case 3's objective and gradient at θ = 0 and at θ = 1 on a loaded task, with solves
/// limited to a second each; `true` when both evaluate.
fn objective_runs(task: &irl::LoadedTask) -> bool {
    let Ok(learner) = irl::Learner::new(task, irl::Case::Three, None, None, None) else {
        return false;
    };
    let mut opts = irl::FitOptions::new(task.settings.clone());
    opts.eval.linear.time_limit = 1.0;
    let Ok(mut problem) = learner.problem(&opts) else {
        return false;
    };
    let k = learner.features().names().len();
    [0.0, 1.0].iter().all(|&x| {
        let theta = vec![x; k];
        match problem.evaluate(&theta, irl::Wanted::ALL) {
            Ok(e) => {
                assert!(e.gradient.as_ref().is_some_and(|g| g.len() == k));
                true
            }
            Err(e) => {
                assert!(!e.to_string().is_empty());
                false
            }
        }
    })
}

/// The input `i` of `target` from `seed`.
fn generate(target: Target, seed: u64, i: usize, fx: &Fixtures) -> Input {
    let tag = match target {
        Target::Formula => 1,
        Target::Task => 2,
        Target::Demos => 3,
        Target::Mdp => 4,
        Target::Numeric => 5,
        Target::All => 0,
    };
    let mut rng = ChaCha8Rng::seed_from_u64(
        seed ^ (tag << 56) ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15),
    );
    let one = |name: &str, text: String| Input { files: vec![(name.to_string(), text)] };
    match target {
        Target::Formula => one("formula.txt", formula_input(&mut rng)),
        Target::Task => {
            let (task, map) = match rng.random_range(0..4) {
                0 => (fx.task.clone(), mutate_text(&mut rng, &fx.map, MAP_WORDS)),
                1 => (
                    mutate_text(&mut rng, &fx.task, TASK_WORDS),
                    mutate_text(&mut rng, &fx.map, MAP_WORDS),
                ),
                _ => (mutate_text(&mut rng, &fx.task, TASK_WORDS), fx.map.clone()),
            };
            Input {
                files: vec![
                    ("task.ron".into(), task),
                    ("map.txt".into(), map),
                    ("demos.ron".into(), fx.demos.clone()),
                ],
            }
        }
        Target::Demos => one("demos.ron", mutate_text(&mut rng, &fx.demos, DEMO_WORDS)),
        Target::Mdp => match rng.random_range(0..3) {
            0 => {
                let base = &fx.drn[rng.random_range(0..fx.drn.len())];
                one("model.drn", mutate_text(&mut rng, base, DRN_WORDS))
            }
            1 => {
                let mut files = vec![
                    ("model.tra".to_string(), mutate_text(&mut rng, &fx.tra, DRN_WORDS)),
                    ("model.lab".to_string(), fx.lab.clone()),
                    ("model.sta".to_string(), fx.sta.clone()),
                ];
                let k = rng.random_range(0..3);
                files[k].1 = mutate_text(&mut rng, &files[k].1.clone(), DRN_WORDS);
                Input { files }
            }
            _ => one("model.ron", mutate_text(&mut rng, &fx.ron_mdp, TASK_WORDS)),
        },
        Target::Numeric => Input { files: numeric::generate(&mut rng) },
        Target::All => unreachable!("`all` is split into its targets"),
    }
}

/// Largest mutated text, in characters, unless the original is longer.
const MAX_MUTATED: usize = 64 * 1024;

/// Words spliced into the mutated files: edge values and the format's own tokens.
const TASK_WORDS: &[&str] = &[
    "0",
    "-1",
    "1",
    "2",
    "1e308",
    "-1e308",
    "1e-300",
    "NaN",
    "inf",
    "-inf",
    "0.9999999",
    "1e-9",
    "0.5",
    "18446744073709551616",
    "\"\"",
    "\"r\"",
    "\"F zz\"",
    "\"G r\"",
    "\"!r & !y\"",
    "[]",
    "{}",
    "()",
    "Some(",
    "None",
    "Grid(",
    "Mdp(",
    "Drn(",
    "SoftMin(tau: 0)",
    "Gd(step: 1e9)",
    "Random(seed: 7)",
    ",",
    ":",
    "'",
    "\"",
    "(",
    ")",
    "[",
    "]",
    "{",
    "}",
    "//",
    "/*",
    "\u{feff}",
    "\u{1F600}",
    "\t",
    "\n",
];
const MAP_WORDS: &[&str] =
    &["R", "Y", "B", "1", "2", ".", "X", "\n", "\t", "é", "", "RRRRRRRRRR", "\n\n"];
const DEMO_WORDS: &[&str] = &[
    "r1c1", "r10c10", "r3c1", "r0c0", "r11c1", "up", "down", "left", "right", "stay", "\"\"", "[]",
    "(", ")", "[", "]", ",", "states", "actions", "name", "\"x\"", "-1", "1e308",
];
const DRN_WORDS: &[&str] = &[
    "@type: MDP",
    "@type: DTMC",
    "@type: CTMC",
    "@nr_states",
    "@nr_choices",
    "@model",
    "state",
    "action",
    "0",
    "1",
    "-1",
    "2",
    "99999999999",
    "0.5",
    "1/2",
    "1/0",
    "0/0",
    "1.2",
    "NaN",
    "inf",
    "init",
    "goal",
    ":",
    "\n",
    " ",
    "[",
    "]",
    "{",
    "}",
    "//",
];

/// A formula: a random tree printed with random spellings, random characters, a mutation
/// of a known formula, or a long or deep one.
fn formula_input(rng: &mut ChaCha8Rng) -> String {
    match rng.random_range(0..10) {
        0..=3 => print_tree(rng, 5),
        4 | 5 => {
            let alphabet: Vec<char> =
                "ab cFGXURWM!&|^()<>[]-=\"'01tru efals xor\t\n\u{e9}\u{2603}\u{0}\u{7f}"
                    .chars()
                    .collect();
            let n = rng.random_range(0..80);
            (0..n).map(|_| alphabet[rng.random_range(0..alphabet.len())]).collect()
        }
        6..=8 => {
            let seeds = [
                "(r | y) | ((!r U y) & (!y U g1) & (!y U g2))",
                "F a & F b & X (c U d)",
                "a M (b -> X c) | \"q r\" U !d",
                "X X X p",
                "G a",
                "!(a R b) <-> F c",
                "[]<> a",
            ];
            let s = seeds[rng.random_range(0..seeds.len())];
            mutate_text(
                rng,
                s,
                &["&", "|", "!", "(", ")", "U", "F", "G", "X", "a", "\"", " ", "->", "xor"],
            )
        }
        _ => {
            let n = rng.random_range(1..3_000);
            match rng.random_range(0..4) {
                0 => vec!["a"; n].join(" & "),
                1 => format!("{}a{}", "(".repeat(n), ")".repeat(n)),
                2 => vec!["a"; n.min(400)].join(" U "),
                _ => (0..n.min(20)).map(|k| format!("F p{k}")).collect::<Vec<_>>().join(" & "),
            }
        }
    }
}

/// A random formula of depth at most `depth`, with random spellings and spacing.
fn print_tree(rng: &mut ChaCha8Rng, depth: u32) -> String {
    let sp = |rng: &mut ChaCha8Rng| [" ", "", "  ", "\t"][rng.random_range(0..4)];
    if depth == 0 || rng.random_bool(0.25) {
        let atoms = ["a", "b", "c", "d", "true", "false", "1", "0", "\"q r\"", "p_1"];
        return atoms[rng.random_range(0..atoms.len())].to_string();
    }
    if rng.random_bool(0.35) {
        let ops = ["!", "X ", "F ", "G ", "<>", "[]"];
        let op = ops[rng.random_range(0..ops.len())];
        let x = print_tree(rng, depth - 1);
        return format!("{op}({x})");
    }
    let ops = ["&", "&&", "|", "||", "^", "xor", "->", "=>", "<->", "<=>", "U", "R", "W", "M"];
    let op = ops[rng.random_range(0..ops.len())];
    let (a, b) = (print_tree(rng, depth - 1), print_tree(rng, depth - 1));
    let (s1, s2) = (sp(rng), sp(rng));
    if rng.random_bool(0.5) { format!("({a}){s1}{op}{s2}({b})") } else { format!("{a} {op} {b}") }
}

/// 1 to 8 edits of `text` (one in most inputs, so that many still reach the later
/// checks): a word of `words` inserted or put in place of a number or a
/// token, a line deleted or duplicated, a byte range deleted, a character flipped.
/// The text stays under [`MAX_MUTATED`] characters (or twice the original): repeated
/// duplications of a one-line text would otherwise grow it by 50^8.
fn mutate_text(rng: &mut ChaCha8Rng, text: &str, words: &[&str]) -> String {
    let mut s: Vec<char> = text.chars().collect();
    let cap = MAX_MUTATED.max(2 * s.len());
    let n = if rng.random_bool(0.6) { 1 } else { rng.random_range(2..=8) };
    for _ in 0..n {
        if s.is_empty() {
            s.extend(words[rng.random_range(0..words.len())].chars());
            continue;
        }
        let at = rng.random_range(0..s.len());
        match rng.random_range(0..7) {
            0 => {
                let w = words[rng.random_range(0..words.len())];
                s.splice(at..at, w.chars());
            }
            1 => {
                // Replace the token at `at` (a run of alphanumerics, '.', '-').
                let is_tok = |c: char| c.is_alphanumeric() || c == '.' || c == '-' || c == '_';
                let (mut a, mut b) = (at, at);
                while a > 0 && is_tok(s[a - 1]) {
                    a -= 1;
                }
                while b < s.len() && is_tok(s[b]) {
                    b += 1;
                }
                let w = words[rng.random_range(0..words.len())];
                s.splice(a..b, w.chars());
            }
            2 => {
                // Delete the line at `at`.
                let a = s[..at].iter().rposition(|&c| c == '\n').map_or(0, |p| p + 1);
                let b = s[at..].iter().position(|&c| c == '\n').map_or(s.len(), |p| at + p + 1);
                s.drain(a..b);
            }
            3 => {
                // Duplicate the line at `at`, up to 50 times.
                let a = s[..at].iter().rposition(|&c| c == '\n').map_or(0, |p| p + 1);
                let b = s[at..].iter().position(|&c| c == '\n').map_or(s.len(), |p| at + p + 1);
                let line: Vec<char> = s[a..b].to_vec();
                for _ in 0..rng.random_range(1..50) {
                    if s.len() + line.len() > cap {
                        break;
                    }
                    s.splice(b..b, line.iter().copied());
                }
            }
            4 => {
                let b = (at + rng.random_range(1..16)).min(s.len());
                s.drain(at..b);
            }
            5 => s[at] = char::from(rng.random_range(0x20u8..0x7f)),
            _ => s.truncate(at),
        }
    }
    s.into_iter().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inputs_are_a_function_of_seed_target_and_index() {
        let fx = Fixtures::read(&crate::workspace_root()).unwrap();
        for target in [Target::Formula, Target::Task, Target::Demos, Target::Mdp] {
            let a = generate(target, 7, 123, &fx);
            let b = generate(target, 7, 123, &fx);
            assert_eq!(a.files, b.files);
            let c = generate(target, 8, 123, &fx);
            assert_ne!(a.files, c.files, "{target:?}");
        }
    }

    /// Repeated line duplications of a one-line text grew one input to 1 GB (and the
    /// fuzzer out of memory) before mutated texts were capped.
    #[test]
    fn mutated_texts_stay_under_the_cap() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for _ in 0..2_000 {
            let m = mutate_text(&mut rng, "F a & F b & X (c U d)", &["a"]);
            assert!(m.chars().count() <= MAX_MUTATED + 64, "{} characters", m.len());
        }
    }

    #[test]
    fn a_panic_and_an_input_over_budget_are_findings() {
        let fx = Fixtures::read(&crate::workspace_root()).unwrap();
        let mut w = Worker::new(fx.clone());
        let input = Input { files: vec![("formula.txt".into(), "F a".into())] };
        assert_eq!(w.run(Target::Formula, &input, 60_000).0, Outcome::Ok);
        let bad = Input { files: vec![("formula.txt".into(), "F (a".into())] };
        assert_eq!(w.run(Target::Formula, &bad, 60_000).0, Outcome::Rejected);
        // A budget of 0 ms cannot be met by an input that takes a while (a 4 MB formula:
        // the worker must not be done before the budget is read, whatever the load).
        let long = Input { files: vec![("formula.txt".into(), vec!["a"; 1_000_000].join(" & "))] };
        assert_eq!(w.run(Target::Formula, &long, 0).0, Outcome::OverBudget);
        // A panicking input (an MDP input given to the task target without its files).
        let mut w = Worker::new(fx);
        let broken = Input { files: vec![] };
        assert!(matches!(w.run(Target::Formula, &broken, 60_000).0, Outcome::Panic(_)));
    }
}
