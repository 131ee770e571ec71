//! `cargo xtask bench-guards [--runs 1] [--limit 600] [--write]`: `ltl-irl dfa --format
//! hoa` end to end with its two guard forms, sums of products (`--guards sop`, the
//! default) and factored guards (`--guards factored`), on families of formulas: seconds,
//! peak memory and bytes written, or why the run failed (the output budget, at its
//! default 2^26 entries). Printed as a markdown table and, with `--write`, committed to
//! `docs/results/bench-guards.md`.
//!
//! Families:
//! * `(F p0a | F p0b) & … & (F p(N−1)a | F p(N−1)b)`: N independent pairs whose APs are
//!   adjacent in the AP order (names sort pair by pair). The edge that sees pairs J needs
//!   2^|J| cubes, about 4^N literals in all; factored, each pair is one factor of two
//!   literals, 4N·3^(N−1) literals.
//! * `(F p0 | F q0) & … & (F p(N−1) | F q(N−1))`: the same automaton with the pairs
//!   apart in the AP order (all `p`s sort before all `q`s). The automaton's decision
//!   diagrams test the APs in that order and are exponential in N; factored guards test
//!   them in the formula's order of appearance (the diagram of a state converted first),
//!   where each pair is together again.
//! * `F p1 & … & F pN`: every guard one cube, the same bytes in both forms.
//! * the paper's formula.
//!
//! Each run is the release binary beside this one as a process under `/usr/bin/time`
//! (its peak resident memory), with its wall time measured here; the two forms are run
//! alternately, `--runs` times each, the fastest kept.

use anyhow::{Context, bail};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

/// Arguments of `bench-guards`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Runs of each form per formula (alternated; the fastest counts).
    #[arg(long, default_value_t = 1)]
    pub runs: usize,
    /// Seconds after which a run is stopped and reported as over the limit.
    #[arg(long, default_value_t = 600)]
    pub limit: u64,
    /// Also write docs/results/bench-guards.md.
    #[arg(long)]
    pub write: bool,
}

/// One formula's case: family, N, formula.
type Case = (&'static str, usize, String);

/// `(F p0a | F p0b) & …`, `n` pairs adjacent in the AP order.
fn pairs_adjacent(n: usize) -> String {
    (0..n).map(|i| format!("(F p{i:02}a | F p{i:02}b)")).collect::<Vec<_>>().join(" & ")
}

/// `(F p0 | F q0) & …`, `n` pairs apart in the AP order.
fn pairs_apart(n: usize) -> String {
    (0..n).map(|i| format!("(F p{i} | F q{i})")).collect::<Vec<_>>().join(" & ")
}

fn cases() -> Vec<Case> {
    let mut out: Vec<Case> = Vec::new();
    for n in [6, 8, 10, 12, 13] {
        out.push(("(F p0a | F p0b) & … (N pairs, adjacent APs)", n, pairs_adjacent(n)));
    }
    for n in [6, 8, 10, 12, 13] {
        out.push(("(F p0 | F q0) & … (N pairs, APs apart)", n, pairs_apart(n)));
    }
    for n in [10, 13] {
        out.push(("F p1 & … & F pN", n, crate::bench_ltl::conjunction(n)));
    }
    out.push(("the paper's formula", 1, "(r | y) | ((!r U y) & (!y U g1) & (!y U g2))".into()));
    out
}

/// One run: wall seconds, peak resident bytes (unless it was stopped), and what it wrote
/// or why it failed.
#[derive(Clone)]
struct Run {
    secs: f64,
    peak: Option<f64>,
    out: Result<Written, String>,
}

/// What a run wrote: bytes, the automaton's states, the FNV-1a hash of the bytes.
#[derive(Clone, Copy)]
struct Written {
    bytes: u64,
    states: u64,
    hash: u64,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let exe = std::env::current_exe().context("finding the xtask binary")?;
    let ltl_irl = exe.with_file_name("ltl-irl");
    if !ltl_irl.is_file() {
        bail!("{} is missing: run `cargo build --release -p app` first", ltl_irl.display());
    }
    if !Path::new("/usr/bin/time").exists() {
        bail!("/usr/bin/time (GNU time) is not installed: it measures each run's peak memory");
    }
    let dir = tempfile::tempdir().context("creating a scratch directory")?;
    let out = dir.path().join("dfa.hoa");
    let limit = Duration::from_secs(args.limit);
    let mut rows = Vec::new();
    for (family, n, f) in cases() {
        eprintln!("bench-guards: {family}, N = {n}");
        let mut sop: Option<Run> = None;
        let mut factored: Option<Run> = None;
        for _ in 0..args.runs.max(1) {
            for (form, best) in [("sop", &mut sop), ("factored", &mut factored)] {
                let r = one(&ltl_irl, &f, form, &out, limit);
                *best = Some(match best.take() {
                    // The fastest run that wrote, else the fastest failure.
                    Some(a) if a.out.is_ok() != r.out.is_ok() => {
                        if a.out.is_ok() {
                            a
                        } else {
                            r
                        }
                    }
                    Some(a) if a.secs <= r.secs => a,
                    _ => r,
                });
            }
        }
        rows.push((family, n, sop.context("no run")?, factored.context("no run")?));
    }
    let table = table(&rows);
    print!("{table}");
    if args.write {
        let path: PathBuf = crate::workspace_root().join("docs/results/bench-guards.md");
        crate::ensure_file_contents(
            &path,
            &document(&table, &runs_text(args.runs)),
            crate::Ensure::Write,
            "bench-guards --write",
        )?;
    }
    Ok(())
}

/// `ltl-irl dfa f --format hoa --guards form --output out` under `/usr/bin/time`.
fn one(ltl_irl: &Path, f: &str, form: &str, out: &Path, limit: Duration) -> Run {
    let mut cmd = Command::new("/usr/bin/time");
    cmd.args(["-f", "maxrss-kb %M"]).arg(ltl_irl);
    cmd.args(["--quiet", "dfa", f, "--format", "hoa", "--guards", form, "--output"]).arg(out);
    let (secs, ok, err) = match crate::bench_ltl::run_limited(&mut cmd, limit) {
        Ok((secs, ok, _, err)) => (secs, ok, err),
        Err(e) => return Run { secs: limit.as_secs_f64(), peak: None, out: Err(e) },
    };
    let text = std::fs::read(out).unwrap_or_default();
    let _ = std::fs::remove_file(out);
    let peak = err
        .lines()
        .find_map(|l| l.strip_prefix("maxrss-kb "))
        .and_then(|v| v.trim().parse::<f64>().ok())
        .map(|kb| kb * 1024.0);
    if !ok {
        return Run { secs, peak, out: Err(failure(&err)) };
    }
    let states = String::from_utf8_lossy(&text[..text.len().min(4096)])
        .lines()
        .find_map(|l| l.strip_prefix("States: ").and_then(|s| s.trim().parse().ok()));
    let Some(states) = states else {
        return Run { secs, peak, out: Err("no `States:` line in the HOA".to_string()) };
    };
    let hash = text
        .iter()
        .fold(0xcbf29ce484222325u64, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x100000001b3));
    Run { secs, peak, out: Ok(Written { bytes: text.len() as u64, states, hash }) }
}

/// A failed run for a table cell: the output budget's figure where it was that, else the
/// start of the last line of the error.
fn failure(err: &str) -> String {
    let last = err
        .lines()
        .rfind(|l| !l.starts_with("maxrss-kb") && !l.starts_with("Command"))
        .unwrap_or("failed");
    if let Some(rest) = last.split("output has ").nth(1) {
        let size = rest.split(" entries").next().unwrap_or(rest);
        let size = size.rsplit(", ").next().unwrap_or(size);
        let bound = if rest.starts_with("at least") { "≥ " } else { "" };
        return format!("over --max-output ({bound}{size} entries)");
    }
    let cut: String = last.chars().take(60).collect();
    if cut.len() < last.len() { format!("{cut}…") } else { cut }
}

/// A family, N, and its two forms' runs.
type Row = (&'static str, usize, Run, Run);

fn table(rows: &[Row]) -> String {
    let mut s = String::from(
        "| family | N | states | `--guards sop` | peak RSS | HOA | `--guards factored` | peak \
         RSS | HOA | bytes factored / sop | seconds sop / factored | same bytes |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|\n",
    );
    let mb = |b: f64| format!("{:.1} MB", b / 1e6);
    for (family, n, sop, fac) in rows {
        let states = match (&sop.out, &fac.out) {
            (Ok(w), _) | (_, Ok(w)) => w.states.to_string(),
            _ => "–".to_string(),
        };
        // A failure's time and peak are what its user waited for.
        let cells = |r: &Run| {
            let secs = crate::bench_ltl::secs(r.secs);
            let peak = r.peak.map_or("–".to_string(), mb);
            match &r.out {
                Ok(w) => [secs, peak, mb(w.bytes as f64)],
                Err(e) => [format!("{e}, after {secs}"), peak, "–".to_string()],
            }
        };
        let [s1, s2, s3] = cells(sop);
        let [f1, f2, f3] = cells(fac);
        let (ratio, speed, same) = match (&sop.out, &fac.out) {
            (Ok(a), Ok(b)) => (
                format!("{:.2}", b.bytes as f64 / a.bytes as f64),
                format!("{:.2}", sop.secs / fac.secs),
                if a.hash == b.hash { "yes" } else { "no" }.to_string(),
            ),
            _ => ("–".to_string(), format!("{:.2}", sop.secs / fac.secs), "–".to_string()),
        };
        let family = family.replace('|', "\\|");
        s.push_str(&format!(
            "| {family} | {n} | {states} | {s1} | {s2} | {s3} | {f1} | {f2} | {f3} | {ratio} | \
             {speed} | {same} |\n"
        ));
    }
    s
}

/// How many runs a cell is the fastest of, for the document.
fn runs_text(runs: usize) -> String {
    match runs.max(1) {
        1 => "one run".to_string(),
        n => format!("the fastest of {n}"),
    }
}

fn document(table: &str, runs: &str) -> String {
    format!(
        "# Guard forms of `ltl-irl dfa`\n\n\
         Produced by `cargo xtask bench-guards --write` (release build; the machine's other \
         load is not controlled). Each cell is `ltl-irl dfa FORMULA --format hoa --guards \
         FORM --output FILE` run as a process with its default budgets (`--max-output` \
         2^26 entries): its wall time ({runs}, the two forms alternated), its \
         peak RSS (`/usr/bin/time`) and the bytes written, or why it failed. \"same bytes\" \
         says whether both forms wrote the same file. See `xtask/src/bench_guards.rs` for \
         the families: a sum of products of the pair families needs 2^|J| cubes for the \
         edge that sees pairs J (about 4^N literals in all), a factored guard a factor of \
         two literals per pair (4N·3^(N−1) literals), whether a pair's APs are adjacent \
         in the AP order or apart (factored guards test the APs in the formula's order of \
         appearance).\n\n{table}"
    )
}
