//! `cargo xtask bench-ltl [--write]`: seconds and peak memory of the DFA construction
//! (`ltl::Dfa::build`, full alphabet) on three families of formulas, beside MONA's time
//! for the same formula when `mona` is installed (Debian's `mona` package), printed as a
//! markdown table and, with `--write`, committed to `docs/results/bench-ltl.md`.
//!
//! Families (the sizes of issues 17 and 21):
//! * `F p1 & … & F pN`, N = 8, 10, 12: 2^N states over 2^N letters;
//! * the chain `a0 U a1 U … ` of N operands over four propositions `a(i mod 4)`;
//! * the nesting `F(a0 & F(a1 & … F a(d−1 mod 4)))` of depth d.
//!
//! Each formula is built in a child process (this binary re-invoked with the hidden
//! `--one FORMULA`), so its peak resident memory (VmHWM of /proc/self/status) is its own;
//! the child times the fastest of up to three builds. MONA gets the formula's standard
//! first-order translation over finite words (LTLf → WS1S in `m2l-str` mode, De Giacomo
//! and Vardi, IJCAI 2013), and its column is the wall time of `mona -s` on that file
//! (parsing, code generation, automaton construction and analysis) and, in brackets,
//! the "Total automaton construction time" it prints (`-s`, centisecond resolution).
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
    /// Seconds after which a MONA run is stopped and reported as over the limit.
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
}

/// `F p1 & … & F pN`.
pub fn conjunction(n: usize) -> String {
    (1..=n).map(|i| format!("F p{i}")).collect::<Vec<_>>().join(" & ")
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
    states: usize,
    letters: usize,
    seconds: f64,
    peak_mb: f64,
    /// The other build's fastest time, when one is given.
    other_seconds: Option<f64>,
    /// (wall seconds, construction seconds) or why there is none.
    mona: Result<(f64, Option<f64>), String>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if let Some(f) = &args.one {
        let (states, letters, seconds) = one(f)?;
        println!("{states} {letters} {seconds:e} {}", crate::peak_rss());
        return Ok(());
    }
    let exe = std::env::current_exe().context("finding the xtask binary")?;
    let mona = mona_version();
    let dir = tempfile::tempdir().context("creating a temporary directory for MONA")?;
    let cases: Vec<(&'static str, usize, String)> = [8, 10, 12]
        .into_iter()
        .map(|n| ("F p1 & … & F pN", n, conjunction(n)))
        .chain([100, 200, 400].into_iter().map(|n| ("a0 U a1 U … (N operands)", n, until_chain(n))))
        .chain(
            [100, 200, 300]
                .into_iter()
                .map(|d| ("F(a0 & F(a1 & …)) (depth N)", d, nested_eventually(d))),
        )
        .collect();
    let mut rows = Vec::new();
    for (family, size, f) in cases {
        eprintln!("bench-ltl: {family}, N = {size}");
        // Two runs of each build, alternated, when there is another build.
        let mut ours: Option<Child> = None;
        let mut other: Option<Child> = None;
        for _ in 0..if args.other.is_some() { 2 } else { 1 } {
            let c = child(&exe, &f).with_context(|| format!("{family}, N = {size}"))?;
            ours = Some(match ours {
                Some(o) => o.best(c),
                None => c,
            });
            if let Some(path) = &args.other {
                let c = child(path, &f).with_context(|| format!("{family}, N = {size}"))?;
                other = Some(match other {
                    Some(o) => o.best(c),
                    None => c,
                });
            }
        }
        let ours = ours.context("no run")?;
        let mona_row = match &mona {
            Some(_) => run_mona(&f, dir.path(), Duration::from_secs(args.mona_timeout)),
            None => Err("not installed".to_string()),
        };
        rows.push(Row {
            family,
            size,
            len: f.chars().count(),
            states: ours.states,
            letters: ours.letters,
            seconds: ours.seconds,
            peak_mb: ours.peak / 1e6,
            other_seconds: other.map(|o| o.seconds),
            mona: mona_row,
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
    letters: usize,
    seconds: f64,
    peak: f64,
}

impl Child {
    fn best(self, other: Child) -> Child {
        if other.seconds < self.seconds { other } else { self }
    }
}

/// Runs `exe bench-ltl --one f` and reads its report.
fn child(exe: &std::path::Path, f: &str) -> anyhow::Result<Child> {
    let out = Command::new(exe)
        .args(["bench-ltl", "--one", f])
        .output()
        .with_context(|| format!("running {}", exe.display()))?;
    if !out.status.success() {
        bail!("{} failed: {}", exe.display(), String::from_utf8_lossy(&out.stderr));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let fields: Vec<&str> = text.split_whitespace().collect();
    let [states, letters, seconds, peak] = fields[..] else {
        bail!("unexpected output of {}: {text:?}", exe.display());
    };
    Ok(Child {
        states: states.parse()?,
        letters: letters.parse()?,
        seconds: seconds.parse()?,
        peak: peak.parse()?,
    })
}

/// Builds `f` up to three times (while under 2 s in all): (states, letters, fastest s).
fn one(f: &str) -> anyhow::Result<(usize, usize, f64)> {
    let opts = BuildOptions { max_states: 1 << 20, ..BuildOptions::default() };
    let mut best = f64::INFINITY;
    let mut spent = 0.0;
    let mut size = (0, 0);
    for _ in 0..3 {
        let t = Instant::now();
        let dfa = Dfa::build(f, &opts).map_err(|e| anyhow::anyhow!("{}", e.render(f)))?;
        let s = t.elapsed().as_secs_f64();
        size = (dfa.n_states(), dfa.n_letters());
        drop(dfa);
        best = best.min(s);
        spent += s;
        if spent > 2.0 {
            break;
        }
    }
    Ok((size.0, size.1, best))
}

/// `mona`'s version line, `None` when it does not run.
fn mona_version() -> Option<String> {
    // `mona` without a file prints its banner and usage and exits non-zero.
    let out = Command::new("mona").output().ok()?;
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    text.lines().find(|l| l.starts_with("MONA v")).map(str::to_string)
}

/// Runs MONA on the translation of `f`: (wall seconds, construction seconds it printed).
fn run_mona(f: &str, dir: &std::path::Path, limit: Duration) -> Result<(f64, Option<f64>), String> {
    let parsed = ltl::parse(f).map_err(|e| e.to_string())?;
    let path = dir.join("formula.mona");
    app::files::write_atomic(&path, &mona_program(&parsed)).map_err(|e| format!("{e:#}"))?;
    let t = Instant::now();
    let mut child = Command::new("mona")
        .arg("-s")
        .arg(&path)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .map_err(|e| e.to_string())?;
    // Read stdout on a thread so a large output cannot block the child.
    let mut stdout = child.stdout.take().ok_or("no stdout")?;
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = std::io::Read::read_to_string(&mut stdout, &mut s);
        s
    });
    loop {
        match child.try_wait().map_err(|e| e.to_string())? {
            Some(status) => {
                let wall = t.elapsed().as_secs_f64();
                let text = reader.join().unwrap_or_default();
                if !status.success() {
                    return Err(format!("mona failed ({status})"));
                }
                return Ok((wall, construction_time(&text)));
            }
            None if t.elapsed() > limit => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(format!("over {} s", limit.as_secs()));
            }
            None => std::thread::sleep(Duration::from_millis(5)),
        }
    }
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

fn secs(s: f64) -> String {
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
        "| family | N | length | states | letters | ours | µs per length × state | peak RSS | table | MONA (construction) | ours / MONA |{}",
        if other { " other build | other / ours |" } else { "" }
    );
    let _ = writeln!(
        s,
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|{}",
        if other { "---:|---:|" } else { "" }
    );
    for r in rows {
        let per = r.seconds * 1e6 / (r.len as f64 * r.states as f64);
        let table_mb = (r.states * r.letters * 4) as f64 / 1e6;
        let (mona_col, ratio) = match &r.mona {
            Ok((wall, cons)) => (
                format!(
                    "{} ({})",
                    secs(*wall),
                    cons.map_or("?".to_string(), |c| format!("{c:.2} s"))
                ),
                format!("{:.3}", r.seconds / wall),
            ),
            Err(why) => (why.clone(), "–".to_string()),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {per:.3} | {:.1} MB | {table_mb:.1} MB | {mona_col} | {ratio} |",
            r.family,
            r.size,
            r.len,
            r.states,
            r.letters,
            secs(r.seconds),
            r.peak_mb,
        );
        if let Some(o) = r.other_seconds {
            s.pop();
            let _ = writeln!(s, " {} | {:.3} |", secs(o), o / r.seconds);
        }
    }
    s.push('\n');
    match mona {
        Some(v) => {
            let _ = writeln!(s, "MONA: {v}, run as `mona -s` on the WS1S translation.");
        }
        None => {
            let _ = writeln!(
                s,
                "MONA is not installed here (`apt-get install mona`), so its column is empty."
            );
        }
    }
    s
}

/// The targets, checked on the rows.
fn targets(rows: &[Row]) -> String {
    use std::fmt::Write;
    let mut s = String::from("\nTargets:\n");
    for n in [10, 12] {
        if let Some(r) = rows.iter().find(|r| r.family.starts_with("F p1") && r.size == n) {
            let verdict = match &r.mona {
                Ok((wall, _)) => {
                    let ratio = r.seconds / wall;
                    format!(
                        "{ratio:.2} × MONA's time: {}",
                        if ratio <= 1.0 { "met" } else { "missed" }
                    )
                }
                Err(why) => format!("no MONA time ({why})"),
            };
            let _ = writeln!(s, "- `F p1 & … & F p{n}` at most MONA's time: {verdict};");
        }
    }
    if let Some(r) = rows.iter().find(|r| r.family.starts_with("F p1") && r.size == 12) {
        let verdict = if r.peak_mb < 100.0 { "met" } else { "missed" };
        let _ = writeln!(
            s,
            "- memory for 4,096 states × 12 APs under 100 MB: {:.1} MB peak: {verdict};",
            r.peak_mb
        );
    }
    for family in ["a0 U", "F(a0"] {
        let fam: Vec<&Row> = rows.iter().filter(|r| r.family.starts_with(family)).collect();
        if let (Some(a), Some(b)) = (fam.first(), fam.last()) {
            let per = |r: &Row| r.seconds / (r.len as f64 * r.states as f64);
            let _ = writeln!(
                s,
                "- {} linear in size × states: time per length × state at N = {} is {:.2} × that at N = {} (size × states {:.1} × larger);",
                a.family,
                b.size,
                per(b) / per(a),
                a.size,
                (b.len * b.states) as f64 / (a.len * a.states) as f64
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
         other load is not controlled). \"ours\" is the fastest of up to three \
         `ltl::Dfa::build` calls over the full alphabet in a fresh process, \"peak RSS\" that \
         process's VmHWM (the whole process: the table of the minimal DFA, states × letters \
         × 4 bytes, is the \"table\" column), \"µs per length × state\" our time divided by \
         the formula's length in characters times the DFA's states (flat when the cost is \
         linear in size × states). MONA's column is the wall time of `mona -s` on the \
         formula's first-order translation (LTLf → WS1S, `m2l-str`), with the automaton \
         construction time MONA prints in brackets; \"ours / MONA\" divides by the wall \
         time. \"other build\", when present, is the construction of the binary given to \
         `--other`, each build run twice, alternated, fastest kept.{other} See \
         `xtask/src/bench_ltl.rs`.\n\n{table}"
    )
}
