//! `ltl-irl show TASK [--svg FILE]`: render a task. Grid tasks: the map with its legend
//! characters, then one copy of the map per demonstration with the action taken at each
//! visited cell as an arrow; `--svg` writes a picture (`app::render::task_svg`). Other
//! tasks: states with labels, and the demonstrations, as text.

use super::{bad_input, check_output};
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
        "show fixtures/paper/task.ron --svg paper.svg"
    )
)]
pub struct Args {
    /// The task file (RON).
    pub task: PathBuf,
    /// Also write an SVG picture of the grid and the demonstrations to this file.
    #[arg(long, value_name = "FILE.svg")]
    pub svg: Option<PathBuf>,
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
        grid.slip(),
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
    let task = super::load_task(&args.task)?;
    if let Some(path) = &args.svg {
        super::check_not_input(path, "--svg", &task.input_files())?;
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
    super::print_stdout(&text)
}
