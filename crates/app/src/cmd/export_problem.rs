//! `ltl-irl export-problem TASK --case N --output FILE.json`: the whole optimisation
//! problem of one case as JSON (states, transitions, terminal/accepting/initial states,
//! the sparse feature matrix, the demonstrated pairs, γ, μ, g), so that anyone can check
//! the numbers or reuse the problem elsewhere. The schema is `docs/problem-format.md`.
//!
//! The document is streamed: written to the output while it is read off the learner's
//! model ([`Problem`]'s `Serialize`), never built in memory, so its size is bounded by
//! the model's, not by the JSON's (issue 21: 4.2 GB for a 242 MB file at N = 200 before).

use super::{LearnerArgs, check_output, fit_options};
use anyhow::Context;
use serde::Serialize;
use serde::ser::{SerializeStruct, Serializer};
use std::path::PathBuf;

/// Version of the format in `docs/problem-format.md`.
pub const FORMAT_VERSION: u32 = 1;

/// Arguments of `ltl-irl export-problem`.
#[derive(clap::Args, Debug)]
#[command(
    long_about = "Write the optimisation problem of one case as JSON: the MDP it is learned \
        in (the plain MDP for Case 1, the product M × A_φ for Cases 2/3) with every state, \
        nonzero transition, terminal, accepting and initial state, the sparse feature \
        matrix with feature names, the demonstrated (state, action) pairs with counts, γ, \
        μ, λ and g. The schema is documented in docs/problem-format.md.",
    after_help = example!(
        "export-problem fixtures/paper/task.ron --case 3 --output problem.json",
        "export-problem fixtures/paper/task.ron --case 1 --output - | jq .sizes"
    )
)]
pub struct Args {
    /// The task file (RON).
    pub task: PathBuf,
    #[command(flatten)]
    pub learner: LearnerArgs,
    /// Weight μ ≥ 0 of the side objective to record (Case 3; default: the task's).
    #[arg(long, value_name = "M", allow_hyphen_values = true)]
    pub mu: Option<f64>,
    /// The policy model to record (default: the task's `learning.policy_model`, else
    /// `boltzmann`).
    #[arg(long, value_enum)]
    pub policy_model: Option<super::PolicyModelChoice>,
    /// What a failed terminal state of the exported product is (default: the task's
    /// `learning.terminal`, else `stop`; `absorb` adds a self-loop row to each).
    #[arg(long, value_enum)]
    pub terminal: Option<super::TerminalChoice>,
    /// Where to write the JSON (`-`: stdout).
    #[arg(long, value_name = "FILE.json")]
    pub output: PathBuf,
    #[command(flatten)]
    pub dfa: super::budget::DfaBudgetArgs,
}

/// Run `ltl-irl export-problem`.
pub fn run(args: Args, verbosity: super::Verbosity) -> anyhow::Result<()> {
    check_output(&args.output, "--output")?;
    let task = super::load_task(&args.task, &args.dfa)?;
    super::check_not_input(&args.output, "--output", &task.input_files())?;
    let overrides = irl::SettingsOverrides {
        mu: args.mu,
        policy_model: args.policy_model.map(Into::into),
        terminal: args.terminal.map(Into::into),
        ..Default::default()
    };
    let opts = fit_options(&task, &overrides)?;
    let learner = args.learner.learner(&task, opts.settings.terminal)?;
    learner.check_demonstrations().map_err(|e| {
        super::irl_error(
            format!("preparing Case {} of {}", args.learner.case, task.path.display()),
            e,
        )
    })?;
    let case = learner.case();
    let product = learner.learning_product();
    let problem = Problem {
        task: &task,
        m: learner.learning_mdp(),
        product,
        f: learner.features(),
        counts: learner.counts(),
        case: case.number(),
        formula: product.map(|_| args.learner.formula.clone().unwrap_or(task.formula.clone())),
        // As the document had it when built as a `serde_json::Value` (keys sorted).
        g: serde_json::to_value(opts.settings.g).context("serialising g")?,
        mu: opts.mu(case),
        lambda: opts.settings.lambda,
        policy_model: opts.settings.policy_model,
        terminal_model: learner.terminal(),
    };
    super::write_output_with(&args.output, |out| {
        serde_json::to_writer_pretty(&mut *out, &problem)?;
        out.write_all(b"\n")
    })?;
    let (m, f) = (problem.m, problem.f);
    if !verbosity.is_quiet() && !super::is_stdout(&args.output) {
        note!(
            "wrote {} ({} states, {} rows, {} transitions, {} features)",
            args.output.display(),
            m.n_states(),
            m.n_rows(),
            m.n_transitions(),
            f.n_features()
        );
    }
    Ok(())
}

/// The problem of one case, borrowed from the learner and written as JSON straight from
/// the model: every array is made while it is written ([`Seq`]), so the document is
/// never in memory, whatever the model's size.
struct Problem<'a> {
    task: &'a irl::LoadedTask,
    /// The learning MDP (M for Case 1, the product otherwise).
    m: &'a mdp::Mdp,
    product: Option<&'a mdp::Product>,
    f: &'a solvers::Features,
    counts: &'a [f64],
    case: u8,
    formula: Option<String>,
    g: serde_json::Value,
    mu: f64,
    lambda: f64,
    policy_model: solvers::PolicyModel,
    terminal_model: mdp::Terminal,
}

/// A JSON array of what `F` iterates, made while it is written (never collected).
struct Seq<F>(F);

impl<F, I> Serialize for Seq<F>
where
    F: Fn() -> I,
    I: IntoIterator,
    I::Item: Serialize,
{
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq((self.0)())
    }
}

// The structs below are the objects of the document. Their fields are in alphabetical
// order, the order of the keys when the document was a `serde_json::Value` (serde_json
// without `preserve_order` sorts keys): keep them sorted, the format is those bytes
// (`tests/exports.rs`).

/// One state: its index and name, and for a product the M state and DFA state.
#[derive(Serialize)]
struct State<'a> {
    dfa_state: Option<u32>,
    index: usize,
    mdp_state: &'a str,
    name: &'a str,
}

/// One row (a state-action pair).
#[derive(Serialize)]
struct Row<'a> {
    action: &'a str,
    row: usize,
    state: usize,
}

/// One nonzero transition probability.
#[derive(Serialize)]
struct Transition<'a> {
    action: &'a str,
    next: u32,
    probability: f64,
    row: usize,
    state: usize,
}

/// One nonzero entry of the feature matrix.
#[derive(Serialize)]
struct Entry {
    feature: u32,
    row: usize,
    value: f64,
}

/// One demonstrated row and how often it was demonstrated.
#[derive(Serialize)]
struct Demonstrated<'a> {
    action: &'a str,
    count: f64,
    row: usize,
    state: usize,
}

/// The feature matrix: its nonzero entries and the feature names.
#[derive(Serialize)]
struct FeatureMatrix<'a, E> {
    entries: E,
    names: &'a [String],
}

/// The lengths of the document's arrays.
#[derive(Serialize)]
struct Sizes {
    accepting: usize,
    demonstrated_pairs: usize,
    features: usize,
    initial: usize,
    rows: usize,
    states: usize,
    terminal: usize,
    transitions: usize,
}

impl<'a> Problem<'a> {
    fn action(&self, r: usize) -> &'a str {
        &self.m.action_names()[self.m.row_action(r).idx()]
    }

    fn states(&self) -> impl Iterator<Item = State<'a>> + '_ {
        (0..self.m.n_states()).map(|i| {
            let (mdp_state, dfa_state) = match self.product {
                Some(p) => {
                    let (s, q) = p.origin(i);
                    (self.task.mdp.state_name(s.idx()), Some(q.0))
                }
                None => (self.m.state_name(i), None),
            };
            State { dfa_state, index: i, mdp_state, name: self.m.state_name(i) }
        })
    }

    fn rows(&self) -> impl Iterator<Item = Row<'a>> + '_ {
        (0..self.m.n_rows()).map(|r| Row {
            action: self.action(r),
            row: r,
            state: self.m.row_state(r),
        })
    }

    fn transitions(&self) -> impl Iterator<Item = Transition<'a>> + '_ {
        (0..self.m.n_rows()).flat_map(move |r| {
            let (cols, probs) = self.m.transitions(r);
            cols.iter().zip(probs).filter(|(_, p)| **p != 0.0).map(move |(&next, &probability)| {
                Transition {
                    action: self.action(r),
                    next,
                    probability,
                    row: r,
                    state: self.m.row_state(r),
                }
            })
        })
    }

    fn entries(&self) -> impl Iterator<Item = Entry> + '_ {
        (0..self.f.n_rows()).flat_map(move |r| {
            let (js, vs) = self.f.row(r);
            js.iter().zip(vs).filter(|(_, v)| **v != 0.0).map(move |(&feature, &value)| Entry {
                feature,
                row: r,
                value,
            })
        })
    }

    fn demonstrated(&self) -> impl Iterator<Item = Demonstrated<'a>> + '_ {
        self.counts.iter().enumerate().filter(|(_, c)| **c > 0.0).map(|(r, &count)| Demonstrated {
            action: self.action(r),
            count,
            row: r,
            state: self.m.row_state(r),
        })
    }

    fn terminal(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.m.n_states()).filter(|&s| self.m.is_terminal(s))
    }

    /// The product states where `pick` holds (none for Case 1).
    fn product_states(
        &self,
        pick: fn(&mdp::Product, usize) -> bool,
    ) -> impl Iterator<Item = usize> + '_ {
        self.product.into_iter().flat_map(move |p| (0..p.n_states()).filter(move |&s| pick(p, s)))
    }

    fn accepting(&self) -> impl Iterator<Item = usize> + '_ {
        self.product_states(mdp::Product::is_accepting)
    }

    fn reach_accepting(&self) -> impl Iterator<Item = usize> + '_ {
        self.product_states(mdp::Product::can_reach_accepting)
    }

    fn sizes(&self) -> Sizes {
        Sizes {
            accepting: self.accepting().count(),
            demonstrated_pairs: self.demonstrated().count(),
            features: self.f.n_features(),
            initial: self.m.initial().count(),
            rows: self.m.n_rows(),
            states: self.m.n_states(),
            terminal: self.terminal().count(),
            transitions: self.transitions().count(),
        }
    }
}

impl Serialize for Problem<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        // The keys in alphabetical order (see the object structs above).
        let mut doc = s.serialize_struct("Problem", 20)?;
        doc.serialize_field("accepting", &Seq(|| self.accepting()))?;
        doc.serialize_field("actions", self.m.action_names())?;
        doc.serialize_field("case", &self.case)?;
        doc.serialize_field("demonstrated", &Seq(|| self.demonstrated()))?;
        let features = FeatureMatrix { entries: Seq(|| self.entries()), names: self.f.names() };
        doc.serialize_field("features", &features)?;
        doc.serialize_field("format", "ltl-irl-problem")?;
        doc.serialize_field("formula", &self.formula)?;
        doc.serialize_field("g", &self.g)?;
        doc.serialize_field("gamma", &self.task.settings.gamma)?;
        doc.serialize_field("initial", &Seq(|| self.m.initial()))?;
        doc.serialize_field("lambda", &self.lambda)?;
        doc.serialize_field("mu", &self.mu)?;
        // Absent for the default model, so that Eq. (3)'s documents keep their bytes.
        if self.policy_model != solvers::PolicyModel::Boltzmann {
            doc.serialize_field("policy_model", &self.policy_model)?;
        }
        doc.serialize_field("reach_accepting", &Seq(|| self.reach_accepting()))?;
        doc.serialize_field("rows", &Seq(|| self.rows()))?;
        doc.serialize_field("sizes", &self.sizes())?;
        doc.serialize_field("states", &Seq(|| self.states()))?;
        doc.serialize_field("task", &self.task.task.name)?;
        doc.serialize_field("terminal", &Seq(|| self.terminal()))?;
        // Absent under `stop`, as `policy_model` under Eq. (3).
        if self.terminal_model != mdp::Terminal::Stop {
            doc.serialize_field("terminal_model", &self.terminal_model)?;
        }
        doc.serialize_field("transitions", &Seq(|| self.transitions()))?;
        doc.serialize_field("version", &FORMAT_VERSION)?;
        doc.end()
    }
}
