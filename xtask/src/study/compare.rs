//! The tolerant comparison behind `reproduce-paper --check` and `robustness --check`.
//!
//! Two generated files agree when, after dropping volatile parts, their texts match
//! token by token: numbers a (committed) and b (regenerated) agree when
//! |a − b| ≤ [`REL_TOL`]·max(1, |a|), everything else must be identical.
//!
//! Volatile parts, which never take part in the comparison:
//! * JSON: the values of the keys in [`VOLATILE_KEYS`] (timings);
//! * Markdown and SVG: a line containing [`VOLATILE_MARK`], and a number followed by the
//!   unit ` s` (a timing in seconds, e.g. `0.42 s`).

use std::path::Path;

/// The relative tolerance of numbers: |a − b| ≤ REL_TOL·max(1, |a|).
pub const REL_TOL: f64 = 1e-6;

/// JSON keys whose values are timings, excluded from the comparison.
pub const VOLATILE_KEYS: [&str; 2] = ["seconds", "total_seconds"];

/// A line of Markdown or SVG containing this is excluded from the comparison.
pub const VOLATILE_MARK: &str = "<!-- volatile";

fn close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= REL_TOL * a.abs().max(1.0)
}

/// A piece of text: a number, a timing (a number followed by ` s`) or anything else.
#[derive(Clone, Debug, PartialEq)]
enum Token<'a> {
    Number(f64, &'a str),
    Text(&'a str),
}

/// Splits text into numbers and the text between them, dropping timings.
fn tokens(text: &str) -> Vec<(usize, Token<'_>)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let (mut i, mut text_start, mut line) = (0, 0, 1);
    let mut text_line = 1;
    while i < b.len() {
        let starts_number =
            b[i].is_ascii_digit() || (b[i] == b'-' && i + 1 < b.len() && b[i + 1].is_ascii_digit());
        if !starts_number {
            if b[i] == b'\n' {
                line += 1;
            }
            i += 1;
            continue;
        }
        let start = i;
        i += 1;
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
        }
        if i + 1 < b.len() && b[i] == b'.' && b[i + 1].is_ascii_digit() {
            i += 1;
            while i < b.len() && b[i].is_ascii_digit() {
                i += 1;
            }
        }
        if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
            let mut j = i + 1;
            if j < b.len() && (b[j] == b'-' || b[j] == b'+') {
                j += 1;
            }
            if j < b.len() && b[j].is_ascii_digit() {
                while j < b.len() && b[j].is_ascii_digit() {
                    j += 1;
                }
                i = j;
            }
        }
        if start > text_start {
            out.push((text_line, Token::Text(&text[text_start..start])));
        }
        let s = &text[start..i];
        let timing = b.get(i) == Some(&b' ')
            && b.get(i + 1) == Some(&b's')
            && !b.get(i + 2).is_some_and(|c| c.is_ascii_alphanumeric());
        if !timing {
            out.push((line, Token::Number(s.parse().unwrap_or(f64::NAN), s)));
        }
        text_start = i;
        text_line = line;
    }
    if text_start < b.len() {
        out.push((text_line, Token::Text(&text[text_start..])));
    }
    out
}

/// Compares two texts (Markdown, SVG) as described in the module docs; `Err` names the
/// first difference.
pub fn compare_text(committed: &str, fresh: &str) -> Result<(), String> {
    let strip = |s: &str| -> String {
        s.lines().filter(|l| !l.contains(VOLATILE_MARK)).collect::<Vec<_>>().join("\n")
    };
    let (a, b) = (strip(committed), strip(fresh));
    let (ta, tb) = (tokens(&a), tokens(&b));
    for ((la, x), (_, y)) in ta.iter().zip(&tb) {
        let same = match (x, y) {
            (Token::Number(p, _), Token::Number(q, _)) => close(*p, *q),
            (Token::Text(p), Token::Text(q)) => p == q,
            _ => false,
        };
        if !same {
            let show = |t: &Token<'_>| match t {
                Token::Number(_, s) => s.to_string(),
                Token::Text(s) => format!("{:?}", s.chars().take(60).collect::<String>()),
            };
            return Err(format!("line {la}: committed {} but regenerated {}", show(x), show(y)));
        }
    }
    if ta.len() != tb.len() {
        return Err(format!(
            "the committed file has {} tokens and the regenerated one {}",
            ta.len(),
            tb.len()
        ));
    }
    Ok(())
}

/// Compares two JSON documents: numbers with the tolerance, timings skipped.
pub fn compare_json(committed: &str, fresh: &str) -> Result<(), String> {
    let a: serde_json::Value =
        serde_json::from_str(committed).map_err(|e| format!("the committed file: {e}"))?;
    let b: serde_json::Value =
        serde_json::from_str(fresh).map_err(|e| format!("the regenerated file: {e}"))?;
    compare_value(&a, &b, "$")
}

fn compare_value(a: &serde_json::Value, b: &serde_json::Value, at: &str) -> Result<(), String> {
    use serde_json::Value as V;
    match (a, b) {
        (V::Number(x), V::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap_or(f64::NAN), y.as_f64().unwrap_or(f64::NAN));
            if close(x, y) {
                Ok(())
            } else {
                Err(format!("{at}: committed {x} but regenerated {y}"))
            }
        }
        (V::Array(x), V::Array(y)) => {
            if x.len() != y.len() {
                return Err(format!(
                    "{at}: {} entries committed, {} regenerated",
                    x.len(),
                    y.len()
                ));
            }
            for (i, (p, q)) in x.iter().zip(y).enumerate() {
                compare_value(p, q, &format!("{at}[{i}]"))?;
            }
            Ok(())
        }
        (V::Object(x), V::Object(y)) => {
            for k in x.keys().chain(y.keys()) {
                if VOLATILE_KEYS.contains(&k.as_str()) {
                    continue;
                }
                match (x.get(k), y.get(k)) {
                    (Some(p), Some(q)) => compare_value(p, q, &format!("{at}.{k}"))?,
                    (Some(_), None) => return Err(format!("{at}.{k}: not regenerated")),
                    (None, _) => return Err(format!("{at}.{k}: not in the committed file")),
                }
            }
            Ok(())
        }
        _ if a == b => Ok(()),
        _ => Err(format!("{at}: committed {a} but regenerated {b}")),
    }
}

/// Compares the file `name` of the committed folder with the regenerated one.
pub fn compare_file(committed_dir: &Path, fresh_dir: &Path, name: &str) -> Result<(), String> {
    let committed = std::fs::read_to_string(committed_dir.join(name))
        .map_err(|e| format!("{}: {e}", committed_dir.join(name).display()))?;
    let fresh = std::fs::read_to_string(fresh_dir.join(name))
        .map_err(|e| format!("{}: {e}", fresh_dir.join(name).display()))?;
    let r = if name.ends_with(".json") {
        compare_json(&committed, &fresh)
    } else {
        compare_text(&committed, &fresh)
    };
    r.map_err(|e| format!("{}: {e}", committed_dir.join(name).display()))
}

/// Compares the files `names` of `committed` with those of `fresh`; the error starts
/// with `not_up_to_date` (the command's "not up to date: run `cargo xtask …` and commit")
/// and names the first difference.
pub fn check_dir(
    committed: &Path,
    fresh: &Path,
    names: &[String],
    not_up_to_date: &str,
) -> anyhow::Result<()> {
    for name in names {
        if let Err(e) = compare_file(committed, fresh, name) {
            anyhow::bail!(
                "{not_up_to_date} (numbers compared with |a − b| ≤ {REL_TOL:e}·max(1, |a|), \
                 timings excluded; first difference: {e})"
            );
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_within_the_tolerance_agree_and_beyond_it_differ() {
        assert!(compare_text("min 0.5000001 at r1c2", "min 0.5 at r1c2").is_ok());
        assert!(compare_text("x 1e-9", "x 1.0000001e-9").is_ok());
        let e = compare_text("a\nmin 0.51", "a\nmin 0.5").unwrap_err();
        assert!(e.contains("line 2") && e.contains("0.51"), "{e}");
        assert!(compare_text("case r1c2", "case r1c3").is_err());
        assert!(compare_text("Case 1", "Case 1 more").is_err());
    }

    #[test]
    fn timings_and_volatile_lines_are_skipped() {
        assert!(compare_text("took 0.42 s, J 3", "took 17.3 s, J 3").is_ok());
        assert!(
            compare_text(
                "in 12 s on 2 cores <!-- volatile -->\nx",
                "in 9 s on 8 cores <!-- volatile -->\nx"
            )
            .is_ok()
        );
        // `2 steps` is no timing.
        assert!(compare_text("2 steps", "3 steps").is_err());
    }

    #[test]
    fn json_compares_numbers_with_tolerance_and_skips_seconds() {
        let a = r#"{"j": 1.0, "seconds": 3.0, "v": [1, "R", null]}"#;
        assert!(
            compare_json(a, r#"{"j": 1.0000001, "seconds": 9.0, "v": [1, "R", null]}"#).is_ok()
        );
        let e = compare_json(a, r#"{"j": 1.1, "seconds": 3.0, "v": [1, "R", null]}"#).unwrap_err();
        assert!(e.starts_with("$.j"), "{e}");
        assert!(compare_json(a, r#"{"j": 1.0, "seconds": 3.0, "v": [1, "Y", null]}"#).is_err());
        assert!(compare_json(a, r#"{"j": 1.0, "v": [1, "R", null], "w": 2}"#).is_err());
    }
}
