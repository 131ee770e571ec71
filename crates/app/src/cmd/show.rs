//! `ltl-irl show TASK [--result RESULT.json] [--svg FILE]`: render a task. Grid tasks: the
//! map with its legend characters, then one copy of the map per demonstration with the
//! action taken at each visited cell as an arrow; `--svg` writes a picture
//! (`app::render::task_svg`). Other tasks: states with labels, and the demonstrations, as
//! text. With `--result` (the JSON of `ltl-irl learn`, or a run of `cargo xtask
//! robustness`): the learned policy per DFA layer, the most likely move per cell with ȳ
//! (`app::render::policy_layers`, `policy_svg`).

use super::{bad_input, check_output};
use mdp::LearningSection as _;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `ltl-irl show`.
#[derive(clap::Args, Debug)]
#[command(
    long_about = "Show a task: for a grid, the map (one legend character per cell, with the \
        labels of each character) and each demonstration drawn on it as arrows (↑ → ↓ ← the \
        action taken in that cell, ◼ where it ends); for a general MDP, its states with \
        labels and the demonstrations as text. With --svg, also write an SVG picture of \
        the grid and the demonstrations (grid tasks only).",
    after_help = example!(
        "show fixtures/paper/task.ron",
        "show fixtures/paper/task.ron --svg paper.svg",
        "show fixtures/paper/task.ron --result result.json --svg policy.svg"
    )
)]
pub struct Args {
    /// The task file (RON).
    pub task: PathBuf,
    /// Also write an SVG picture of the grid and the demonstrations to this file.
    #[arg(long, value_name = "FILE.svg")]
    pub svg: Option<PathBuf>,
    /// A learned θ (the JSON of `ltl-irl learn`, or any object with `case`, `features`,
    /// `theta` and optionally `learn_formula`, `eval_formula`, `gamma`): show its policy
    /// per DFA layer, the most likely move per cell over ȳ (grid tasks only).
    #[arg(long, value_name = "RESULT.json")]
    pub result: Option<PathBuf>,
    #[command(flatten)]
    pub dfa: super::budget::DfaBudgetArgs,
}

/// What `--result` reads of a result file.
#[derive(serde::Deserialize)]
struct LearnedTheta {
    case: u8,
    features: Vec<String>,
    theta: Vec<f64>,
    #[serde(default)]
    learn_formula: Option<String>,
    #[serde(default)]
    eval_formula: Option<String>,
    #[serde(default)]
    gamma: Option<f64>,
}

/// The policy layers of the θ in `path` on `task` (errors name the file). The file is
/// read as every input is (`mdp::input::read_text`: a regular file of bounded size, a
/// byte-order mark skipped), its formulas are checked as a task's, and its γ as the
/// task file's `learning.gamma`.
fn learned_layers(
    task: &irl::LoadedTask,
    grid: &mdp::Grid,
    path: &std::path::Path,
) -> anyhow::Result<(Vec<app::render::PolicyLayer>, LearnedTheta)> {
    let at = || format!("--result {}", path.display());
    let text = mdp::input::read_text(path).map_err(|e| bad_input(at(), e))?;
    let r: LearnedTheta = serde_json::from_str(&text).map_err(|e| {
        bad_input(
            format!("{}:{}:{}", path.display(), e.line(), e.column()),
            format!(
                "{e}; a result needs `case`, `features` and `theta` (the JSON of `ltl-irl learn`)"
            ),
        )
    })?;
    let case = irl::Case::from_number(r.case).map_err(|e| bad_input(at(), e))?;
    for (field, formula) in [("learn_formula", &r.learn_formula), ("eval_formula", &r.eval_formula)]
    {
        if let Some(f) = formula {
            let what = format!("{}: field `{field}`", path.display());
            super::check_formula(task, f, &what, at)?;
        }
    }
    let learner = irl::Learner::new(
        task,
        case,
        Some(&r.features),
        r.learn_formula.as_deref(),
        r.eval_formula.as_deref(),
    )
    .map_err(|e| super::irl_error(at(), e))?;
    let mut opts = irl::FitOptions::new(task.settings.clone());
    if let Some(g) = r.gamma {
        opts.settings.gamma = g;
        // The task file's check of `learning.gamma`, and its message.
        opts.settings.check().map_err(|e| bad_input(at(), irl::IrlError::Setting(e)))?;
    }
    let pi = learner.policy(&r.theta, &opts).map_err(|e| super::irl_error(at(), e))?;
    let layers = app::render::policy_layers(&learner, &pi, &opts, grid)
        .map_err(|e| super::irl_error(at(), e))?;
    Ok((layers, r))
}

/// The text rendering of the policy layers: the most likely move per cell (
/// the map character where the layer has no state or no move).
fn show_layers(grid: &mdp::Grid, layers: &[app::render::PolicyLayer]) -> String {
    let mut o = String::new();
    for layer in layers {
        let _ = writeln!(o, "\nlayer {}", layer.title);
        draw_grid(&mut o, grid, |s| match layer.best[s] {
            Some((a, _)) => ARROWS.get(a).copied().unwrap_or('?'),
            None => grid.cells()[s],
        });
        let worst = (0..grid.n_states())
            .filter_map(|s| layer.y_bar[s].map(|y| (s, y)))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((s, y)) = worst {
            let (r, c) = grid.row_col(s);
            let _ = writeln!(o, "lowest ȳ in this layer: {y:.3e} at r{r}c{c}");
        }
    }
    o
}

/// Arrow of a grid move (`mdp::GRID_ACTIONS` order: up, right, down, left).
const ARROWS: [char; 4] = ['↑', '→', '↓', '←'];

/// The grid with a column and row ruler, `cell(s)` drawn in each cell.
fn draw_grid(out: &mut String, grid: &mdp::Grid, cell: impl Fn(usize) -> char) {
    let _ = write!(out, "    ");
    for c in 1..=grid.n_cols() {
        let _ = write!(out, "{c:>3}");
    }
    out.push('\n');
    for r in 0..grid.n_rows() {
        let _ = write!(out, "{:>3} ", r + 1);
        for c in 0..grid.n_cols() {
            let _ = write!(out, "  {}", cell(grid.state_idx(r + 1, c + 1)));
        }
        out.push('\n');
    }
}

/// The text rendering of a grid task.
fn show_grid(task: &irl::LoadedTask, grid: &mdp::Grid) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "task {}: {}×{} grid, slip {}, {} initial cells, formula {}",
        task.task.name,
        grid.n_rows(),
        grid.n_cols(),
        mdp::Short(grid.slip()),
        task.initial.len(),
        task.formula
    );
    let legend: Vec<String> = grid
        .legend()
        .iter()
        .map(|(ch, labels)| {
            let term = labels.iter().any(|l| grid.terminal_labels().contains(l));
            format!("{ch} = {}{}", labels.join(","), if term { " (terminal)" } else { "" })
        })
        .collect();
    let _ = writeln!(o, "legend: {}", legend.join(" · "));
    o.push('\n');
    draw_grid(&mut o, grid, |s| grid.cells()[s]);
    for (l, tau) in task.demonstrations.iter().enumerate() {
        let mut marks: Vec<Option<char>> = vec![None; grid.n_states()];
        for (&s, &a) in tau.states.iter().zip(&tau.actions) {
            marks[s.idx()] = ARROWS.get(a.idx()).copied().or(Some('?'));
        }
        if let Some(last) = tau.states.last() {
            marks[last.idx()] = Some('◼');
        }
        let (first, last) = match (tau.states.first(), tau.states.last()) {
            (Some(f), Some(l)) => (task.mdp.state_name(f.idx()), task.mdp.state_name(l.idx())),
            _ => ("-", "-"),
        };
        let _ = writeln!(
            o,
            "\ndemonstration {} ({}): {} steps, {first} → {last}",
            l + 1,
            tau.name,
            tau.actions.len()
        );
        draw_grid(&mut o, grid, |s| marks[s].unwrap_or(grid.cells()[s]));
    }
    if task.demonstrations.is_empty() {
        let _ = writeln!(o, "\nno demonstrations");
    }
    o
}

/// The text rendering of a general-MDP task.
fn show_mdp(task: &irl::LoadedTask) -> String {
    let m = &task.mdp;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "task {}: {} states, {} actions, {} initial, formula {}",
        task.task.name,
        m.n_states(),
        m.n_actions(),
        m.n_initial(),
        task.formula
    );
    let _ = writeln!(o, "state labels");
    for s in 0..m.n_states() {
        let labels: Vec<&str> = m.label_names(s).collect();
        let mut flags = String::new();
        if m.is_initial(s) {
            flags.push_str(" [initial]");
        }
        if m.is_terminal(s) {
            flags.push_str(" [terminal]");
        }
        let _ = writeln!(o, "  {} {{{}}}{flags}", m.state_name(s), labels.join(", "));
    }
    for (l, tau) in task.demonstrations.iter().enumerate() {
        let mut line = String::new();
        for (t, s) in tau.states.iter().enumerate() {
            line.push_str(m.state_name(s.idx()));
            if let Some(a) = tau.actions.get(t) {
                let name = m.action_names().get(a.idx()).map_or("?", |n| n.as_str());
                let _ = write!(line, " -{name}-> ");
            }
        }
        let _ = writeln!(o, "demonstration {} ({}): {line}", l + 1, tau.name);
    }
    if task.demonstrations.is_empty() {
        let _ = writeln!(o, "no demonstrations");
    }
    o
}

/// Run `ltl-irl show`.
pub fn run(args: Args, verbosity: super::Verbosity) -> anyhow::Result<()> {
    if let Some(svg) = &args.svg {
        check_output(svg, "--svg")?;
    }
    let task = super::load_task(&args.task, &args.dfa)?;
    if let Some(svg) = &args.svg {
        // Every input of the run: the task's files and the result file.
        let mut inputs = task.input_files();
        inputs.extend(args.result.iter().cloned());
        super::check_not_input(svg, "--svg", &inputs)?;
    }
    if let Some(result) = &args.result {
        return show_result(&task, result, args.svg.as_deref(), verbosity);
    }
    if let Some(path) = &args.svg {
        let Some(grid) = &task.grid else {
            return Err(bad_input(
                format!("--svg {}", path.display()),
                format!(
                    "the task {} is a general MDP, not a grid: only grid tasks can be drawn; \
                     drop --svg for the text rendering",
                    task.path.display()
                ),
            ));
        };
        let title = format!("{}: {}", task.task.name, task.formula);
        let svg = app::render::task_svg(grid, &task.demonstrations, None, &title);
        super::write_output(path, &svg)?;
        if !verbosity.is_quiet() && !super::is_stdout(path) {
            note!("wrote {}", path.display());
        }
        if super::is_stdout(path) {
            return Ok(());
        }
    }
    let text = match &task.grid {
        Some(grid) => show_grid(&task, grid),
        None => show_mdp(&task),
    };
    super::print_text(&text)
}

/// `show --result`: the learned policy per DFA layer, as text or (`--svg`) a picture.
fn show_result(
    task: &irl::LoadedTask,
    result: &std::path::Path,
    svg: Option<&std::path::Path>,
    verbosity: super::Verbosity,
) -> anyhow::Result<()> {
    let Some(grid) = &task.grid else {
        return Err(bad_input(
            format!("--result {}", result.display()),
            format!(
                "the task {} is a general MDP, not a grid: the policy is drawn on grids only",
                task.path.display()
            ),
        ));
    };
    let (layers, r) = learned_layers(task, grid, result)?;
    if let Some(path) = svg {
        let title = format!("{}: Case {} policy of {}", task.task.name, r.case, result.display());
        super::write_output(path, &app::render::policy_svg(grid, &layers, &title))?;
        if super::is_stdout(path) {
            return Ok(());
        }
        if !verbosity.is_quiet() {
            note!("wrote {}", path.display());
        }
    }
    let mut text = format!(
        "task {}: Case {} policy of {}, {} DFA layers (most likely move per cell)\n",
        task.task.name,
        r.case,
        result.display(),
        layers.len()
    );
    text.push_str(&show_layers(grid, &layers));
    super::print_text(&text)
}
