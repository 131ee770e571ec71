//! `cargo xtask bench-exports [--size 200] [--baseline OLD-LTL-IRL] [--reps 3] [--write]`:
//! peak memory, seconds and output size of `ltl-irl export-problem` (Cases 1 and 2) and
//! `export-drn` (`--policy uniform`, `--product-mdp`) on a generated N × N grid (seed 1,
//! 10% red cells, as `bench-solvers`), with one demonstrated step added (export-problem
//! needs a demonstration; gen-grid writes none).
//!
//! Each export is a child process of the release `ltl-irl` (built first), measured by GNU
//! `time` (`/usr/bin/time -f "%M %e"`: its maximum resident set size and wall-clock
//! seconds). With `--baseline`, another `ltl-irl` binary (an older build) runs the same
//! exports alternately with this one, `--reps` times each: the table gives both, the speed
//! as the ratio baseline seconds / these seconds (fastest run of each), and whether the
//! two wrote the same bytes. `--write` writes docs/results/exports.md.

use anyhow::{Context, bail};
use std::fmt::Write as _;
use std::io::Read as _;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Seed and red-cell fraction of the grid (`bench-solvers`' `SEED` and `OBSTACLES`).
const SEED: u64 = 1;
const OBSTACLES: f64 = 0.1;

/// GNU time, which reports a child's peak resident memory.
const TIME: &str = "/usr/bin/time";

/// Arguments of `cargo xtask bench-exports`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Grid size N.
    #[arg(long, default_value_t = 200)]
    pub size: usize,
    /// An older `ltl-irl` binary to compare with (same commands, run alternately).
    #[arg(long, value_name = "LTL-IRL")]
    pub baseline: Option<PathBuf>,
    /// Runs of each export per binary (the fastest counts, the highest peak).
    #[arg(long, default_value_t = 5)]
    pub reps: usize,
    /// Also write docs/results/exports.md.
    #[arg(long)]
    pub write: bool,
}

/// One export measured with one binary: its peak in bytes, fastest seconds, and the
/// output's length and FNV-1a hash.
#[derive(Clone, Copy)]
struct Measured {
    peak: f64,
    secs: f64,
    len: u64,
    hash: u64,
}

/// Run `cargo xtask bench-exports`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if !Path::new(TIME).exists() {
        bail!("{TIME} (GNU time) is not installed: it measures the peak memory of each export");
    }
    let exe = build_ltl_irl()?;
    let dir = tempfile::tempdir().context("creating a scratch directory")?;
    let task = write_task(dir.path(), args.size)?;
    let task = task.to_str().context("a UTF-8 scratch path")?;
    let exports: [(&str, Vec<&str>); 4] = [
        ("export-problem --case 2", vec!["export-problem", task, "--case", "2"]),
        ("export-problem --case 1", vec!["export-problem", task, "--case", "1"]),
        ("export-drn --policy uniform", vec!["export-drn", task, "--policy", "uniform"]),
        ("export-drn --product-mdp", vec!["export-drn", task, "--product-mdp"]),
    ];
    let mut rows = Vec::new();
    for (name, line) in &exports {
        eprintln!("bench-exports: {name}");
        let mut new = None;
        let mut old = None;
        for _ in 0..args.reps.max(1) {
            if let Some(base) = &args.baseline {
                old = Some(best(old, measure(base, line, dir.path())?));
            }
            new = Some(best(new, measure(&exe, line, dir.path())?));
        }
        rows.push((*name, old, new.expect("at least one run")));
    }
    let table = table(&rows);
    print!("{table}");
    if args.write {
        let path = crate::workspace_root().join("docs/results/exports.md");
        let doc = document(&args, &table);
        crate::ensure_file_contents(&path, &doc, crate::Ensure::Write, "bench-exports --write")?;
    }
    Ok(())
}

/// Builds the release `ltl-irl` (a no-op when it is up to date) and returns its path.
fn build_ltl_irl() -> anyhow::Result<PathBuf> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let root = crate::workspace_root();
    let status = Command::new(&cargo)
        .args(["build", "--release", "-p", "app", "--bin", "ltl-irl"])
        .current_dir(&root)
        .status()
        .with_context(|| format!("running {cargo} build"))?;
    if !status.success() {
        bail!("cargo build --release -p app failed");
    }
    let target = std::env::var_os("CARGO_TARGET_DIR").map_or(root.join("target"), PathBuf::from);
    Ok(target.join("release/ltl-irl"))
}

/// Writes the grid task of size `n` (as `ltl-irl gen-grid --size n --seed 1 --obstacles
/// 0.1` writes it, plus `demonstrations: "demos.ron"`) and one demonstrated step from its
/// first initial state into `dir`; returns the task's path.
fn write_task(dir: &Path, n: usize) -> anyhow::Result<PathBuf> {
    let generated = mdp::GridTaskGen { n, seed: SEED, obstacle_fraction: OBSTACLES }
        .generate()
        .context("generating the grid")?;
    let mut task = generated.task;
    task.demonstrations = Some("demos.ron".into());
    let path = dir.join("grid.ron");
    let text = task.with_learning(irl::LearningSettings::default()).to_ron();
    app::files::write_atomic(&path, &text)?;
    app::files::write_atomic(&dir.join("demos.ron"), "[]\n")?;
    let loaded = irl::Task::load_with(&path, mdp::Demonstrations::Skip)
        .with_context(|| format!("loading {}", path.display()))?;
    let m = &loaded.mdp;
    let s = m.initial().find(|&s| !m.rows(s).is_empty()).context("an initial state with moves")?;
    let r = m.rows(s).start;
    let (cols, probs) = m.transitions(r);
    let next = cols.iter().zip(probs).find(|(_, p)| **p > 0.0).context("a successor")?.0;
    let demos = format!(
        "[(name: \"step\", states: [{:?}, {:?}], actions: [{:?}])]\n",
        m.state_name(s),
        m.state_name(*next as usize),
        m.action_names()[m.row_action(r).idx()]
    );
    app::files::write_atomic(&dir.join("demos.ron"), &demos)?;
    Ok(path)
}

/// Runs `exe line… --output FILE --quiet` under GNU time and reads its peak and seconds,
/// and the output's length and hash.
fn measure(exe: &Path, line: &[&str], dir: &Path) -> anyhow::Result<Measured> {
    let out_path = dir.join("out");
    let out = Command::new(TIME)
        .args(["-f", "%M %e"])
        .arg(exe)
        .args(line)
        .arg("--output")
        .arg(&out_path)
        .arg("--quiet")
        .output()
        .with_context(|| format!("running {} {line:?}", exe.display()))?;
    let stderr = String::from_utf8_lossy(&out.stderr);
    if !out.status.success() {
        bail!("{} {line:?} failed: {stderr}", exe.display());
    }
    let last = stderr.lines().last().unwrap_or_default();
    let mut fields = last.split_whitespace().map(str::parse::<f64>);
    let (Some(Ok(kb)), Some(Ok(secs))) = (fields.next(), fields.next()) else {
        bail!("cannot read the peak and seconds from {TIME}'s {last:?}");
    };
    let (len, hash) = fnv1a(&out_path)?;
    std::fs::remove_file(&out_path).ok();
    Ok(Measured { peak: kb * 1024.0, secs, len, hash })
}

/// The fastest of two runs of one export, with the higher peak; the same bytes or an error.
fn best(a: Option<Measured>, b: Measured) -> Measured {
    match a {
        None => b,
        Some(a) => Measured {
            peak: a.peak.max(b.peak),
            secs: a.secs.min(b.secs),
            len: a.len,
            hash: if (a.len, a.hash) == (b.len, b.hash) { a.hash } else { 0 },
        },
    }
}

/// Length and 64-bit FNV-1a hash of a file, read in chunks.
fn fnv1a(path: &Path) -> anyhow::Result<(u64, u64)> {
    let mut file =
        std::fs::File::open(path).with_context(|| format!("opening {}", path.display()))?;
    let (mut len, mut hash) = (0u64, app::files::FNV1A_BASIS);
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let n = file.read(&mut buf).with_context(|| format!("reading {}", path.display()))?;
        if n == 0 {
            return Ok((len, hash));
        }
        len += n as u64;
        hash = app::files::fnv1a_continue(hash, &buf[..n]);
    }
}

fn table(rows: &[(&str, Option<Measured>, Measured)]) -> String {
    let mut s = String::new();
    let with_base = rows.iter().any(|r| r.1.is_some());
    if with_base {
        s.push_str(
            "| export | output | peak, baseline | peak | seconds, baseline | seconds | speed-up | same bytes |\n\
             |---|---:|---:|---:|---:|---:|---:|---|\n",
        );
    } else {
        s.push_str("| export | output | peak | seconds |\n|---|---:|---:|---:|\n");
    }
    for (name, old, new) in rows {
        let _ = match old {
            Some(old) => writeln!(
                s,
                "| `{name}` | {} | {} | {} | {:.2} s | {:.2} s | {:.1}× | {} |",
                mb(new.len as f64),
                mb(old.peak),
                mb(new.peak),
                old.secs,
                new.secs,
                old.secs / new.secs,
                if old.len == new.len && old.hash == new.hash && new.hash != 0 {
                    "yes"
                } else {
                    "**no**"
                }
            ),
            None => writeln!(
                s,
                "| `{name}` | {} | {} | {:.2} s |",
                mb(new.len as f64),
                mb(new.peak),
                new.secs
            ),
        };
    }
    s
}

fn mb(bytes: f64) -> String {
    format!("{:.0} MB", bytes / 1e6)
}

fn document(args: &Args, table: &str) -> String {
    let baseline = if args.baseline.is_some() { " --baseline OLD-LTL-IRL" } else { "" };
    format!(
        "# Streaming exports\n\n\
         Written by `cargo xtask bench-exports --size {n}{baseline} --reps {reps} --write` (see \
         `xtask/src/bench_exports.rs`); the figures are of the machine it last ran on. The task \
         is `ltl-irl gen-grid --size {n} --seed {SEED} --obstacles {OBSTACLES}` with one \
         demonstrated step (from its first initial state) added. Each export runs as a child \
         process under GNU time: \"peak\" is its maximum resident set size, \"seconds\" its \
         wall-clock time (fastest of {reps} runs), \"output\" the size of the file written. \
         The baseline is the release `ltl-irl` of commit e798533 (main before issue 21 item 4: \
         the whole JSON document as a `serde_json::Value` and the DRN text as one `String`, \
         then written), run alternately with this build; \"speed-up\" is baseline seconds over \
         these seconds, and \"same bytes\" compares the two outputs' length and FNV-1a hash \
         (`crates/app/tests/exports.rs` pins the bytes on the fixtures as well).\n\n\
         Where the baseline's peak went: `export-problem` built the document as a \
         `serde_json::Value` (a map with string keys per state, row, transition and feature \
         entry) and then its pretty text, and `export-drn` the DRN text. Both now write while \
         they read the model, through a 64 KiB buffer into the temporary file; what remains \
         of the peak is the model the export reads (the product, the features and the \
         demonstration counts of the case's learner, or the product and the policy). The \
         DRN exports' seconds are mostly the product's construction, which both builds \
         share: their ratio moves around 1 from one run of this command to the next.\n\n\
         To rerun the comparison, build the baseline in a directory of its own and pass it:\n\n\
         ```sh\n\
         mkdir /tmp/old && git archive e798533 | tar -x -C /tmp/old\n\
         cargo build --release -p app --manifest-path /tmp/old/Cargo.toml\n\
         cargo xtask bench-exports --size {n} --baseline /tmp/old/target/release/ltl-irl --write\n\
         ```\n\n{table}",
        n = args.size,
        reps = args.reps,
    )
}
