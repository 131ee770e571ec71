//! `cargo xtask bench-ltl [--write]`: seconds and peak memory of the DFA construction
//! (`ltl::Dfa::build`, full alphabet) and of `ltl-irl dfa` end to end (the release
//! binary beside this one, run as a process writing HOA and then JSON to a file) on
//! families of formulas, beside MONA's time for the same formula when `mona` is
//! installed (Debian's `mona` package), printed as a markdown table and, with `--write`,
//! committed to `docs/results/bench-ltl.md`.
//!
//! Families (the sizes of issues 17, 21 and 32):
//! * `F p1 & … & F pN`, N = 8, 10, 12, 13: 2^N states over 2^N letters;
//! * the X-chain `(X a | X X b) & (X³ a | X⁴ b) & …` of n conjuncts (minimal DFA 3n + 2
//!   states over two propositions);
//! * the chain `a0 U a1 U … ` of N operands over four propositions `a(i mod 4)`;
//! * the nesting `F(a0 & F(a1 & … F a(d−1 mod 4)))` of depth d;
//! * response patterns `G(p1 -> F q1) & … & G(pN -> F qN)` under LTLf.
//!
//! Each formula is built in a child process (this binary re-invoked with the hidden
//! `--one FORMULA`), so its peak resident memory (VmHWM of /proc/self/status) is its own;
//! the child times the fastest of up to three builds. `ltl-irl dfa` is run under
//! `/usr/bin/time` for its peak resident memory, its wall time measured here. MONA gets the formula's standard
//! first-order translation over finite words (LTLf → WS1S in `m2l-str` mode, De Giacomo
//! and Vardi, IJCAI 2013). MONA's whole run is `mona -q -u -w` on that file with its
//! automaton written to a file, as ltlf2dfa invokes it (parsing, code generation,
//! construction and the automaton written out: the same job as `ltl-irl dfa`), and the
//! targets compare with it; beside it, `mona -s` (statistics only, no automaton
//! printed) with, in brackets, the "Total automaton construction time" it prints
//! (centisecond resolution).
//! MONA builds the automaton of the formula's satisfying finite words, which for these
//! families has the states of our good-prefix automaton plus MONA's initial state.

use anyhow::{Context, bail};
use ltl::{BuildOptions, Dfa, Formula};
use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

/// Arguments of `bench-ltl`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Also write docs/results/bench-ltl.md.
    #[arg(long)]
    pub write: bool,
    /// Seconds after which a MONA run, a construction or an `ltl-irl dfa` run is stopped
    /// and reported as over the limit.
    #[arg(long, default_value_t = 120)]
    pub mona_timeout: u64,
    /// Another build of this binary (another version of the `ltl` crate, say) whose
    /// construction is timed too, alternating with this one's, in its own column.
    #[arg(long)]
    pub other: Option<PathBuf>,
    /// What the `--other` build is, for the document.
    #[arg(long, default_value = "another build")]
    pub other_label: String,
    /// Build one formula in this process and print its row (used by the parent).
    #[arg(long, hide = true)]
    pub one: Option<String>,
    /// With `--one`: under LTLf.
    #[arg(long, hide = true)]
    pub ltlf: bool,
}

/// `F p1 & … & F pN`.
pub fn conjunction(n: usize) -> String {
    (1..=n).map(|i| format!("F p{i}")).collect::<Vec<_>>().join(" & ")
}

/// `(X a | X X b) & (X X X a | X X X X b) & …`, `n` conjuncts: conjunct i is
/// `X^(2i−1) a | X^(2i) b`.
pub fn x_chain(n: usize) -> String {
    let x = |k: usize| "X ".repeat(k);
    (1..=n).map(|i| format!("({}a | {}b)", x(2 * i - 1), x(2 * i))).collect::<Vec<_>>().join(" & ")
}

/// `G(p1 -> F q1) & … & G(pN -> F qN)`, read under LTLf.
pub fn responses(n: usize) -> String {
    (1..=n).map(|i| format!("G(p{i} -> F q{i})")).collect::<Vec<_>>().join(" & ")
}

/// `a0 U a1 U …` of `n` operands over `a(i mod 4)`.
pub fn until_chain(n: usize) -> String {
    (0..n).map(|i| format!("a{}", i % 4)).collect::<Vec<_>>().join(" U ")
}

/// `F(a0 & F(a1 & … F a(d−1 mod 4)))`, depth `d`.
pub fn nested_eventually(d: usize) -> String {
    let mut f = format!("a{}", (d - 1) % 4);
    for i in (0..d - 1).rev() {
        f = format!("a{} & F({f})", i % 4);
    }
    format!("F({f})")
}

/// One row: the case, our figures, MONA's.
struct Row {
    family: &'static str,
    size: usize,
    /// Formula length in characters.
    len: usize,
    /// The construction in a child process, or why it failed.
    ours: Result<Child, String>,
    /// The other build's fastest time, when one is given.
    other_seconds: Option<f64>,
    /// `ltl-irl dfa --format hoa` and `--format json` to a file: (wall s, peak bytes).
    hoa: Result<(f64, f64), String>,
    json: Result<(f64, f64), String>,
    /// (wall seconds, construction seconds) of `mona -s`, or why there is none.
    mona: Result<(f64, Option<f64>), String>,
    /// Wall seconds of `mona -w` writing its automaton to a file.
    mona_w: Result<f64, String>,
}

/// One benchmark case: family, size, formula, whether under LTLf.
type Case = (&'static str, usize, String, bool);

fn cases() -> Vec<Case> {
    let mut out: Vec<Case> = Vec::new();
    for n in [8, 10, 12, 13] {
        out.push(("F p1 & … & F pN", n, conjunction(n), false));
    }
    for n in [4, 8, 12, 16, 20, 32] {
        out.push(("X-chain (X a | X X b) & … (N conjuncts)", n, x_chain(n), false));
    }
    for n in [100, 200, 400] {
        out.push(("a0 U a1 U … (N operands)", n, until_chain(n), false));
    }
    for d in [100, 200, 300] {
        out.push(("F(a0 & F(a1 & …)) (depth N)", d, nested_eventually(d), false));
    }
    for n in [2, 4, 6] {
        out.push(("G(p1 -> F q1) & … (N conjuncts, LTLf)", n, responses(n), true));
    }
    out
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if let Some(f) = &args.one {
        let (states, seconds) = one(f, args.ltlf)?;
        println!("{states} {seconds:e} {}", crate::peak_rss());
        return Ok(());
    }
    let exe = std::env::current_exe().context("finding the xtask binary")?;
    let ltl_irl = exe.with_file_name("ltl-irl");
    if !ltl_irl.is_file() {
        bail!("{} is missing: run `cargo build --release -p app` first", ltl_irl.display());
    }
    let limit = Duration::from_secs(args.mona_timeout);
    let mona = mona_version();
    let dir = tempfile::tempdir().context("creating a temporary directory for MONA")?;
    let mut rows = Vec::new();
    for (family, size, f, ltlf) in cases() {
        eprintln!("bench-ltl: {family}, N = {size}");
        // Two runs of each build, alternated, when there is another build.
        let mut ours: Option<Result<Child, String>> = None;
        let mut other: Option<Child> = None;
        for _ in 0..if args.other.is_some() { 2 } else { 1 } {
            let c = child(&exe, &f, ltlf, limit);
            ours = Some(match (ours, c) {
                (Some(Ok(o)), Ok(c)) => Ok(o.best(c)),
                (_, c) => c,
            });
            if let Some(path) = &args.other {
                if let Ok(c) = child(path, &f, ltlf, limit) {
                    other = Some(match other {
                        Some(o) => o.best(c),
                        None => c,
                    });
                }
            }
        }
        let ours = ours.context("no run")?;
        let out = dir.path().join("dfa.out");
        let hoa = end_to_end(&ltl_irl, &f, ltlf, "hoa", &out, limit);
        let json = end_to_end(&ltl_irl, &f, ltlf, "json", &out, limit);
        let (mona_row, mona_w) = match &mona {
            Some(_) => (run_mona(&f, dir.path(), limit), run_mona_writing(&f, dir.path(), limit)),
            None => (Err("not installed".to_string()), Err("not installed".to_string())),
        };
        rows.push(Row {
            family,
            size,
            len: f.chars().count(),
            ours,
            other_seconds: other.map(|o| o.seconds),
            hoa,
            json,
            mona: mona_row,
            mona_w,
        });
    }
    let table = table(&rows, mona.as_deref()) + &targets(&rows);
    print!("{table}");
    if args.write {
        let path: PathBuf = crate::workspace_root().join("docs/results/bench-ltl.md");
        let command = match &args.other {
            None => "cargo xtask bench-ltl --write".to_string(),
            Some(p) => format!(
                "cargo xtask bench-ltl --other {} --other-label \"{}\" --write",
                p.display(),
                args.other_label
            ),
        };
        crate::ensure_file_contents(
            &path,
            &document(&table, &command, args.other.as_ref().map(|_| args.other_label.as_str())),
            crate::Ensure::Write,
            "bench-ltl --write",
        )?;
    }
    Ok(())
}

/// What a child process reports.
struct Child {
    states: usize,
    seconds: f64,
    peak: f64,
}

impl Child {
    fn best(self, other: Child) -> Child {
        if other.seconds < self.seconds { other } else { self }
    }
}

/// Runs `cmd` in its own process group, stopped (the whole group) after `limit`:
/// (wall seconds, success, stdout, stderr).
pub(crate) fn run_limited(
    cmd: &mut Command,
    limit: Duration,
) -> Result<(f64, bool, String, String), String> {
    use std::os::unix::process::CommandExt;
    let t = Instant::now();
    let mut child = cmd
        .process_group(0)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .map_err(|e| e.to_string())?;
    // Read the pipes on threads so a large output cannot block the child.
    let read = |pipe: Option<Box<dyn std::io::Read + Send>>| {
        std::thread::spawn(move || {
            let mut s = String::new();
            if let Some(mut p) = pipe {
                let _ = p.read_to_string(&mut s);
            }
            s
        })
    };
    let out = read(child.stdout.take().map(|p| Box::new(p) as Box<dyn std::io::Read + Send>));
    let err = read(child.stderr.take().map(|p| Box::new(p) as Box<dyn std::io::Read + Send>));
    loop {
        match child.try_wait().map_err(|e| e.to_string())? {
            Some(status) => {
                let wall = t.elapsed().as_secs_f64();
                let (out, err) = (out.join().unwrap_or_default(), err.join().unwrap_or_default());
                return Ok((wall, status.success(), out, err));
            }
            None if t.elapsed() > limit => {
                // `--`: procps' kill reads `-PID` without it as a signal name, kills nothing,
                // and the wait below then never returns.
                let group = format!("-{}", child.id());
                let _ = Command::new("kill").args(["-KILL", "--", &group]).status();
                let _ = child.wait();
                return Err(format!("over {} s", limit.as_secs()));
            }
            None => std::thread::sleep(Duration::from_millis(2)),
        }
    }
}

/// Runs `exe bench-ltl --one f` and reads its report, or says why it failed.
fn child(exe: &std::path::Path, f: &str, ltlf: bool, limit: Duration) -> Result<Child, String> {
    let mut cmd = Command::new(exe);
    cmd.args(["bench-ltl", "--one", f]);
    if ltlf {
        cmd.arg("--ltlf");
    }
    let (_, ok, text, err) = run_limited(&mut cmd, limit)?;
    if !ok {
        return Err(err.lines().last().unwrap_or("failed").to_string());
    }
    let fields: Vec<&str> = text.split_whitespace().collect();
    let [states, seconds, peak] = fields[..] else {
        return Err(format!("unexpected output of {}: {text:?}", exe.display()));
    };
    let num = |x: &str| x.parse::<f64>().map_err(|e| e.to_string());
    Ok(Child {
        states: states.parse().map_err(|e: std::num::ParseIntError| e.to_string())?,
        seconds: num(seconds)?,
        peak: num(peak)?,
    })
}

/// Builds `f` up to three times (while under 2 s in all) with the default budget, that
/// of `ltl-irl dfa`: (states, fastest s).
fn one(f: &str, ltlf: bool) -> anyhow::Result<(usize, f64)> {
    let semantics = if ltlf { ltl::Semantics::Finite } else { ltl::Semantics::CoSafe };
    let opts = BuildOptions::default();
    let mut best = f64::INFINITY;
    let mut spent = 0.0;
    let mut states = 0;
    for _ in 0..3 {
        let t = Instant::now();
        let dfa = Dfa::build_as(f, semantics, &opts)
            .map_err(|e| anyhow::anyhow!("{}", short_error(&e.to_string())))?;
        let s = t.elapsed().as_secs_f64();
        states = dfa.n_states();
        drop(dfa);
        best = best.min(s);
        spent += s;
        if spent > 2.0 {
            break;
        }
    }
    Ok((states, best))
}

/// The start of an error message, for a table cell.
fn short_error(e: &str) -> String {
    let e = e.lines().last().unwrap_or(e);
    let cut: String = e.chars().take(60).collect();
    if cut.len() < e.len() { format!("{cut}…") } else { cut }
}

/// `ltl-irl dfa f --format FORMAT --output out` under `/usr/bin/time`, with the default
/// budget: (wall seconds, peak resident bytes), or why it failed.
fn end_to_end(
    ltl_irl: &std::path::Path,
    f: &str,
    ltlf: bool,
    format: &str,
    out: &std::path::Path,
    limit: Duration,
) -> Result<(f64, f64), String> {
    let mut cmd = Command::new("/usr/bin/time");
    cmd.args(["-f", "maxrss-kb %M"]).arg(ltl_irl).args(["--quiet", "dfa", f, "--format", format]);
    cmd.arg("--output").arg(out);
    if ltlf {
        cmd.args(["--semantics", "ltlf"]);
    }
    let (wall, ok, _, err) = run_limited(&mut cmd, limit)?;
    let _ = std::fs::remove_file(out);
    if !ok {
        let why = err.lines().rfind(|l| !l.starts_with("maxrss-kb") && !l.starts_with("Command"));
        return Err(short_error(why.unwrap_or("failed")));
    }
    let kb = err
        .lines()
        .find_map(|l| l.strip_prefix("maxrss-kb "))
        .and_then(|v| v.trim().parse::<f64>().ok())
        .ok_or_else(|| format!("no peak from /usr/bin/time: {err:?}"))?;
    Ok((wall, kb * 1024.0))
}

/// `mona`'s version line, `None` when it does not run.
fn mona_version() -> Option<String> {
    // `mona` without a file prints its banner and usage and exits non-zero.
    let out = Command::new("mona").output().ok()?;
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    text.lines().find(|l| l.starts_with("MONA v")).map(str::to_string)
}

/// Runs `mona -s` on the translation of `f`: (wall seconds, construction seconds it
/// printed).
fn run_mona(f: &str, dir: &std::path::Path, limit: Duration) -> Result<(f64, Option<f64>), String> {
    let path = mona_file(f, dir)?;
    let (wall, ok, text, _) = run_limited(Command::new("mona").arg("-s").arg(&path), limit)?;
    if !ok {
        return Err("mona failed".to_string());
    }
    Ok((wall, construction_time(&text)))
}

/// `mona -q -u -w` (ltlf2dfa's invocation) on the translation of `f`, its automaton
/// written to a file (stdout redirected by a shell): wall seconds.
fn run_mona_writing(f: &str, dir: &std::path::Path, limit: Duration) -> Result<f64, String> {
    let path = mona_file(f, dir)?;
    let out = dir.join("mona.out");
    let script = format!("exec mona -q -u -w '{}' > '{}'", path.display(), out.display());
    let (wall, ok, _, _) = run_limited(Command::new("sh").args(["-c", &script]), limit)?;
    let _ = std::fs::remove_file(&out);
    if !ok {
        return Err("mona failed".to_string());
    }
    Ok(wall)
}

/// Writes the WS1S translation of `f` to `dir/formula.mona`.
fn mona_file(f: &str, dir: &std::path::Path) -> Result<PathBuf, String> {
    let parsed = ltl::parse(f).map_err(|e| e.to_string())?;
    let path = dir.join("formula.mona");
    app::files::write_atomic(&path, &mona_program(&parsed)).map_err(|e| format!("{e:#}"))?;
    Ok(path)
}

/// Seconds of MONA's "Total automaton construction time: HH:MM:SS.cc" line.
fn construction_time(text: &str) -> Option<f64> {
    let t = text.lines().find_map(|l| l.strip_prefix("Total automaton construction time:"))?;
    let parts: Vec<f64> = t.trim().split(':').map(|p| p.parse().ok()).collect::<Option<_>>()?;
    match parts[..] {
        [h, m, s] => Some(h * 3600.0 + m * 60.0 + s),
        _ => None,
    }
}

/// The WS1S (M2L-Str) program whose models are the finite words satisfying `f` from
/// position 0: one second-order variable per proposition (the positions where it holds).
pub fn mona_program(f: &Formula) -> String {
    let vars: Vec<String> = f.aps().iter().map(|a| mona_var(a)).collect();
    let mut fresh = 0;
    let body = fol(f, "0", &mut fresh);
    let decl = if vars.is_empty() { String::new() } else { format!("var2 {};\n", vars.join(", ")) };
    format!("m2l-str;\n{decl}{body};\n")
}

fn mona_var(ap: &str) -> String {
    let clean: String =
        ap.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '_' }).collect();
    format!("P_{clean}")
}

/// The first-order translation of `f` at position `x` (De Giacomo and Vardi's fol).
fn fol(f: &Formula, x: &str, fresh: &mut usize) -> String {
    let mut var = || {
        *fresh += 1;
        format!("v{fresh}")
    };
    match f {
        Formula::True => "true".to_string(),
        Formula::False => "false".to_string(),
        Formula::Ap(a) => format!("{x} in {}", mona_var(a)),
        Formula::Not(a) => format!("~({})", fol(a, x, fresh)),
        Formula::And(a, b) => format!("({} & {})", fol(a, x, fresh), fol(b, x, fresh)),
        Formula::Or(a, b) => format!("({} | {})", fol(a, x, fresh), fol(b, x, fresh)),
        Formula::Implies(a, b) => format!("({} => {})", fol(a, x, fresh), fol(b, x, fresh)),
        Formula::Equiv(a, b) => format!("({} <=> {})", fol(a, x, fresh), fol(b, x, fresh)),
        Formula::Xor(a, b) => format!("~({} <=> {})", fol(a, x, fresh), fol(b, x, fresh)),
        Formula::Next(a) => {
            let y = var();
            format!("(ex1 {y}: {y} = {x} + 1 & {})", fol(a, &y, fresh))
        }
        Formula::Finally(a) => {
            let y = var();
            format!("(ex1 {y}: {x} <= {y} & {})", fol(a, &y, fresh))
        }
        Formula::Globally(a) => {
            let y = var();
            format!("(all1 {y}: {x} <= {y} => {})", fol(a, &y, fresh))
        }
        Formula::Until(a, b) => {
            let (y, z) = (var(), var());
            let (fb, fa) = (fol(b, &y, fresh), fol(a, &z, fresh));
            format!("(ex1 {y}: {x} <= {y} & {fb} & (all1 {z}: {x} <= {z} & {z} < {y} => {fa}))")
        }
        Formula::Release(a, b) => {
            let g = Formula::Until(
                Box::new(Formula::Not(a.clone())),
                Box::new(Formula::Not(b.clone())),
            );
            format!("~({})", fol(&g, x, fresh))
        }
        Formula::WeakUntil(a, b) => {
            let u = Formula::Until(a.clone(), b.clone());
            let g = Formula::Globally(a.clone());
            format!("({} | {})", fol(&u, x, fresh), fol(&g, x, fresh))
        }
        Formula::StrongRelease(a, b) => {
            let both = Formula::And(a.clone(), b.clone());
            fol(&Formula::Until(b.clone(), Box::new(both)), x, fresh)
        }
    }
}

pub(crate) fn secs(s: f64) -> String {
    if s >= 10.0 {
        format!("{s:.1} s")
    } else if s >= 0.1 {
        format!("{s:.2} s")
    } else {
        format!("{:.2} ms", s * 1e3)
    }
}

fn table(rows: &[Row], mona: Option<&str>) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let other = rows.iter().any(|r| r.other_seconds.is_some());
    let _ = writeln!(
        s,
        "| family | N | length | states | construction | µs per length × state | peak RSS | `dfa --format hoa` | peak RSS | `dfa --format json` | peak RSS | MONA -q -u -w to a file | MONA -s (construction) | hoa / MONA -w | json / MONA -w | hoa / MONA -s |{}",
        if other { " other build | other / ours |" } else { "" }
    );
    let _ = writeln!(
        s,
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|{}",
        if other { "---:|---:|" } else { "" }
    );
    let mb = |b: f64| format!("{:.1} MB", b / 1e6);
    for r in rows {
        let (states, cons, per, peak) = match &r.ours {
            Ok(c) => (
                c.states.to_string(),
                secs(c.seconds),
                format!("{:.3}", c.seconds * 1e6 / (r.len as f64 * c.states as f64)),
                mb(c.peak),
            ),
            Err(why) => ("–".to_string(), why.clone(), "–".to_string(), "–".to_string()),
        };
        let run = |x: &Result<(f64, f64), String>| match x {
            Ok((w, p)) => (secs(*w), mb(*p)),
            Err(why) => (why.clone(), "–".to_string()),
        };
        let ((hoa, hoa_rss), (json, json_rss)) = (run(&r.hoa), run(&r.json));
        let mona_col = match &r.mona {
            Ok((wall, cons)) => format!(
                "{} ({})",
                secs(*wall),
                cons.map_or("?".to_string(), |c| format!("{c:.2} s"))
            ),
            Err(why) => why.clone(),
        };
        let mona_w = match &r.mona_w {
            Ok(w) => secs(*w),
            Err(why) => why.clone(),
        };
        let ratio = |x: &Result<(f64, f64), String>, m: Result<f64, &String>| match (x, m) {
            (Ok((w, _)), Ok(m)) => format!("{:.2}", w / m),
            _ => "–".to_string(),
        };
        let (by_w, by_s) = (r.mona_w.as_ref().copied(), r.mona.as_ref().map(|m| m.0));
        let _ = writeln!(
            s,
            "| {} | {} | {} | {states} | {cons} | {per} | {peak} | {hoa} | {hoa_rss} | {json} | {json_rss} | {mona_w} | {mona_col} | {} | {} | {} |",
            // A family's name may hold `|`, which would end a cell.
            r.family.replace('|', "\\|"),
            r.size,
            r.len,
            ratio(&r.hoa, by_w),
            ratio(&r.json, by_w),
            ratio(&r.hoa, by_s),
        );
        if let (Some(o), Ok(c)) = (r.other_seconds, &r.ours) {
            s.pop();
            let _ = writeln!(s, " {} | {:.3} |", secs(o), o / c.seconds);
        }
    }
    s.push('\n');
    match mona {
        Some(v) => {
            let _ = writeln!(
                s,
                "MONA: {v}, run as `mona -q -u -w` (its whole run: the automaton built and written to a file, as ltlf2dfa runs it) and as `mona -s` (statistics, no automaton printed) on the WS1S translation. The targets compare with the whole run."
            );
        }
        None => {
            let _ = writeln!(
                s,
                "MONA is not installed here (`apt-get install mona`), so its columns are empty."
            );
        }
    }
    s
}

/// The issues' targets, checked on the rows.
fn targets(rows: &[Row]) -> String {
    use std::fmt::Write;
    let mut s = String::from("\nTargets:\n");
    let find =
        |family: &str, n: usize| rows.iter().find(|r| r.family.starts_with(family) && r.size == n);
    let within = |x: &Result<(f64, f64), String>, r: &Row, rss: f64| -> String {
        match (x, &r.mona_w, &r.mona) {
            (Ok((w, p)), Ok(mw), ms) => {
                let ms = ms.as_ref().map_or(f64::NAN, |v| v.0);
                let ok = *w <= *mw && *p < rss;
                format!(
                    "{} ({:.2} × MONA's whole run `mona -q -u -w`, {:.2} × `mona -s`), {:.1} MB: {}",
                    secs(*w),
                    w / mw,
                    w / ms,
                    p / 1e6,
                    if ok { "met" } else { "missed" }
                )
            }
            (Err(why), _, _) => format!("failed ({why}): missed"),
            (_, Err(why), _) => format!("no MONA time ({why})"),
        }
    };
    for n in [10, 12, 13] {
        if let Some(r) = find("F p1", n) {
            let rss = if n == 13 { 200e6 } else { f64::INFINITY };
            let _ = writeln!(
                s,
                "- `F p1 & … & F p{n}` end to end within MONA's whole run{}: HOA {}; JSON {};",
                if n == 13 { " and under 200 MB" } else { "" },
                within(&r.hoa, r, rss),
                within(&r.json, r, rss)
            );
        }
    }
    for n in [12, 16, 20, 32] {
        if let Some(r) = find("X-chain", n) {
            let states = r.ours.as_ref().map_or("–".to_string(), |c| c.states.to_string());
            let _ = writeln!(
                s,
                "- X-chain, n = {n} ({states} states, 3n + 2 = {}): `dfa --format json` within MONA's whole run and under 100 MB: {};",
                3 * n + 2,
                within(&r.json, r, 100e6)
            );
        }
    }
    for family in ["a0 U", "F(a0"] {
        let fam: Vec<(&Row, &Child)> = rows
            .iter()
            .filter(|r| r.family.starts_with(family))
            .filter_map(|r| r.ours.as_ref().ok().map(|c| (r, c)))
            .collect();
        if let (Some(a), Some(b)) = (fam.first(), fam.last()) {
            let per = |(r, c): &(&Row, &Child)| c.seconds / (r.len as f64 * c.states as f64);
            let _ = writeln!(
                s,
                "- {} linear in size × states: time per length × state at N = {} is {:.2} × that at N = {} (size × states {:.1} × larger);",
                a.0.family,
                b.0.size,
                per(b) / per(a),
                a.0.size,
                (b.0.len * b.1.states) as f64 / (a.0.len * a.1.states) as f64
            );
        }
    }
    s
}

fn document(table: &str, command: &str, other: Option<&str>) -> String {
    let other = other.map_or(String::new(), |o| format!(" The other build here: {o}."));
    format!(
        "# DFA construction against MONA\n\n\
         Produced by `{command}` (release build, one run; the machine's \
         other load is not controlled). \"construction\" is the fastest of up to three \
         `ltl::Dfa::build` calls over the full alphabet in a fresh process (a failure's \
         message instead), \"peak RSS\" beside it that process's VmHWM, \"µs per length × \
         state\" its time divided by the formula's length in characters times the DFA's \
         states (flat when the cost is linear in size × states). \"`dfa --format hoa`\" \
         and \"`dfa --format json`\" are the wall time and peak RSS (`/usr/bin/time`) of the \
         release binary `ltl-irl dfa FORMULA --format … --output FILE` run as a process \
         with its default budget: parsing, construction, the output budget's check and \
         the streamed file. MONA's columns are the wall times of its whole run, `mona -q \
         -u -w` writing its automaton to a file as ltlf2dfa invokes it (the same job as \
         `ltl-irl dfa`; the targets compare with it), and of `mona -s` (statistics only, \
         no automaton printed; with the automaton construction time MONA prints in \
         brackets), on the formula's first-order translation (LTLf → WS1S, `m2l-str`); \
         the ratios divide by each. MONA builds \
         the automaton of the formula's satisfying finite words, which for the co-safe \
         families has the states of our good-prefix automaton plus MONA's initial state. \
         \"other build\", when present, is the construction of the binary given to \
         `--other`, each build run twice, alternated, fastest kept.{other} See \
         `xtask/src/bench_ltl.rs`.\n\n{table}"
    )
}
