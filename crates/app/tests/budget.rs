//! The solves' budgets on the real binary: a solve past its time limit (or its iteration
//! limit) is a failed run, exit 1, whose message names the solve, its residual and the
//! flag that raises the limit; the flags exist on every command that solves, and a limit
//! that is not a positive number of seconds is bad usage (exit 2).

mod common;
use common::*;

/// Runs `args`, expects exit `code` and every needle in stderr, nothing on stdout and no
/// file in `dir`.
fn fails_in(dir: &std::path::Path, args: &[&str], code: i32, needles: &[&str]) {
    let out = run(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: stderr lacks {n:?}:\n{err}");
    }
    assert!(out.stdout.is_empty(), "{args:?}: {}", String::from_utf8_lossy(&out.stdout));
    assert!(files_in(dir).is_empty(), "{args:?}: {:?}", files_in(dir));
}

#[test]
fn a_solve_past_its_time_limit_is_a_failed_run_naming_the_flag() {
    let task = paper_task();
    let dir = scratch("budget-time");
    let out = dir.join("r.json");
    let out = out.to_str().unwrap();
    let limit = ["--solve-time-limit", "1e-9"];
    let q = ["the softmax fixed point of Eq. (3)", "time limit of 1e-9 s", "residual"];
    let flag = "--solve-time-limit SECONDS";
    let learn = [&["learn", &task, "--case", "3", "--output", out][..], &limit].concat();
    fails_in(&dir, &learn, 1, &[&q[..], &[flag]].concat());
    let objective = [&["objective", &task, "--case", "2", "--theta", "1,1,1,1,1"][..], &limit];
    fails_in(&dir, &objective.concat(), 1, &[&q[..], &[flag]].concat());
    let learned = ["evaluate", &task, "--case", "2", "--theta", "1,1,1,1,1"];
    fails_in(&dir, &[&learned[..], &limit].concat(), 1, &[q[0], flag]);
    // P_max by interval iteration: its own message, the same flag (on a slippery grid,
    // where graph analysis alone does not answer, as it does on the paper's task).
    let grid_dir = scratch("budget-time-grid");
    let grid = slippery_grid(&grid_dir);
    let optimal = ["evaluate", &grid, "--policy", "optimal"];
    fails_in(&dir, &[&optimal[..], &limit].concat(), 1, &["interval iteration for P_max", flag]);
    let drn = dir.join("m.drn");
    let export = ["export-drn", &grid, "--policy", "optimal", "--output", drn.to_str().unwrap()];
    fails_in(&dir, &[&export[..], &limit].concat(), 1, &["P_max", flag]);
    // The same commands within the default budget succeed.
    assert!(run(&["evaluate", &grid, "--policy", "optimal"]).status.success());
}

/// The flags that the solvers' messages name exist on every command that solves (the
/// messages themselves are checked in the solvers' tests).
#[test]
fn every_command_that_solves_has_the_budget_flags() {
    for cmd in ["learn", "objective", "evaluate", "export-drn"] {
        let help = stdout(&[cmd, "--help"]);
        for flag in
            ["--solve-time-limit <SECONDS>", "--newton-max-iters <N>", "--linear-max-iters <N>"]
        {
            assert!(help.contains(flag), "{cmd} --help lacks {flag}:\n{help}");
        }
    }
}

#[test]
fn a_time_limit_that_is_not_a_positive_number_of_seconds_is_bad_usage() {
    let task = paper_task();
    let dir = scratch("budget-usage");
    for bad in ["0", "-1", "NaN", "soon"] {
        let args = ["evaluate", &task, "--policy", "uniform", "--solve-time-limit", bad];
        fails_in(&dir, &args, 2, &["--solve-time-limit"]);
    }
    let inf = ["evaluate", &task, "--policy", "uniform", "--solve-time-limit", "inf"];
    assert!(run(&inf).status.success());
}

/// Every numeric flag out of its range is bad usage (exit 2) before any work: the error
/// names the flag and the range (issue 27, item 8: `--newton-max-iters 0` was accepted
/// and made a 0.04 s fit take 20 s). One row per flag and bad value.
#[test]
fn every_numeric_flag_out_of_its_range_is_bad_usage_naming_the_flag_and_the_range() {
    let task = paper_task();
    let dir = scratch("flag-ranges");
    let out = dir.join("g.ron");
    let out = out.to_str().unwrap();
    let learn = ["learn", &task, "--case", "2"];
    let optimal = ["evaluate", &task, "--policy", "optimal"];
    let gen_grid = ["gen-grid", "--output", out];
    let rows: &[(&[&str], &str, &str, &str)] = &[
        (&learn, "--newton-max-iters", "0", "use a whole number ≥ 1"),
        (&learn, "--newton-max-iters", "-3", "is not a whole number ≥ 1"),
        (&learn, "--linear-max-iters", "0", "use a whole number ≥ 1"),
        (&learn, "--reach-max-iters", "0", "use a whole number ≥ 1"),
        (&optimal, "--reach-max-iters", "0", "use a whole number ≥ 1"),
        (&optimal, "--reach-precision", "0", "0 is not in (0, 1)"),
        (&optimal, "--reach-precision", "1", "1 is not in (0, 1)"),
        (&optimal, "--reach-precision", "-1e300", "-1e300 is not in (0, 1)"),
        (&optimal, "--reach-precision", "NaN", "NaN is not in (0, 1)"),
        (&optimal, "--solve-time-limit", "0", "a positive number of seconds"),
        (&["product", &task], "--max-states", "0", "use a whole number ≥ 1"),
        (&["dfa", "F a"], "--max-states", "0", "use a whole number ≥ 1"),
        (&["dfa", "F a"], "--max-table-entries", "0", "use a whole number ≥ 1"),
        (&["show", &task], "--max-table-entries", "0", "use a whole number ≥ 1"),
        (&learn, "--mu", "-1", "is not ≥ 0"),
        (&["learn", &task, "--case", "2", "--optimizer", "gd"], "--step", "0", "is not > 0"),
        (&[&gen_grid[..], &["--size", "5"]].concat(), "--slip", "1", "in [0, 1)"),
        (&[&gen_grid[..], &["--size", "5"]].concat(), "--obstacles", "1", "not in [0, 1)"),
        (&[&gen_grid[..], &["--size", "5"]].concat(), "--obstacles", "-0.5", "not in [0, 1)"),
        (&gen_grid, "--size", "2", "use N ≥ 3"),
    ];
    for (args, flag, value, range) in rows {
        let line = [args, &[*flag, *value][..]].concat();
        let start = std::time::Instant::now();
        fails_in(&dir, &line, 2, &[flag, range]);
        // Refused before the work (the Newton row ran for 20 s when it was accepted).
        assert!(start.elapsed().as_secs() < 10, "{line:?}: {:?}", start.elapsed());
    }
    // The smallest value in range is accepted.
    for args in [
        &["evaluate", &task, "--policy", "uniform", "--newton-max-iters", "1"][..],
        &["evaluate", &task, "--policy", "uniform", "--linear-max-iters", "1"],
        &["dfa", "F a", "--max-states", "7"],
    ] {
        let out = run(args);
        assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    }
}
