//! Where every subcommand's output goes, on the real binary, driven by two tables: the
//! commands that print to stdout ([`printing`]) and the commands that write a file
//! ([`writing`]). stdout: one checked writer (a full disk is exit 1 with "writing to
//! stdout: …", a closed pipe a quiet exit 0), and `--quiet` never silences it. Output
//! files: checked before the work (directory, a file in the way, writability, one of the
//! run's inputs), written through symlinks and into FIFOs and devices directly, `-` is
//! stdout everywhere, and no temporary file survives a signal.

mod common;
use common::*;
use std::path::Path;
use std::process::{Command, Stdio};

/// Every subcommand run so that it prints its result on stdout; `task` is a task file.
fn printing(task: &str) -> Vec<Vec<String>> {
    let lines: &[&[&str]] = &[
        &["dfa", "F a & F b & F c & F d", "--format", "json"],
        &["product", task, "--format", "json"],
        &["evaluate", task, "--policy", "uniform"],
        &["evaluate", task, "--policy", "optimal", "--format", "json"],
        &["objective", task, "--case", "2", "--theta", "0,0,0,0,0"],
        &["learn", task, "--case", "2", "--max-iters", "1"],
        &["learn", task, "--case", "1", "--max-iters", "1", "--output", "-"],
        &["export-problem", task, "--case", "3", "--output", "-"],
        &["export-drn", task, "--output", "-"],
        &["export-drn", task, "--product-mdp", "--output", "-"],
        &["show", task],
        &["show", task, "--svg", "-"],
        &["gen-grid", "--size", "40", "--output", "-"],
        &["--help"],
        &["learn", "--help"],
        &["--version"],
    ];
    lines.iter().map(|l| l.iter().map(|s| s.to_string()).collect()).collect()
}

/// Every subcommand that writes a file, with `out` as its output flag's value.
fn writing(task: &str, out: &str) -> Vec<Vec<String>> {
    let lines: &[&[&str]] = &[
        &["learn", task, "--case", "2", "--max-iters", "1", "--output", out],
        &["export-problem", task, "--case", "2", "--output", out],
        &["export-drn", task, "--output", out],
        &["export-drn", task, "--product-mdp", "--output", out],
        &["show", task, "--svg", out],
        &["gen-grid", "--size", "5", "--output", out],
    ];
    lines.iter().map(|l| l.iter().map(|s| s.to_string()).collect()).collect()
}

fn strs(line: &[String]) -> Vec<&str> {
    line.iter().map(String::as_str).collect()
}

/// A copy of the paper's task (task file, map, demonstrations) in `dir`; the task's path.
fn copy_paper_task(dir: &Path) -> String {
    for name in ["task.ron", "map.txt", "demos.ron"] {
        std::fs::copy(fixture(name), dir.join(name)).unwrap();
    }
    dir.join("task.ron").to_str().unwrap().to_string()
}

#[test]
fn a_full_disk_on_stdout_is_a_failed_run_for_every_command() {
    let task = paper_task();
    for line in printing(&task) {
        let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_ltl-irl"))
            .args(&line)
            .stdout(Stdio::from(full))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{line:?}: {err}");
        assert!(
            err.contains("error: writing to stdout: No space left on device"),
            "{line:?}: {err}"
        );
        assert!(!err.contains("panicked"), "{line:?}: {err}");
    }
}

#[test]
fn a_closed_stdout_pipe_ends_every_command_quietly() {
    let dir = scratch("closed-pipe");
    // A task large enough that most outputs overflow a pipe's buffer (64 KiB): then the
    // write meets the closed pipe whenever the reader goes.
    let big = dir.join("grid40.ron");
    run(&["gen-grid", "--size", "40", "--output", big.to_str().unwrap()]);
    let mut lines = printing(big.to_str().unwrap());
    lines.push(
        ["dfa", "F a0 & F a1 & F a2 & F a3 & F a4 & F a5 & F a6", "--format", "json"]
            .map(String::from)
            .to_vec(),
    );
    for line in lines {
        if line[0] == "objective" || line[0] == "learn" || line[0] == "export-problem" {
            // The generated task has no demonstrations: the paper's task for these.
            continue;
        }
        let mut child = Command::new(env!("CARGO_BIN_EXE_ltl-irl"))
            .args(&line)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take()); // `| head -c0`
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{line:?}: {err}");
        assert!(!err.contains("panicked") && !err.contains("error"), "{line:?}: {err}");
    }
    let task = paper_task();
    for line in printing(&task).into_iter().filter(|l| l[0] != "gen-grid" && l[0] != "dfa") {
        let mut child = Command::new(env!("CARGO_BIN_EXE_ltl-irl"))
            .args(&line)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{line:?}: {err}");
        assert!(!err.contains("panicked") && !err.contains("error"), "{line:?}: {err}");
    }
}

#[test]
fn quiet_silences_the_notes_never_the_output_asked_for() {
    let task = paper_task();
    for line in printing(&task) {
        let mut quiet = strs(&line);
        quiet.push("--quiet");
        let out = run(&quiet);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{quiet:?}: {err}");
        assert!(err.is_empty(), "{quiet:?} printed on stderr: {err}");
        assert!(!out.stdout.is_empty(), "{quiet:?} printed nothing");
        // Outputs without timings are the same bytes with and without --quiet.
        let timed = ["evaluate", "learn"].contains(&line[0].as_str());
        if !timed {
            assert_eq!(out.stdout, run(&strs(&line)).stdout, "{line:?}");
        }
    }
}

#[test]
fn dash_is_stdout_for_every_output_flag_and_never_a_file_named_dash() {
    let dir = scratch("dash");
    for line in writing(&paper_task(), "-") {
        let out = Command::new(env!("CARGO_BIN_EXE_ltl-irl"))
            .args(&line)
            .current_dir(&*dir)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{line:?}: {err}");
        assert!(!out.stdout.is_empty(), "{line:?}");
        assert!(!err.contains("wrote"), "{line:?}: {err}");
        assert!(files_in(&dir).is_empty(), "{line:?}: {:?}", files_in(&dir));
    }
}

#[test]
fn a_file_in_the_way_of_the_output_directory_is_named_before_the_work() {
    let dir = scratch("not-a-dir");
    let task = copy_paper_task(&dir);
    std::fs::write(dir.join("so.txt"), "x").unwrap();
    for (out, why) in [
        (dir.join("so.txt/x.json"), "so.txt is not a directory"),
        (dir.join("so.txt/sub/x.json"), "so.txt is not a directory"),
        (dir.join("missing/x.json"), "does not exist; create it first"),
        (dir.join("."), "is a directory"),
    ] {
        for line in writing(&task, out.to_str().unwrap()) {
            let r = run(&strs(&line));
            let err = String::from_utf8_lossy(&r.stderr);
            assert_eq!(r.status.code(), Some(2), "{line:?}: {err}");
            assert!(err.contains(why), "{line:?}: {err}");
            // Named before the work: nothing of it on stdout.
            assert!(r.stdout.is_empty(), "{line:?}");
        }
    }
    assert_eq!(files_in(&dir), ["demos.ron", "map.txt", "so.txt", "task.ron"]);
}

#[test]
fn an_unwritable_output_is_found_before_the_work() {
    // /sys takes no new files, not even from root.
    if !Path::new("/sys").is_dir() {
        return;
    }
    for line in writing(&paper_task(), "/sys/ltl-irl-out.json") {
        let r = run(&strs(&line));
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{line:?}: {err}");
        assert!(err.contains("cannot create a file in /sys"), "{line:?}: {err}");
    }
    // A read-only file: refused unless this user may write it anyway (root may).
    let dir = scratch("read-only");
    let out = dir.join("r.json");
    std::fs::write(&out, "keep").unwrap();
    let mut perms = std::fs::metadata(&out).unwrap().permissions();
    perms.set_readonly(true);
    std::fs::set_permissions(&out, perms).unwrap();
    let writable = std::fs::OpenOptions::new().write(true).open(&out).is_ok();
    let r = run(&["gen-grid", "--size", "5", "--output", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&r.stderr);
    if writable {
        assert!(r.status.success(), "{err}");
    } else {
        assert_eq!(r.status.code(), Some(2), "{err}");
        assert!(err.contains("cannot write"), "{err}");
        assert_eq!(std::fs::read_to_string(&out).unwrap(), "keep");
    }
}

#[test]
fn an_output_that_is_one_of_the_inputs_is_refused_and_left_alone() {
    let dir = scratch("same-file");
    let task = copy_paper_task(&dir);
    #[cfg(unix)]
    std::os::unix::fs::symlink("map.txt", dir.join("map-link.txt")).unwrap();
    let before: Vec<Vec<u8>> = ["task.ron", "map.txt", "demos.ron"]
        .iter()
        .map(|n| std::fs::read(dir.join(n)).unwrap())
        .collect();
    for (name, input) in [
        ("task.ron", "task.ron"),
        ("map.txt", "map.txt"),
        ("demos.ron", "demos.ron"),
        ("map-link.txt", "map.txt"),
    ] {
        if !dir.join(name).exists() {
            continue;
        }
        let out = dir.join(name);
        for line in writing(&task, out.to_str().unwrap()).into_iter().filter(|l| l[0] != "gen-grid")
        {
            let r = run(&strs(&line));
            let err = String::from_utf8_lossy(&r.stderr);
            assert_eq!(r.status.code(), Some(2), "{line:?}: {err}");
            assert!(err.contains("is the input file") && err.contains(input), "{line:?}: {err}");
        }
    }
    let after: Vec<Vec<u8>> = ["task.ron", "map.txt", "demos.ron"]
        .iter()
        .map(|n| std::fs::read(dir.join(n)).unwrap())
        .collect();
    assert_eq!(before, after);
    // The inputs that are not the task's: `show --result`'s file, as the `--svg` output,
    // directly and through a link (issue 27, item 7: it was overwritten with the SVG).
    let result = dir.join("r.json");
    let json = r#"{"case": 2, "features": ["f1_demo", "f5_step"], "theta": [1.0, 0.5]}"#;
    std::fs::write(&result, json).unwrap();
    #[cfg(unix)]
    std::os::unix::fs::symlink("r.json", dir.join("r-link.svg")).unwrap();
    for out in ["r.json", "r-link.svg"] {
        let out = dir.join(out);
        if !out.exists() {
            continue;
        }
        let line = ["show", &task, "--result", result.to_str().unwrap(), "--svg"];
        let r = run(&[&line[..], &[out.to_str().unwrap()]].concat());
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{out:?}: {err}");
        assert!(err.contains("is the input file") && err.contains("r.json"), "{out:?}: {err}");
        assert!(r.stdout.is_empty(), "{out:?}");
        assert_eq!(std::fs::read_to_string(&result).unwrap(), json, "{out:?}");
    }
}

/// Output names of up to 255 bytes are written, although `.NAME.PID.tmp` would be
/// longer (issue 27, item 11: 245–255 bytes failed with "File name too long"), and a
/// longer one is refused before the work, naming its length; no temporary file stays.
#[test]
fn output_names_up_to_255_bytes_are_written_and_longer_ones_refused_first() {
    let dir = scratch("long-names");
    let task = copy_paper_task(&dir);
    for n in [245, 250, 254, 255] {
        let name = "n".repeat(n);
        let out = dir.join(&name);
        for line in writing(&task, out.to_str().unwrap()) {
            let r = run(&strs(&line));
            assert!(
                r.status.success(),
                "{n} bytes, {line:?}: {}",
                String::from_utf8_lossy(&r.stderr)
            );
            assert!(std::fs::metadata(&out).unwrap().len() > 0, "{n} bytes, {line:?}");
            std::fs::remove_file(&out).unwrap();
        }
    }
    let out = dir.join("n".repeat(256));
    for line in writing(&task, out.to_str().unwrap()) {
        let r = run(&strs(&line));
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{line:?}: {err}");
        assert!(err.contains("the file name has 256 bytes, more than the 255"), "{line:?}: {err}");
        assert!(r.stdout.is_empty(), "{line:?}");
    }
    assert_eq!(files_in(&dir), ["demos.ron", "map.txt", "task.ron"]);
}

#[cfg(unix)]
#[test]
fn a_symlink_output_is_written_through_and_stays_a_link() {
    let dir = scratch("symlink-out");
    let task = copy_paper_task(&dir);
    std::os::unix::fs::symlink("real.out", dir.join("link.out")).unwrap();
    let link = dir.join("link.out");
    for line in writing(&task, link.to_str().unwrap()) {
        let r = run(&strs(&line));
        assert!(r.status.success(), "{line:?}: {}", String::from_utf8_lossy(&r.stderr));
        assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink(), "{line:?}");
        assert!(std::fs::metadata(dir.join("real.out")).unwrap().len() > 0, "{line:?}");
        std::fs::remove_file(dir.join("real.out")).unwrap();
    }
    assert_eq!(files_in(&dir), ["demos.ron", "link.out", "map.txt", "task.ron"]);
}

#[cfg(unix)]
#[test]
fn a_fifo_or_a_device_output_is_written_directly_not_replaced() {
    use std::os::unix::fs::FileTypeExt;
    let dir = scratch("fifo-out");
    let fifo = dir.join("out.fifo");
    let made = Command::new("mkfifo").arg(&fifo).status();
    if made.is_ok_and(|s| s.success()) {
        for line in writing(&paper_task(), fifo.to_str().unwrap()) {
            let reader = {
                let fifo = fifo.clone();
                std::thread::spawn(move || std::fs::read(fifo).unwrap())
            };
            let r = run(&strs(&line));
            assert!(r.status.success(), "{line:?}: {}", String::from_utf8_lossy(&r.stderr));
            let read = reader.join().unwrap();
            assert!(!read.is_empty(), "{line:?}");
            assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo(), "{line:?}");
        }
        assert_eq!(files_in(&dir), ["out.fifo"]);
    }
    for line in writing(&paper_task(), "/dev/null") {
        let r = run(&strs(&line));
        assert!(r.status.success(), "{line:?}: {}", String::from_utf8_lossy(&r.stderr));
        assert!(std::fs::metadata("/dev/null").unwrap().file_type().is_char_device());
    }
    // `/dev/stdout` (a link under /proc that `canonicalize` cannot follow to a pipe).
    let r = run(&["gen-grid", "--size", "5", "--output", "/dev/stdout"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(String::from_utf8_lossy(&r.stdout).starts_with("// Generated by"));
    assert!(std::fs::symlink_metadata("/dev/stdout").unwrap().file_type().is_symlink());
    // A full device fails the run, with nothing left behind.
    let r = run(&["gen-grid", "--size", "5", "--output", "/dev/full"]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{err}");
    assert!(err.contains("writing /dev/full: No space left on device"), "{err}");
}

#[cfg(unix)]
#[test]
fn a_signal_during_the_write_leaves_no_temporary_file() {
    use std::os::unix::process::ExitStatusExt;
    for (signal, number) in [("INT", 2), ("TERM", 15)] {
        let dir = scratch(&format!("signal-{signal}"));
        let out = dir.join("grid.ron");
        let mut child = Command::new(env!("CARGO_BIN_EXE_ltl-irl"))
            .args(["gen-grid", "--size", "5", "--output", out.to_str().unwrap()])
            .env(app::files::TEST_RENAME_DELAY_ENV, "20000")
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let start = std::time::Instant::now();
        while !files_in(&dir).iter().any(|n| n.ends_with(".tmp")) {
            assert!(start.elapsed().as_secs() < 60, "no temporary file appeared");
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        let pid = child.id().to_string();
        assert!(
            Command::new("kill").args([&format!("-{signal}"), &pid]).status().unwrap().success()
        );
        let status = child.wait().unwrap();
        assert_eq!(status.signal(), Some(number), "{signal}: {status:?}");
        assert!(files_in(&dir).is_empty(), "{signal}: {:?}", files_in(&dir));
    }
}

#[test]
fn a_closed_stderr_pipe_loses_the_notes_not_the_run() {
    let dir = scratch("closed-stderr");
    let out = dir.join("out.file");
    let task = paper_task();
    let mut lines = printing(&task);
    lines.extend(writing(&task, out.to_str().unwrap()));
    lines.push(["dfa", "a U"].map(String::from).to_vec()); // an error message too
    for line in lines {
        let mut child = Command::new(env!("CARGO_BIN_EXE_ltl-irl"))
            .args(&line)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stderr.take());
        let r = child.wait_with_output().unwrap();
        let expected = if line == ["dfa", "a U"] { 2 } else { 0 };
        assert_eq!(r.status.code(), Some(expected), "{line:?}");
    }
}
