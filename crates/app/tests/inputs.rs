//! Every file a task reads and every size a user gives, on the real binary, from tables:
//! a FIFO, a device, a directory or a file over the size limit in place of any input
//! file (task, map, demonstrations, RON MDP, DRN, PRISM) is refused before it is read
//! (exit 2, naming the file and what it is); a byte-order mark at the start of any of
//! them is skipped; a grid size or a declared state count over the limit is refused with
//! the limit and the memory it would take.

mod common;
use common::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The largest input file (`mdp::input::MAX_INPUT_BYTES`).
const MAX_INPUT_BYTES: u64 = 128 << 20;

/// A fixture task copied into `dir` with the files it reads: (task file, [input files]).
fn tasks() -> Vec<(&'static str, &'static str, Vec<&'static str>)> {
    vec![
        ("paper", "task.ron", vec!["task.ron", "map.txt", "demos.ron"]),
        ("small", "chain-task.ron", vec!["chain-task.ron", "chain.ron", "chain-demos.ron"]),
        ("import", "hand-fb-drn.ron", vec!["hand-fb-drn.ron", "hand.drn"]),
        ("import", "hand-fb-prism.ron", vec!["hand-fb-prism.ron", "hand.tra", "hand.lab"]),
    ]
}

fn fixtures(group: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures").join(group)
}

/// Copies `files` of the fixture `group` into `dir`.
fn copy(group: &str, files: &[&str], dir: &Path) {
    for f in files {
        std::fs::copy(fixtures(group).join(f), dir.join(f)).unwrap();
    }
}

/// Runs `args`, killing the run after 60 s (a run that reads without bound fails here
/// instead of hanging the suite).
fn run_bounded(args: &[&str]) -> (Option<i32>, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_ltl-irl"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(60) {
            child.kill().unwrap();
            panic!("{args:?} ran for 60 s");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let out = child.wait_with_output().unwrap();
    let text = |b: Vec<u8>| String::from_utf8_lossy(&b).into_owned();
    (out.status.code(), text(out.stdout), text(out.stderr))
}

/// A replacement of an input file that must be refused, and what the message calls it.
type Replace = (&'static str, fn(&Path), &'static str);

fn replacements() -> Vec<Replace> {
    vec![
        ("a directory", |p| std::fs::create_dir(p).unwrap(), "a directory, not a regular file"),
        (
            "a FIFO",
            |p| assert!(Command::new("mkfifo").arg(p).status().unwrap().success()),
            "a FIFO (named pipe), not a regular file",
        ),
        (
            "a file over the limit",
            |p| std::fs::File::create(p).unwrap().set_len(MAX_INPUT_BYTES + 1).unwrap(),
            "over the limit of 134217728 bytes (128 MiB) for an input file",
        ),
        (
            "/dev/urandom",
            |p| {
                #[cfg(unix)]
                std::os::unix::fs::symlink("/dev/urandom", p).unwrap();
            },
            "a character device, not a regular file",
        ),
    ]
}

#[cfg(unix)]
#[test]
fn a_non_regular_or_huge_input_file_is_refused_before_reading() {
    for (group, task, files) in tasks() {
        for input in &files {
            for (what, make, needle) in replacements() {
                let dir = scratch("bad-input");
                copy(group, &files, &dir);
                let path = dir.join(input);
                std::fs::remove_file(&path).unwrap();
                make(&path);
                let task = dir.join(task);
                let (code, stdout, err) = run_bounded(&["product", task.to_str().unwrap()]);
                let case = format!("{group}/{input} as {what}");
                assert_eq!(code, Some(2), "{case}: {err}");
                assert!(err.contains(needle), "{case}: {err}");
                assert!(err.contains(input), "{case} names the file: {err}");
                assert!(stdout.is_empty(), "{case}");
            }
        }
    }
}

#[test]
fn a_byte_order_mark_at_the_start_of_any_input_file_is_skipped() {
    for (group, task, files) in tasks() {
        let dir = scratch("bom");
        copy(group, &files, &dir);
        let task = dir.join(task);
        let expected = stdout(&["product", task.to_str().unwrap(), "--format", "json"]);
        for input in &files {
            let path = dir.join(input);
            let text = std::fs::read(&path).unwrap();
            std::fs::write(&path, [&b"\xef\xbb\xbf"[..], &text].concat()).unwrap();
            let (code, out, err) =
                run_bounded(&["product", task.to_str().unwrap(), "--format", "json"]);
            assert_eq!(code, Some(0), "{group}/{input} with a BOM: {err}");
            assert_eq!(out, expected, "{group}/{input} with a BOM");
            std::fs::write(&path, text).unwrap();
        }
    }
}

#[test]
fn a_size_over_the_limit_is_refused_with_the_limit_and_the_memory() {
    let dir = scratch("sizes");
    let out = dir.join("g.ron");
    let out = out.to_str().unwrap();
    for (size, memory) in [
        ("65536", "6.4 TB"),
        ("5000", "37.5 GB"),
        ("1025", "1.6 GB"),
        ("4294967296", "EB"),
        ("18446744073709551615", "EB"),
    ] {
        let (code, _, err) = run_bounded(&["gen-grid", "--size", size, "--output", out]);
        assert_eq!(code, Some(2), "--size {size}: {err}");
        for needle in [
            &format!("size {size}"),
            "over the limit of 1048576 states",
            &format!("{memory} of memory"),
            "use a size of at most 1024",
        ] {
            assert!(err.contains(needle), "--size {size}: no {needle:?} in {err}");
        }
        assert!(!err.contains("panicked"), "{err}");
    }
    assert!(files_in(&dir).is_empty());
    // The state count a model file declares, before anything is allocated for it.
    copy("import", &["hand-fb-drn.ron", "hand.drn", "hand-fb-prism.ron", "hand.lab"], &dir);
    std::fs::write(dir.join("hand.tra"), "4000000000 1 1\n0 0 0 1\n").unwrap();
    let drn = std::fs::read_to_string(dir.join("hand.drn")).unwrap();
    let at = drn.find("@nr_states").unwrap();
    let end = at + drn[at..].find('\n').unwrap() + 1;
    let count_end = end + drn[end..].find('\n').unwrap();
    std::fs::write(dir.join("hand.drn"), format!("{}9999999999{}", &drn[..end], &drn[count_end..]))
        .unwrap();
    for (task, needle) in [
        ("hand-fb-prism.ron", "hand.tra:1: the header declares"),
        ("hand-fb-drn.ron", "@nr_states"),
    ] {
        let (code, _, err) = run_bounded(&["product", dir.join(task).to_str().unwrap()]);
        assert_eq!(code, Some(2), "{task}: {err}");
        assert!(err.contains(needle) && err.contains("over the limit of 1048576 states"), "{err}");
    }
}

/// `show --result` reads its result file as every input is read (issue 27, item 7: a
/// FIFO hung, `/dev/zero` grew to 2 GB, a BOM was not skipped): refused before reading
/// when it is not a regular file or too large, and read past a byte-order mark.
#[cfg(unix)]
#[test]
fn a_result_file_is_read_as_every_input_is() {
    let task = fixtures("paper").join("task.ron");
    let task = task.to_str().unwrap();
    let dir = scratch("result-input");
    let result = dir.join("r.json");
    let json = r#"{"case": 2, "features": ["f1_demo", "f5_step"], "theta": [1.0, 0.5]}"#;
    std::fs::write(&result, json).unwrap();
    let show = |result: &Path| run_bounded(&["show", task, "--result", result.to_str().unwrap()]);
    let (code, expected, err) = show(&result);
    assert_eq!(code, Some(0), "{err}");
    std::fs::write(&result, [&b"\xef\xbb\xbf"[..], json.as_bytes()].concat()).unwrap();
    let (code, out, err) = show(&result);
    assert_eq!(code, Some(0), "a result with a BOM: {err}");
    assert_eq!(out, expected, "a result with a BOM");
    let mut kinds = replacements();
    kinds.push((
        "/dev/zero",
        |p| std::os::unix::fs::symlink("/dev/zero", p).unwrap(),
        "a character device, not a regular file",
    ));
    for (what, make, needle) in kinds {
        std::fs::remove_file(&result).ok();
        std::fs::remove_dir(&result).ok();
        make(&result);
        let (code, out, err) = show(&result);
        assert_eq!(code, Some(2), "a result that is {what}: {err}");
        assert!(err.contains(&format!("--result {}", result.display())), "{what}: {err}");
        assert!(err.contains(needle), "{what}: {err}");
        assert!(out.is_empty(), "{what}");
    }
}
