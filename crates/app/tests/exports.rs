//! `export-problem` and `export-drn` write the same bytes they always did (the formats of
//! `docs/problem-format.md` and Storm's DRN), to a file and to stdout alike. Two tables:
//! small exports compared with committed golden files in `tests/golden/` (readable diffs),
//! and the paper task's exports pinned by length and FNV-1a hash (too large to commit).
//! Both were recorded with the binary that built the whole document in memory, before the
//! exports streamed (issue 21 item 4); the DRN of the Case 3 policy again when DRN
//! probabilities took their short form (`3.2e-11`, not 10 zeros: issue 27, item 13; the
//! same numbers).
//!
//! A deliberate change of a format regenerates them: the golden file with the command in
//! its row (`--output crates/app/tests/golden/NAME`), the hash from the failure message;
//! and `docs/problem-format.md` says what changed.

mod common;
use app::files::fnv1a;
use common::*;
use std::path::PathBuf;

/// A file of `fixtures/`.
fn fixtures(rel: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(rel)
        .to_str()
        .expect("utf-8 path")
        .to_string()
}

/// The bytes `args` (with `--output OUT` appended) writes to stdout (`OUT` = `-`) and to
/// a file, checked to be the same.
fn exported(args: &[&str]) -> Vec<u8> {
    let mut line: Vec<&str> = args.to_vec();
    line.extend(["--output", "-", "--quiet"]);
    let out = run(&line);
    assert!(out.status.success(), "{line:?}: {}", String::from_utf8_lossy(&out.stderr));
    let dir = scratch("exports");
    let file = dir.join("out");
    let n = line.len();
    line[n - 2] = file.to_str().unwrap();
    let written = run(&line);
    assert!(written.status.success(), "{line:?}: {}", String::from_utf8_lossy(&written.stderr));
    let bytes = std::fs::read(&file).unwrap();
    assert!(bytes == out.stdout, "{args:?}: the file and stdout differ");
    assert_eq!(files_in(&dir), ["out"], "{args:?}: no temporary file is left");
    bytes
}

#[test]
fn small_exports_are_the_bytes_of_the_golden_files() {
    let chain = fixtures("small/chain-task.ron");
    let table: &[(&str, &[&str])] = &[
        ("chain-case1.json", &["export-problem", &chain, "--case", "1", "--features", "demo,step"]),
        (
            "chain-case3.json",
            &[
                "export-problem",
                &chain,
                "--case",
                "3",
                "--features",
                "demo,auto_accept,auto_progress,step",
            ],
        ),
        ("chain-uniform.drn", &["export-drn", &chain, "--policy", "uniform"]),
        ("chain-product.drn", &["export-drn", &chain, "--product-mdp"]),
    ];
    for (name, args) in table {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden").join(name);
        let golden = std::fs::read_to_string(&path).unwrap();
        let got = String::from_utf8(exported(args)).expect("utf-8 export");
        assert!(
            got == golden,
            "{args:?} differs from {}:\n--- got\n{got}\n--- golden\n{golden}",
            path.display()
        );
    }
}

#[test]
fn the_paper_task_exports_keep_their_length_and_hash() {
    let task = paper_task();
    let maze = fixtures("import/maze-task.ron");
    let table: &[(&[&str], usize, u64)] = &[
        (&["export-problem", &task, "--case", "1"], 141_788, 0x44c4_0237_7bd9_c17e),
        (&["export-problem", &task, "--case", "2"], 569_170, 0x2d28_c319_86ed_437a),
        (&["export-problem", &task, "--case", "3"], 569_171, 0x0fbd_e742_03dd_b3a4),
        (
            &["export-problem", &task, "--case", "3", "--mu", "0.5", "--formula", "F y"],
            141_941,
            0x7da8_fd3e_7c92_0c92,
        ),
        // The maze's rows of 13 × 0.07692307692 (1e-11 short of 1) are divided by their
        // sum on load (`mdp::NORMALISE_ABOVE`): 1/13 to every digit since issue 27, in
        // this and the maze's DRN exports below.
        (&["export-problem", &maze, "--case", "2"], 19_324, 0x5882_9deb_eccb_e0a4),
        (&["export-drn", &task, "--policy", "uniform"], 31_386, 0xc231_a7ae_186e_971b),
        (&["export-drn", &task, "--product-mdp"], 44_387, 0x6ea2_addc_3a0c_1388),
        (
            &["export-drn", &task, "--case", "3", "--theta", "25,1.8,1,1.4,27.6"],
            59_043,
            0x26b8_771e_c53b_9b60,
        ),
        (&["export-drn", &maze, "--product-mdp"], 1_841, 0xdf6d_0a39_57a4_69e6),
        (&["export-drn", &maze, "--policy", "optimal"], 960, 0x5365_7d97_3b35_2177),
    ];
    for &(args, len, hash) in table {
        let bytes = exported(args);
        assert_eq!(
            (bytes.len(), fnv1a(&bytes)),
            (len, hash),
            "{args:?}: length {} and FNV-1a {:#018x} instead of {len} and {hash:#018x}",
            bytes.len(),
            fnv1a(&bytes)
        );
    }
}
