//! What a RON syntax error says besides the parser's own words: the field being read
//! (`learning.gamma`, found by scanning the text up to the error) and a hint of what to
//! write there. RON's messages for most mistakes are a bare "Expected float" or
//! "Expected comma"; with the field and an example a user can fix the line at once.

use ron::error::Error;

/// The parser's message for `code` at `line`:`col` (1-based) of `text`, with the field
/// path being read there and a hint where one helps.
pub(crate) fn explain(text: &str, line: usize, col: usize, code: &Error) -> String {
    let message = code.to_string();
    let field = field_at(text, offset_of(text, line, col));
    let hint = hint(code);
    match (field.is_empty(), hint) {
        (true, None) => message,
        (true, Some(h)) => format!("{message}; {h}"),
        (false, None) => format!("{message} (reading `{field}`)"),
        (false, Some(h)) => format!("{message} (reading `{field}`); {h}"),
    }
}

/// What to write instead, for the errors whose message alone does not say.
fn hint(code: &Error) -> Option<&'static str> {
    Some(match code {
        Error::ExpectedFloat => "write a number such as 0.9 or 1e-3",
        Error::ExpectedInteger | Error::IntegerOutOfBounds => {
            "write a whole number in range, such as 500"
        }
        Error::ExpectedString | Error::ExpectedStringEnd => {
            "write text in double quotes, such as \"map.txt\""
        }
        Error::ExpectedArray => "write a list in square brackets, such as [\"y\"]",
        Error::ExpectedArrayEnd => "close the list with `]`, with commas between its items",
        Error::ExpectedMap => "write a map in braces, such as {'.': [\"w\"], 'R': [\"r\"]}",
        Error::ExpectedMapColon => "write each map entry as key: value",
        Error::ExpectedMapEnd => "close the map with `}`, with commas between its entries",
        Error::ExpectedComma => {
            "put a comma after the previous value (fields and items are separated by commas)"
        }
        Error::ExpectedBoolean => "write true or false",
        Error::ExpectedChar => "write one character in single quotes, such as 'R'",
        Error::ExpectedStructLikeEnd => {
            "close the parentheses with `)`, with commas between the fields; a field may be \
             misspelt or misplaced"
        }
        Error::ExpectedStructLike | Error::ExpectedNamedStructLike(_) => {
            "write the fields in parentheses, such as Gd(step: 0.05), Random(seed: 7) or \
             (gamma: 0.9)"
        }
        Error::ExpectedIdentifier => "write a field name or an enum variant here",
        Error::Eof => "the file ends too early: a closing bracket or a value is missing",
        Error::TrailingCharacters => "remove what follows the closing `)` of the task",
        _ => return None,
    })
}

/// The byte offset of 1-based `line`:`col` (a column counts characters) in `text`,
/// clamped to its length.
fn offset_of(text: &str, line: usize, col: usize) -> usize {
    let start: usize = text.split_inclusive('\n').take(line.saturating_sub(1)).map(str::len).sum();
    let rest = text.get(start..).unwrap_or("");
    let within: usize = rest.chars().take(col.saturating_sub(1)).map(char::len_utf8).sum();
    (start + within).min(text.len())
}

/// The path of struct fields open at byte `at` of RON `text`: `learning.gamma` inside
/// `learning: (gamma: …`. Strings, characters and comments are skipped; a field name is
/// an identifier followed by `:` directly inside parentheses.
fn field_at(text: &str, at: usize) -> String {
    // One frame per open bracket: its kind and the field last named in it.
    let mut stack: Vec<(char, Option<String>)> = vec![('(', None)];
    let b = text.as_bytes();
    let mut i = 0;
    let mut word: Option<(usize, usize)> = None;
    while i < at.min(b.len()) {
        let c = b[i];
        match c {
            b'"' => {
                i += 1;
                while i < b.len() && b[i] != b'"' {
                    i += if b[i] == b'\\' { 2 } else { 1 };
                }
                word = None;
            }
            b'\'' => {
                // A character literal: 'x', '\'' or a multi-byte character.
                i += 1;
                while i < b.len() && b[i] != b'\'' {
                    i += if b[i] == b'\\' { 2 } else { 1 };
                }
                word = None;
            }
            b'/' if b.get(i + 1) == Some(&b'/') => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'/' if b.get(i + 1) == Some(&b'*') => {
                i += 2;
                while i + 1 < b.len() && !(b[i] == b'*' && b[i + 1] == b'/') {
                    i += 1;
                }
                i += 1;
                word = None;
            }
            b'(' | b'[' | b'{' => {
                stack.push((c as char, None));
                word = None;
            }
            b')' | b']' | b'}' => {
                if stack.len() > 1 {
                    stack.pop();
                }
                word = None;
            }
            b':' => {
                if let (Some((s, e)), Some(top)) = (word, stack.last_mut()) {
                    if top.0 == '(' {
                        top.1 = Some(text[s..e].to_string());
                    }
                }
                word = None;
            }
            b',' => {
                if let Some(top) = stack.last_mut() {
                    if top.0 == '(' {
                        top.1 = None;
                    }
                }
                word = None;
            }
            c if c.is_ascii_alphanumeric() || c == b'_' => {
                let s = i;
                while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                    i += 1;
                }
                word = Some((s, i));
                continue;
            }
            c if c.is_ascii_whitespace() => {}
            _ => word = None,
        }
        i += 1;
    }
    stack.iter().filter_map(|(_, f)| f.as_deref()).collect::<Vec<_>>().join(".")
}

#[cfg(test)]
mod tests {
    use super::*;

    const TASK: &str = "// a task\n(\n    name: \"p, (q)\",\n    model: Grid(\n        legend: {'(': [\"w\"]},\n        slip: x,\n    ),\n    learning: (gamma: \"x\"),\n)\n";

    fn at(needle: &str) -> usize {
        TASK.find(needle).unwrap()
    }

    #[test]
    fn the_field_path_is_found_past_strings_characters_and_comments() {
        assert_eq!(field_at(TASK, at("x,\n")), "model.slip");
        assert_eq!(field_at(TASK, at("\"x\")")), "learning.gamma");
        assert_eq!(field_at(TASK, at("\"p, (q)\"") + 1), "name");
        assert_eq!(field_at(TASK, at("[\"w\"]")), "model.legend");
        assert_eq!(field_at(TASK, 0), "");
    }

    #[test]
    fn a_bare_expected_error_gains_its_field_and_a_hint() {
        let (line, col) = (8, 23);
        assert_eq!(offset_of(TASK, line, col), at("\"x\")"));
        let m = explain(TASK, line, col, &Error::ExpectedFloat);
        assert_eq!(
            m,
            "Expected float (reading `learning.gamma`); write a number such as 0.9 or 1e-3"
        );
        // An error whose message says enough keeps it, with the field.
        let m = explain(TASK, 6, 15, &Error::Message("custom".into()));
        assert_eq!(m, "custom (reading `model.slip`)");
    }
}
