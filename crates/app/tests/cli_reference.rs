//! README.md's "CLI reference" section lists every subcommand of `ltl-irl --help` with its
//! one-line description, every subcommand has a `--help`, and those of the learning side
//! explain their inputs with an example on the paper's fixture. When the list drifts, the failure prints the section to paste.

mod common;
use common::*;

/// (name, description) of the subcommands in `ltl-irl --help`.
fn subcommands() -> Vec<(String, String)> {
    let help = stdout(&["--help"]);
    let mut lines = help.lines().skip_while(|l| !l.starts_with("Commands:")).skip(1);
    let mut out = Vec::new();
    for line in lines.by_ref() {
        if line.trim().is_empty() {
            break;
        }
        let line = line.trim_start();
        let (name, desc) = line.split_once(char::is_whitespace).unwrap_or((line, ""));
        if name != "help" {
            out.push((name.to_string(), desc.trim().to_string()));
        }
    }
    out
}

/// The README section as it should be.
fn expected_section(cmds: &[(String, String)]) -> String {
    let mut s = String::from(
        "## CLI reference\n\n\
         One binary, `ltl-irl`, with these subcommands; `ltl-irl <command> --help` explains\n\
         each one's inputs, with an example. Exit codes: 0 on success, 1 on a failed run,\n\
         2 on bad usage or bad input. Summaries go to stdout, progress and diagnostics to\n\
         stderr; `--quiet` silences stderr except for errors.\n\n\
         | command | what it does |\n|---|---|\n",
    );
    for (name, desc) in cmds {
        s.push_str(&format!("| `{name}` | {desc} |\n"));
    }
    s
}

#[test]
fn readme_cli_reference_lists_every_subcommand() {
    let cmds = subcommands();
    for want in
        ["dfa", "product", "learn", "evaluate", "objective", "export-problem", "export-drn", "show"]
    {
        assert!(cmds.iter().any(|(n, _)| n == want), "{want} missing from --help: {cmds:?}");
    }
    let readme_path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../README.md");
    let readme = std::fs::read_to_string(&readme_path).unwrap_or_default();
    let expected = expected_section(&cmds);
    assert!(
        readme.contains(&expected),
        "README.md's CLI reference is not up to date; replace its `## CLI reference` \
         section with:\n\n{expected}"
    );
}

#[test]
fn every_subcommand_help_has_an_example_on_the_paper_fixture() {
    for (name, _) in subcommands() {
        let help = stdout(&[&name, "--help"]);
        assert!(help.contains("Usage: ltl-irl"), "{name}: {help}");
        assert!(help.contains("Example:"), "{name} --help has no example:\n{help}");
        // Every command that reads a task shows it on the paper's fixture.
        if !["dfa", "gen-grid"].contains(&name.as_str()) {
            assert!(
                help.contains("fixtures/paper/task.ron"),
                "{name} --help has no example on the paper fixture:\n{help}"
            );
        }
    }
}

/// The exit-code policy of `ltl-irl --help` (its last block) is README's "Exit codes"
/// section word for word (whitespace aside).
#[test]
fn help_and_readme_state_one_exit_code_policy() {
    let words = |s: &str| s.split_whitespace().collect::<Vec<_>>().join(" ");
    let help = stdout(&["--help"]);
    let policy = &help[help.find("Exit codes:").expect("--help states the exit codes")..];
    for code in ["0  success", "1  the run failed", "2  bad usage or input"] {
        assert!(policy.contains(code), "{policy}");
    }
    let readme = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../README.md"),
    )
    .unwrap();
    let section = readme.find("## Exit codes").expect("README has an `## Exit codes` section");
    let block = &readme[section..];
    let start = block.find("```text\n").expect("a text block") + "```text\n".len();
    let end = start + block[start..].find("```").unwrap();
    assert_eq!(words(&block[start..end]), words(policy), "paste `ltl-irl --help`'s block");
}
