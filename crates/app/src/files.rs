//! Writing output files, for the `ltl-irl` binary and `xtask` alike: a regular file is
//! written whole or not at all, and no temporary file outlives the run.
//!
//! - A regular file (or a path that does not exist yet) is written to a temporary file
//!   `.NAME.PID.tmp` next to it and renamed over it (a name too long for that keeps as
//!   much of `NAME` as fits in [`MAX_NAME_BYTES`] with a hash of the whole name). The temporary file is removed on every
//!   error path (a failed write, a failed rename, a panic) and, once
//!   [`remove_temporaries_on_signals`] ran, on SIGINT, SIGTERM and SIGHUP. The bytes may
//!   be streamed ([`write_with`]): a writer that fails part way leaves no file either.
//! - A symlink is written through: the file it points to is replaced, the link stays.
//! - A path that exists and is not a regular file (a FIFO, `/dev/null`, a terminal, any
//!   character device) is opened and written directly, never replaced.

use anyhow::Context;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

/// The temporary files of this process that exist now, removed by the signal handler.
static TEMPORARIES: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// The list of temporary files, even if a thread panicked while holding it.
fn temporaries() -> MutexGuard<'static, Vec<PathBuf>> {
    TEMPORARIES.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Environment variable read by the tests of the signal handler only: milliseconds to wait
/// between writing the temporary file and renaming it, so that a test can send a signal
/// while the temporary file exists. Unset (always, outside those tests) it costs nothing.
pub const TEST_RENAME_DELAY_ENV: &str = "LTL_IRL_TEST_RENAME_DELAY_MS";

/// A temporary file that removes itself when dropped (unless it was renamed).
struct Temporary {
    path: PathBuf,
}

impl Temporary {
    /// Creates `path` (which must not exist) and registers it for removal on a signal.
    fn create(path: PathBuf) -> std::io::Result<(Temporary, std::fs::File)> {
        let mut list = temporaries();
        let file = std::fs::OpenOptions::new().write(true).create_new(true).open(&path)?;
        list.push(path.clone());
        Ok((Temporary { path }, file))
    }

    /// Renames the temporary file to `target`; the registry stays locked meanwhile, so a
    /// signal handler sees either the temporary file or the finished output.
    fn rename_to(self, target: &Path) -> std::io::Result<()> {
        let mut list = temporaries();
        std::fs::rename(&self.path, target)?;
        list.retain(|p| p != &self.path);
        drop(list);
        std::mem::forget(self);
        Ok(())
    }
}

impl Drop for Temporary {
    fn drop(&mut self) {
        let mut list = temporaries();
        let _ = std::fs::remove_file(&self.path);
        list.retain(|p| p != &self.path);
    }
}

/// Starts a thread that, on SIGINT, SIGTERM or SIGHUP, removes every temporary file of
/// this process and then ends the process as the signal would have (exit status 128 +
/// the signal's number in a shell). Call it once, at the start of `main`.
pub fn remove_temporaries_on_signals() -> anyhow::Result<()> {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP])
        .context("installing the signal handler")?;
    std::thread::Builder::new()
        .name("signals".into())
        .spawn(move || {
            if let Some(signal) = signals.forever().next() {
                // Held until the process ends: no new temporary file is made after this.
                let list = temporaries();
                for path in list.iter() {
                    let _ = std::fs::remove_file(path);
                }
                let _ = signal_hook::low_level::emulate_default_handler(signal);
                std::process::exit(128 + signal);
            }
        })
        .context("starting the signal thread")?;
    Ok(())
}

/// The path that writing to `path` changes: `path` itself, or the end of its chain of
/// symlinks (which need not exist yet: writing through a dangling link creates its
/// target).
pub fn write_target(path: &Path) -> anyhow::Result<PathBuf> {
    if path.exists() {
        // The kernel resolves the links (also the ones `read_link` cannot, under /proc).
        return std::fs::canonicalize(path)
            .with_context(|| format!("resolving {}", path.display()));
    }
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let link = std::fs::read_link(&p)
                    .with_context(|| format!("reading the link {}", p.display()))?;
                p = match p.parent() {
                    Some(dir) if link.is_relative() => dir.join(link),
                    _ => link,
                };
            }
            _ => return Ok(p),
        }
    }
    anyhow::bail!("{}: too many levels of symbolic links", path.display())
}

/// The longest file name most file systems take (`NAME_MAX` on Linux), in bytes: an
/// output's name is checked against it, and a temporary file's name made to fit it.
pub const MAX_NAME_BYTES: usize = 255;

/// The name of the temporary file for an output named `name` in process `pid`:
/// `.NAME.PID.tmp`, or, where that would be longer than [`MAX_NAME_BYTES`],
/// `.PREFIX~HASH.PID.tmp` with as much of the name as fits and a 64-bit FNV-1a hash of
/// the whole name (two long names that share the prefix get two temporary files).
fn temporary_name(name: &std::ffi::OsStr, pid: u32) -> std::ffi::OsString {
    let suffix = format!(".{pid}.tmp");
    let bytes = name.as_encoded_bytes();
    if 1 + bytes.len() + suffix.len() <= MAX_NAME_BYTES {
        let mut tmp = std::ffi::OsString::from(".");
        tmp.push(name);
        tmp.push(&suffix);
        return tmp;
    }
    let hash = format!("~{:016x}", fnv1a(bytes));
    let room = MAX_NAME_BYTES - 1 - hash.len() - suffix.len();
    let text = name.to_string_lossy();
    let mut cut = room.min(text.len());
    while !text.is_char_boundary(cut) {
        cut -= 1;
    }
    format!(".{}{hash}{suffix}", &text[..cut]).into()
}

/// The offset basis of 64-bit FNV-1a: the hash of no bytes.
pub const FNV1A_BASIS: u64 = 0xcbf2_9ce4_8422_2325;

/// 64-bit FNV-1a (Fowler–Noll–Vo) of `bytes`: a stable hash that needs no dependency, for
/// the names of temporary files and for pinning an output's bytes (`tests/exports.rs`,
/// `cargo xtask bench-exports`). [`fnv1a_continue`] feeds it in pieces.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    fnv1a_continue(FNV1A_BASIS, bytes)
}

/// FNV-1a of the bytes hashed to `hash` followed by `bytes`: h ← (h ⊕ b)·(2⁴⁰ + 2⁸ + 0xb3)
/// per byte, so that `fnv1a_continue(fnv1a(a), b) == fnv1a(a ++ b)`.
pub fn fnv1a_continue(hash: u64, bytes: &[u8]) -> u64 {
    bytes.iter().fold(hash, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3))
}

/// The directory a temporary file for `target` goes in, and the temporary file's name.
fn temporary_for(target: &Path) -> (PathBuf, PathBuf) {
    let dir = target.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = target.file_name().unwrap_or_default();
    (dir.to_path_buf(), dir.join(temporary_name(name, std::process::id())))
}

/// Whether `path` exists and is neither a regular file nor a directory (a FIFO, a
/// character or block device, a socket), following symlinks.
pub fn is_special(path: &Path) -> bool {
    std::fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir())
}

/// Checks that a file can be created in `dir` by creating and removing a temporary file
/// there (the only test that agrees with the file system, whoever runs it).
pub fn check_creatable(target: &Path) -> std::io::Result<()> {
    let (_, tmp) = temporary_for(target);
    Temporary::create(tmp).map(drop)
}

/// Writes `contents` to `path`: a regular file whole or not at all, through symlinks, and
/// a FIFO or device directly (see the module documentation).
pub fn write_atomic(path: &Path, contents: &str) -> anyhow::Result<()> {
    write_with(path, |out| out.write_all(contents.as_bytes()))
}

/// Size of the buffer between a streaming writer and the file.
const BUFFER: usize = 1 << 16;

/// [`write_atomic`] with the bytes `write` streams into a buffered writer as it makes them,
/// so that no whole document need be held in memory. A failure of `write` part way leaves
/// no file behind (and the old one in place): the bytes went to the temporary file.
pub fn write_with(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> anyhow::Result<()> {
    if is_special(path) {
        let file = std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .with_context(|| format!("opening {}", path.display()))?;
        let mut out = BufWriter::with_capacity(BUFFER, file);
        return write(&mut out)
            .and_then(|()| out.flush())
            .with_context(|| format!("writing {}", path.display()));
    }
    let target = write_target(path)?;
    let (_, tmp) = temporary_for(&target);
    let (temporary, file) =
        Temporary::create(tmp.clone()).with_context(|| format!("creating {}", tmp.display()))?;
    let mut out = BufWriter::with_capacity(BUFFER, file);
    write(&mut out).with_context(|| format!("writing {}", tmp.display()))?;
    let file = out
        .into_inner()
        .map_err(|e| e.into_error())
        .with_context(|| format!("writing {}", tmp.display()))?;
    if let Ok(m) = std::fs::metadata(&target) {
        // Replacing a file keeps its permissions.
        let _ = file.set_permissions(m.permissions());
    }
    drop(file);
    if let Some(ms) = std::env::var(TEST_RENAME_DELAY_ENV).ok().and_then(|v| v.parse().ok()) {
        std::thread::sleep(std::time::Duration::from_millis(ms));
    }
    temporary
        .rename_to(&target)
        .with_context(|| format!("renaming {} to {}", tmp.display(), target.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_has_the_known_answers_and_continues_in_pieces() {
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a(b"foobar"), 0x8594_4171_f739_67e8);
        assert_eq!(fnv1a_continue(fnv1a(b"foo"), b"bar"), fnv1a(b"foobar"));
    }

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("app-files-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn writes_the_whole_file_and_leaves_no_temporary_file_even_when_the_rename_fails() {
        let dir = scratch("rename");
        let path = dir.join("out.txt");
        write_atomic(&path, "first").unwrap();
        write_atomic(&path, "second").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "second");
        // A directory in the way: the rename fails, and the temporary file goes.
        let blocked = dir.join("blocked");
        std::fs::create_dir_all(blocked.join("inside")).unwrap();
        let e = write_atomic(&blocked, "x").expect_err("a non-empty directory is in the way");
        assert!(format!("{e:#}").contains("renaming"), "{e:#}");
        assert_eq!(names(&dir), ["blocked", "out.txt"]);
        // Other tests of this binary hold temporary files of their own meanwhile: only
        // this test's directory must have none left in the registry.
        let ours: Vec<PathBuf> =
            temporaries().iter().filter(|p| p.starts_with(&dir)).cloned().collect();
        assert!(ours.is_empty(), "{ours:?}");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_failed_write_removes_the_temporary_file_and_keeps_the_old_output() {
        let dir = scratch("failed-write");
        let path = dir.join("out.txt");
        write_atomic(&path, "old").unwrap();
        // More than the buffer holds: part of it reached the temporary file.
        let e = write_with(&path, |f| {
            f.write_all(&vec![b'x'; 3 * BUFFER])?;
            Err(std::io::Error::new(std::io::ErrorKind::StorageFull, "disk full"))
        })
        .expect_err("the write fails");
        assert!(format!("{e:#}").contains("disk full"), "{e:#}");
        assert_eq!(names(&dir), ["out.txt"]);
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn names_up_to_the_longest_allowed_are_written_and_their_temporary_names_fit() {
        let dir = scratch("long-names");
        // 245 to 255 bytes (`.NAME.PID.tmp` would not fit), one of them of 2-byte
        // characters, and two long names that differ only at their end.
        let mut names_written: Vec<String> = (245..=255).map(|n| "n".repeat(n)).collect();
        names_written.push("é".repeat(127));
        names_written.push(format!("{}a", "x".repeat(254)));
        names_written.push(format!("{}b", "x".repeat(254)));
        for name in &names_written {
            let tmp = temporary_name(std::ffi::OsStr::new(name), u32::MAX);
            assert!(tmp.len() <= MAX_NAME_BYTES, "{} bytes for {}", tmp.len(), name.len());
            let path = dir.join(name);
            write_atomic(&path, name).unwrap_or_else(|e| panic!("{} bytes: {e:#}", name.len()));
            assert_eq!(std::fs::read_to_string(&path).unwrap(), *name);
        }
        let a = temporary_name(std::ffi::OsStr::new(&names_written[12]), 1);
        let b = temporary_name(std::ffi::OsStr::new(&names_written[13]), 1);
        assert_ne!(a, b, "two long names, two temporary files");
        // A short name keeps its plain temporary name.
        assert_eq!(temporary_name(std::ffi::OsStr::new("out.json"), 7), ".out.json.7.tmp");
        let mut expected = names_written.clone();
        expected.sort();
        assert_eq!(names(&dir), expected, "no temporary file is left");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[cfg(unix)]
    #[test]
    fn a_symlink_is_written_through_and_stays_a_link() {
        let dir = scratch("symlink");
        let target = dir.join("real.txt");
        std::fs::write(&target, "old").unwrap();
        let link = dir.join("link.txt");
        std::os::unix::fs::symlink("real.txt", &link).unwrap();
        write_atomic(&link, "new").unwrap();
        assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "new");
        // A dangling link creates its target.
        let dangling = dir.join("dangling.txt");
        std::os::unix::fs::symlink("made.txt", &dangling).unwrap();
        write_atomic(&dangling, "made").unwrap();
        assert!(std::fs::symlink_metadata(&dangling).unwrap().file_type().is_symlink());
        assert_eq!(std::fs::read_to_string(dir.join("made.txt")).unwrap(), "made");
        assert_eq!(names(&dir), ["dangling.txt", "link.txt", "made.txt", "real.txt"]);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[cfg(unix)]
    #[test]
    fn a_character_device_is_written_directly_not_replaced() {
        write_atomic(Path::new("/dev/null"), "x").unwrap();
        let m = std::fs::metadata("/dev/null").unwrap();
        assert!(!m.is_file(), "/dev/null is still a device");
        let e = write_atomic(Path::new("/dev/full"), "x").expect_err("/dev/full is full");
        assert!(format!("{e:#}").contains("writing /dev/full"), "{e:#}");
    }
}
