//! `ltl-irl dfa --semantics`: `co-safe` (the default) prints the automaton as before,
//! `ltlf` reads any formula on finite traces and says so in JSON, HOA and DOT, and a
//! formula that is not co-safe is pointed to `--semantics ltlf`.

mod common;
use common::*;

#[test]
fn the_default_semantics_is_co_safe_and_prints_the_same_bytes() {
    for format in ["json", "hoa", "dot"] {
        let default = stdout(&["dfa", "a U (b & X c)", "--format", format]);
        let co_safe =
            stdout(&["dfa", "a U (b & X c)", "--format", format, "--semantics", "co-safe"]);
        assert_eq!(default, co_safe, "{format}");
    }
    let d = json(&["dfa", "F a", "--format", "json"]);
    assert!(d.get("semantics").is_none(), "{d}");
}

#[test]
fn ltlf_builds_the_finite_trace_dfa_of_any_formula() {
    // G (a -> WX b): after every a, b at the next position if there is one.
    let d = json(&["dfa", "G (a -> WX b)", "--semantics", "ltlf", "--format", "json"]);
    assert_eq!(d["semantics"], "ltlf");
    assert_eq!(d["states"], 3);
    assert_eq!(d["accepting"], serde_json::json!([0, 1]));
    assert_eq!(d["rejecting"], serde_json::json!([2]));
    let hoa = stdout(&["dfa", "G a", "--semantics", "ltlf", "--format", "hoa"]);
    for needle in ["HOA: v1", "States: 2", "ltl-irl-semantics: ltlf", "finite words", "--END--"] {
        assert!(hoa.contains(needle), "{needle}: {hoa}");
    }
    assert!(!hoa.contains("terminal"), "{hoa}");
    let dot = stdout(&["dfa", "G a", "--semantics", "ltlf"]);
    assert!(dot.contains("finite traces (LTLf)"), "{dot}");
}

#[test]
fn a_formula_that_is_not_co_safe_names_the_ltlf_semantics() {
    let out = run(&["dfa", "G a"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("is not co-safe") && err.contains('^'), "{err}");
    assert!(err.contains("`--semantics ltlf` accepts it"), "{err}");
    // Not for a formula that does not parse.
    let err = String::from_utf8_lossy(&run(&["dfa", "a U"]).stderr).to_string();
    assert!(!err.contains("--semantics"), "{err}");
}

#[test]
fn an_unknown_semantics_is_bad_usage() {
    let out = run(&["dfa", "F a", "--semantics", "finite"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("co-safe") && err.contains("ltlf"), "{err}");
}
