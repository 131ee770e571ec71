//! Where every subcommand's output goes: stdout through one checked writer
//! ([`print_stdout`]), and output files (`--output`, `--svg`) checked before the work
//! ([`check_output`], [`check_not_input`]) and written by `app::files`. `-` means stdout
//! for every flag that takes an output file.

use super::bad_input;
use anyhow::Context;
use std::io::Write;
use std::path::{Path, PathBuf};

/// True when `path` is `-` (stdout).
pub(crate) fn is_stdout(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// `text` with its control characters but the line feed (ESC, CR, BEL, tab, DEL, the C1
/// controls) and the bidirectional overrides written as escapes (`\u{1b}`, `\r`), so
/// that user text (a task's name, a state's, a path) echoed in a message or a summary
/// cannot drive the terminal.
pub fn escape_controls(text: &str) -> std::borrow::Cow<'_, str> {
    let escaped = |c: char| {
        (c.is_control() && c != '\n')
            || matches!(c, '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}')
    };
    if !text.chars().any(escaped) {
        return text.into();
    }
    let mut out = String::with_capacity(text.len() + 8);
    for c in text.chars() {
        if escaped(c) {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out.into()
}

/// Writes a human-readable summary to stdout ([`print_stdout`]) with the control
/// characters of the user text in it escaped ([`escape_controls`]). Exports (JSON, DOT,
/// HOA) go to [`print_stdout`] as they are.
pub(crate) fn print_text(text: &str) -> anyhow::Result<()> {
    print_stdout(&escape_controls(text))
}

/// Writes `text` to stdout: the one path every subcommand's stdout takes. A closed pipe
/// (`| head`) ends the output quietly (success); any other failure is the error
/// "writing to stdout: …" (exit code 1).
pub(crate) fn print_stdout(text: &str) -> anyhow::Result<()> {
    stream_stdout(|out| out.write_all(text.as_bytes()))
}

/// [`print_stdout`] with the bytes `write` streams into a buffered stdout as it makes
/// them (no whole document in memory). A closed pipe ends `write` at its next write and
/// the run quietly, as for [`print_stdout`].
fn stream_stdout(write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>) -> anyhow::Result<()> {
    // A buffer of its own: stdout's line buffer would make a system call per line.
    let mut out = std::io::BufWriter::with_capacity(1 << 16, std::io::stdout().lock());
    match write(&mut out).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e).context("writing to stdout"),
        _ => Ok(()),
    }
}

/// Writes `text` to `path` (whole or not at all, `app::files`), or to stdout when `path`
/// is `-`.
pub(crate) fn write_output(path: &Path, text: &str) -> anyhow::Result<()> {
    write_output_with(path, |out| out.write_all(text.as_bytes()))
}

/// [`write_output`] with the bytes `write` streams as it makes them: to a temporary file
/// renamed over `path` once `write` succeeded (a failure part way leaves no file,
/// `app::files::write_with`), or to stdout when `path` is `-`.
pub(crate) fn write_output_with(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> anyhow::Result<()> {
    if is_stdout(path) { stream_stdout(write) } else { app::files::write_with(path, write) }
}

/// The first ancestor of `dir` that exists, if it is not a directory (`so.txt` for
/// `so.txt/sub`).
fn file_in_the_way(dir: &Path) -> Option<&Path> {
    dir.ancestors()
        .filter(|a| !a.as_os_str().is_empty())
        .find(|a| std::fs::symlink_metadata(a).is_ok())
        .filter(|a| !a.is_dir())
}

/// Checks, before any work is done, that an output file can be written: its directory
/// exists and takes new files, it is not a directory, and an existing file is writable.
/// A FIFO or a device is written directly and passes; so does `-` (stdout). Every
/// failure is bad input naming `flag`.
pub(crate) fn check_output(path: &Path, flag: &str) -> anyhow::Result<()> {
    if is_stdout(path) {
        return Ok(());
    }
    let context = || format!("{flag} {}", path.display());
    if app::files::is_special(path) {
        // Written directly (also `/dev/stdout`, whose link `canonicalize` cannot follow).
        return Ok(());
    }
    let target = app::files::write_target(path).map_err(|e| bad_input(context(), e))?;
    if target.is_dir() {
        return Err(bad_input(context(), "is a directory; give a file name"));
    }
    let name_bytes = target.file_name().map_or(0, |n| n.as_encoded_bytes().len());
    if name_bytes > app::files::MAX_NAME_BYTES {
        return Err(bad_input(
            context(),
            format!(
                "the file name has {name_bytes} bytes, more than the {} a file name may have; \
                 choose a shorter name",
                app::files::MAX_NAME_BYTES
            ),
        ));
    }
    let dir = target.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if !dir.is_dir() {
        let why = match file_in_the_way(dir) {
            Some(file) => {
                format!("{} is not a directory; give a path in a directory", file.display())
            }
            None => format!("the directory {} does not exist; create it first", dir.display()),
        };
        return Err(bad_input(context(), why));
    }
    if target.exists() {
        if let Err(e) = std::fs::OpenOptions::new().write(true).open(&target) {
            return Err(bad_input(
                context(),
                format!(
                    "cannot write {}: {e}; make it writable or choose another file",
                    target.display()
                ),
            ));
        }
    }
    app::files::check_creatable(&target).map_err(|e| {
        bad_input(
            context(),
            format!("cannot create a file in {}: {e}; choose a writable directory", dir.display()),
        )
    })
}

/// Whether `a` and `b` name one existing file (the same device and inode).
fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        #[cfg(unix)]
        (Ok(ma), Ok(mb)) => {
            use std::os::unix::fs::MetadataExt;
            ma.dev() == mb.dev() && ma.ino() == mb.ino()
        }
        #[cfg(not(unix))]
        (Ok(_), Ok(_)) => std::fs::canonicalize(a).ok() == std::fs::canonicalize(b).ok(),
        _ => false,
    }
}

/// Refuses an output file that is one of the run's `inputs` (through any symlink or hard
/// link): writing it would destroy the input. `-` passes.
pub(crate) fn check_not_input(path: &Path, flag: &str, inputs: &[PathBuf]) -> anyhow::Result<()> {
    if is_stdout(path) {
        return Ok(());
    }
    match inputs.iter().find(|input| same_file(path, input)) {
        Some(input) => Err(bad_input(
            format!("{flag} {}", path.display()),
            format!(
                "is the input file {} of this run; writing it would destroy it: choose another \
                 output file",
                input.display()
            ),
        )),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::escape_controls;

    #[test]
    fn control_characters_but_the_line_feed_are_escaped() {
        let cases = [
            ("paper", "paper"),
            ("a\u{1b}[31mred", "a\\u{1b}[31mred"),
            ("bell\u{7}, cr\r, tab\t", "bell\\u{7}, cr\\r, tab\\t"),
            ("del\u{7f} c1\u{9b}", "del\\u{7f} c1\\u{9b}"),
            ("rtl\u{202e}txt", "rtl\\u{202e}txt"),
            ("two\nlines", "two\nlines"),
            ("é, γ, ȳ, ←", "é, γ, ȳ, ←"),
        ];
        for (text, shown) in cases {
            assert_eq!(escape_controls(text), shown, "{text:?}");
        }
    }
}
