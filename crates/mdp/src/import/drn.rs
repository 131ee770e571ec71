//! Reading Storm's explicit DRN format, as Storm writes it (`storm --prism m.prism
//! --exportbuild m.drn`; `src/storm/io/DirectEncodingExporter.cpp`):
//!
//! ```text
//! // Exported by storm
//! @type: MDP
//! @value_type: double
//! @parameters
//!
//! @reward_models
//! coin_flips
//! @nr_states
//! 2
//! @nr_choices
//! 3
//! @model
//! state 0 [0] init
//! //[s=0]
//!     action a [1]
//!         1 : 0.5
//!         0 : 0.5
//!     action b [0]
//!         0 : 1
//! state 1 [0] goal "two words"
//! //[s=1]
//!     action __NOLABEL__ [0]
//!         1 : 1
//! ```
//!
//! * `@type` is `DTMC` or `MDP` (CTMCs, Markov automata, POMDPs and games are errors);
//!   `@value_type` is `double` or `rational` (a fraction `a/b` is read as a number);
//!   `@parameters` must be empty (parametric models are errors), and `@placeholders` is
//!   an error; `@reward_models` names are read past, as are the reward vectors `[r, …]`
//!   after `state` and `action`.
//! * States are numbered from 0 in order without gaps; a state is named by its valuation
//!   when Storm writes one as a comment `//[s=0<TAB>& d=1]` on the line after it (the name is
//!   then `s=0,d=1`), otherwise by its id (`"0"`).
//! * An action `__NOLABEL__` (Storm's mark of an unlabelled choice) and a numeric one are
//!   named by the choice's index at its state.
//! * Any other section or line is an error naming its line, as is a file that ends before
//!   `@nr_states` states or `@nr_choices` choices.

use super::{
    ImportedChoice, ImportedModel, ImportedState, at_line, parse_probability, parse_state,
};
use crate::MdpError;
use std::path::Path;

/// The kinds of model this reader accepts.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
enum Kind {
    Dtmc,
    Mdp,
}

struct Header {
    kind: Kind,
    n_states: usize,
    n_choices: Option<(usize, usize)>,
}

/// Read a DRN file.
pub fn load_drn(path: &Path) -> Result<ImportedModel, MdpError> {
    parse_drn(&super::read(path)?, path)
}

fn parse_count(
    text: Option<(usize, &str)>,
    what: &str,
    at: usize,
    path: &Path,
) -> Result<(usize, usize), MdpError> {
    match text {
        Some((l, t)) => t.trim().parse::<usize>().map(|n| (n, l)).map_err(|e| {
            let why = match e.kind() {
                std::num::IntErrorKind::PosOverflow => {
                    format!("`{}` is too large a count for an integer", t.trim())
                }
                _ => format!("`{}` is not a number", t.trim()),
            };
            at_line(path, l, format!("{why}; {what} takes a count on the next line"))
        }),
        None => Err(at_line(path, at, format!("the file ends after {what}; it is truncated"))),
    }
}

fn parse_header<'t>(
    lines: &mut impl Iterator<Item = (usize, &'t str)>,
    path: &Path,
) -> Result<(Header, usize), MdpError> {
    let mut kind = None;
    let mut n_states = None;
    let mut n_choices = None;
    let mut last = 0;
    while let Some((l, line)) = lines.next() {
        last = l;
        let t = line.trim();
        if t.is_empty() || t.starts_with("//") {
            continue;
        }
        if let Some(ty) = t.strip_prefix("@type:") {
            if kind.is_some() {
                return Err(at_line(path, l, "@type is declared twice; keep one"));
            }
            kind = Some(match ty.trim() {
                "DTMC" => Kind::Dtmc,
                "MDP" => Kind::Mdp,
                other => {
                    return Err(at_line(
                        path,
                        l,
                        format!(
                            "model type `{other}` is not supported; only DTMC and MDP models \
                             can be learned on (export a discrete-time model)"
                        ),
                    ));
                }
            });
        } else if let Some(vt) = t.strip_prefix("@value_type:") {
            let vt = vt.trim();
            if vt != "double" && vt != "rational" {
                return Err(at_line(
                    path,
                    l,
                    format!(
                        "value type `{vt}` is not supported; export with `double` or \
                         `rational` values (instantiate the parameters first)"
                    ),
                ));
            }
        } else if t == "@parameters" {
            if let Some((pl, p)) = lines.next() {
                last = pl;
                if !p.trim().is_empty() {
                    return Err(at_line(
                        path,
                        pl,
                        format!(
                            "parametric models are not supported (parameters `{}`); \
                             instantiate the parameters before exporting",
                            p.trim()
                        ),
                    ));
                }
            }
        } else if t == "@reward_models" {
            // The names are read past: rewards are not used for learning.
            if let Some((rl, _)) = lines.next() {
                last = rl;
            }
        } else if t == "@nr_states" {
            let (n, nl) = parse_count(lines.next(), "@nr_states", l, path)?;
            crate::limits::check_states(n as u128).map_err(|e| {
                at_line(path, nl, format!("@nr_states declares {e}; use a smaller model"))
            })?;
            last = nl;
            n_states = Some(n);
        } else if t == "@nr_choices" {
            let (n, nl) = parse_count(lines.next(), "@nr_choices", l, path)?;
            last = nl;
            n_choices = Some((n, l));
        } else if t == "@model" {
            let kind = kind.ok_or_else(|| {
                at_line(path, l, "@model before @type; declare `@type: MDP` or `@type: DTMC` first")
            })?;
            let n_states = n_states.ok_or_else(|| {
                at_line(path, l, "@model before @nr_states; declare the number of states first")
            })?;
            return Ok((Header { kind, n_states, n_choices }, l));
        } else if t.starts_with('@') {
            let name = t.split_whitespace().next().unwrap_or(t);
            return Err(at_line(
                path,
                l,
                format!(
                    "section `{name}` is not supported (the sections read are @type, \
                     @value_type, @parameters, @reward_models, @nr_states, @nr_choices and \
                     @model); remove it"
                ),
            ));
        } else {
            return Err(at_line(
                path,
                l,
                format!(
                    "unexpected line `{t}` before @model; expected a `@section` or a `//` comment"
                ),
            ));
        }
    }
    Err(at_line(
        path,
        last.max(1),
        "the file ends before @model; it is truncated or not a DRN file",
    ))
}

/// Skip a reward vector `[r, …]` at the start of `rest`.
fn skip_rewards<'t>(rest: &'t str, path: &Path, l: usize) -> Result<&'t str, MdpError> {
    let rest = rest.trim_start();
    if let Some(r) = rest.strip_prefix('[') {
        match r.find(']') {
            Some(end) => Ok(r[end + 1..].trim_start()),
            None => Err(at_line(path, l, "a reward vector `[…` has no closing `]`; close it")),
        }
    } else {
        Ok(rest)
    }
}

/// State labels: words, or "quoted words" (Storm quotes labels with whitespace).
fn labels(rest: &str, path: &Path, l: usize) -> Result<Vec<String>, MdpError> {
    let mut out = Vec::new();
    let mut rest = rest.trim_start();
    while !rest.is_empty() {
        if let Some(r) = rest.strip_prefix('"') {
            let end = r.find('"').ok_or_else(|| {
                at_line(path, l, "a quoted label has no closing `\"`; close the quotes")
            })?;
            out.push(r[..end].to_string());
            rest = r[end + 1..].trim_start();
        } else {
            let end = rest.find(char::is_whitespace).unwrap_or(rest.len());
            out.push(rest[..end].to_string());
            rest = rest[end..].trim_start();
        }
    }
    Ok(out)
}

/// Parse the text of a DRN file (`path` for messages).
pub fn parse_drn(text: &str, path: &Path) -> Result<ImportedModel, MdpError> {
    let mut lines = super::numbered_lines(text);
    let (header, model_line) = parse_header(&mut lines, path)?;
    let n = header.n_states;
    let mut m = ImportedModel::default();
    let mut last = model_line;
    let mut after_state = false;
    for (l, line) in lines {
        last = l;
        let t = line.trim();
        if t.is_empty() {
            continue;
        }
        if let Some(c) = t.strip_prefix("//") {
            if after_state {
                if let Some(v) = c.trim().strip_prefix('[').and_then(|v| v.strip_suffix(']')) {
                    let st = m.states.last_mut().expect("after_state implies a state");
                    st.name = v.split('&').map(str::trim).collect::<Vec<_>>().join(",");
                }
            }
            after_state = false;
            continue;
        }
        after_state = false;
        if let Some(rest) = t.strip_prefix("state ") {
            state_line(&mut m, rest, n, path, l)?;
            after_state = true;
        } else if let Some(rest) = t.strip_prefix("action") {
            if !(rest.is_empty() || rest.starts_with(char::is_whitespace)) {
                return Err(unexpected(t, path, l));
            }
            action_line(&mut m, rest, header.kind, path, l)?;
        } else if let Some((target, prob)) = t.split_once(':') {
            let Some(choice) = m.choices.last_mut().filter(|c| c.state + 1 == m.states.len())
            else {
                return Err(at_line(
                    path,
                    l,
                    "a transition outside an action; put it under an `action` line of its state",
                ));
            };
            let target = parse_state(target, n, "target", path, l)?;
            let p = parse_probability(prob, path, l)?;
            choice.targets.push((target, p, l));
        } else {
            return Err(unexpected(t, path, l));
        }
    }
    if m.states.len() < n {
        return Err(at_line(
            path,
            last,
            format!(
                "the file ends after {} of the {n} states declared in @nr_states; it is truncated",
                m.states.len()
            ),
        ));
    }
    if let Some((declared, dl)) = header.n_choices {
        if declared != m.choices.len() {
            return Err(at_line(
                path,
                dl,
                format!(
                    "@nr_choices declares {declared} choices but the model has {}; fix the count \
                     (or the file is truncated)",
                    m.choices.len()
                ),
            ));
        }
    }
    Ok(m)
}

/// A `state <id> [labels]` line (the text after `state `) at line `l`: the next state of
/// the `n` declared, numbered in order, its reward vector skipped.
fn state_line(
    m: &mut ImportedModel,
    rest: &str,
    n: usize,
    path: &Path,
    l: usize,
) -> Result<(), MdpError> {
    let rest = rest.trim_start();
    let id_end = rest.find(char::is_whitespace).unwrap_or(rest.len());
    let id_text = &rest[..id_end];
    let expected = m.states.len();
    if expected >= n {
        return Err(at_line(
            path,
            l,
            format!("more states than the {n} declared in @nr_states; fix @nr_states"),
        ));
    }
    match id_text.parse::<usize>() {
        Ok(id) if id == expected => {}
        _ => {
            return Err(at_line(
                path,
                l,
                format!(
                    "state id `{id_text}` where {expected} was expected; states are \
                     numbered from 0 in order, without gaps"
                ),
            ));
        }
    }
    let rest = &rest[id_end..];
    let rest = rest.trim_start();
    if rest.starts_with('!') || rest.starts_with('{') {
        return Err(at_line(
            path,
            l,
            "exit rates (`!`) and observations (`{…}`) belong to continuous-time or \
             partially observable models, which are not supported; export a DTMC or MDP",
        ));
    }
    let rest = skip_rewards(rest, path, l)?;
    m.states.push(ImportedState {
        name: expected.to_string(),
        labels: labels(rest, path, l)?,
        at: (path.to_path_buf(), l),
    });
    Ok(())
}

/// An `action <name>` line (the text after `action`) at line `l`: the next choice of the
/// last state (one only in a DTMC), its label unless it is an index or `__NOLABEL__`.
fn action_line(
    m: &mut ImportedModel,
    rest: &str,
    kind: Kind,
    path: &Path,
    l: usize,
) -> Result<(), MdpError> {
    let Some(state) = m.states.len().checked_sub(1) else {
        return Err(at_line(
            path,
            l,
            "an action before the first `state` line; put it under its state",
        ));
    };
    let index = m.choices.iter().rev().take_while(|c| c.state == state).count();
    if kind == Kind::Dtmc && index > 0 {
        return Err(at_line(
            path,
            l,
            format!(
                "state {} of a DTMC has a second action; a DTMC has one choice per \
                 state (declare `@type: MDP` for several)",
                m.states[state].name
            ),
        ));
    }
    let rest = rest.trim_start();
    let end = rest.find(char::is_whitespace).unwrap_or(rest.len());
    let name = &rest[..end];
    skip_rewards(&rest[end..], path, l)?;
    let label = (!name.is_empty() && name != "__NOLABEL__" && name.parse::<usize>().is_err())
        .then(|| name.to_string());
    m.choices.push(ImportedChoice {
        state,
        label,
        index,
        targets: Vec::new(),
        at: (path.to_path_buf(), l),
    });
    Ok(())
}

fn unexpected(t: &str, path: &Path, l: usize) -> MdpError {
    at_line(
        path,
        l,
        format!(
            "unexpected line `{t}`; expected `state <id> [labels]`, `action <name>` or `<target> : <probability>`"
        ),
    )
}
